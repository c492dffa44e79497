# cvg-view: the browser viewer (docs/viewer.md). The page's files are compiled in.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)  # the tests talk to it too
set(web_files
  "/=${CMAKE_CURRENT_SOURCE_DIR}/web/index.html=text/html"
  "/viewer.css=${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.css=text/css"
  "/viewer.js=${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.js=text/javascript")
set(web_paths "")
foreach(entry IN LISTS web_files)
  string(REPLACE "=" ";" parts "${entry}")
  list(GET parts 1 path)
  list(APPEND web_paths "${path}")
endforeach()
string(REPLACE ";" "|" web_arg "${web_files}")  # a list does not survive a COMMAND argument
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} "-DFILES=${web_arg}" -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  DEPENDS ${web_paths} ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  COMMENT "Embedding cvg-view's page" VERBATIM)
add_executable(cvg-view main.cpp viewer.cpp http_api.cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
target_include_directories(cvg-view PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cvg-view PRIVATE pbvo_tool_support PkgConfig::HTTPLIB yaml-cpp CLI11::CLI11
  TBB::tbb)
target_link_libraries(cvg-view PRIVATE pbvo_warnings)
set_target_properties(cvg-view PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS cvg-view RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
