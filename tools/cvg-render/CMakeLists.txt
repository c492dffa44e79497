add_executable(cvg-render main.cpp movie.cpp)
target_link_libraries(cvg-render PRIVATE pbvo_tool_support CLI11::CLI11 TBB::tbb)
target_link_libraries(cvg-render PRIVATE pbvo_warnings)
# With MPI the same tool renders distributed when mpirun starts it (distributed.cpp runs the
# steps of the files beside it).
if(MPI_CXX_FOUND)
  target_sources(cvg-render PRIVATE distributed.cpp distributed_frames.cpp ranks.cpp
    distributed_points.cpp scene_bricks.cpp compositing.cpp)
  target_link_libraries(cvg-render PRIVATE MPI::MPI_CXX)
  target_compile_definitions(cvg-render PRIVATE PBVO_WITH_MPI)
endif()
set_target_properties(cvg-render PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS cvg-render RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
