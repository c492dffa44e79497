add_subdirectory(pbvo-probe)
