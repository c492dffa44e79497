add_subdirectory(common)
add_subdirectory(cvg-render)
add_subdirectory(pbvo-extract)
add_subdirectory(pbvo-probe)
