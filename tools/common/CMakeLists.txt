add_library(pbvo_tool_support STATIC tool_main.cpp stats_json.cpp render_options.cpp)
target_include_directories(pbvo_tool_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbvo_tool_support PUBLIC pbvo::pbvo nlohmann_json::nlohmann_json CLI11::CLI11
  TBB::tbb)
target_link_libraries(pbvo_tool_support PRIVATE pbvo_warnings)
