add_subdirectory(common)
add_subdirectory(pbvo-probe)
