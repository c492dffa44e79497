configure_file(include/pbvo/version.hpp.in "${CMAKE_CURRENT_BINARY_DIR}/include/pbvo/version.hpp" @ONLY)

add_library(pbvo SHARED
  src/atomic_file.cpp
  src/blend.cpp
  src/coordinates.cpp
  src/error.cpp
  src/extract.cpp
  src/format.cpp
  src/generators.cpp
  src/image.cpp
  src/index_embree.cpp
  src/index_kdtree.cpp
  src/index_openvdb.cpp
  src/influence.cpp
  src/kernel.cpp
  src/octree.cpp
  src/point_field.cpp
  src/point_io.cpp
  src/point_set.cpp
  src/point_vdb.cpp
  src/procedural.cpp
  src/render.cpp
  src/scene/occupancy.cpp
  src/scene/scene.cpp
  src/scene/scene_load.cpp
  src/scene/term.cpp
  src/scene/yaml_reader.cpp
  src/spec.cpp
  src/transfer.cpp
  src/transform.cpp
  src/volume.cpp
  src/volume_readers.cpp
)
add_library(pbvo::pbvo ALIAS pbvo)
target_include_directories(pbvo PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(pbvo PUBLIC cxx_std_20)
# No FMA contraction: every influence structure must round distance tests identically (math.hpp).
target_compile_options(pbvo PRIVATE -Wall -Wextra -ffp-contract=off)
# Public headers use only the standard library; the heavy dependencies stay private.
target_link_libraries(pbvo PRIVATE TBB::tbb CGAL::CGAL OpenVDB::openvdb embree OpenImageIO::OpenImageIO nanoflann::nanoflann
  yaml-cpp pbvo_nifti2 ZLIB::ZLIB)
set_target_properties(pbvo PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME pbvo
  INSTALL_RPATH "$ORIGIN")

include(CMakePackageConfigHelpers)
install(TARGETS pbvo EXPORT PBVOTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/pbvo DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/include/pbvo/version.hpp"
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pbvo)
install(EXPORT PBVOTargets NAMESPACE pbvo:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/PBVO)
configure_package_config_file("${PROJECT_SOURCE_DIR}/cmake/PBVOConfig.cmake.in"
  "${CMAKE_CURRENT_BINARY_DIR}/PBVOConfig.cmake"
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/PBVO)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/PBVOConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/PBVOConfig.cmake"
  "${CMAKE_CURRENT_BINARY_DIR}/PBVOConfigVersion.cmake"
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/PBVO)
