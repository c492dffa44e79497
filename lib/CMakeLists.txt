configure_file(include/pbvo/version.hpp.in "${CMAKE_CURRENT_BINARY_DIR}/include/pbvo/version.hpp" @ONLY)

add_library(pbvo SHARED
  src/core/atomic_file.cpp
  src/core/closest.cpp
  src/core/coordinates.cpp
  src/core/error.cpp
  src/core/format.cpp
  src/core/generators.cpp
  src/core/image.cpp
  src/core/module.cpp
  src/core/openvdb.cpp
  src/core/png.cpp
  src/core/registry.cpp
  src/core/spec.cpp
  src/core/transfer.cpp
  src/core/transform.cpp
  src/core/video.cpp
  src/points/attribute_plan.cpp
  src/points/csv_reader.cpp
  src/points/file_columns.cpp
  src/points/hdf5_reader.cpp
  src/points/las_reader.cpp
  src/points/pcd_reader.cpp
  src/points/periodic.cpp
  src/points/ply.cpp
  src/points/point_io.cpp
  src/points/point_set.cpp
  src/points/point_vdb.cpp
  src/points/sorted_store.cpp
  src/points/vtk_points.cpp
  src/volume/inr_reader.cpp
  src/volume/nifti_reader.cpp
  src/volume/nifti_writer.cpp
  src/volume/nrrd_reader.cpp
  src/volume/raw_reader.cpp
  src/volume/reader_support.cpp
  src/volume/tiff_reader.cpp
  src/volume/vdb_reader.cpp
  src/volume/volume.cpp
  src/volume/volume_formats.cpp
  src/volume/vtk_reader.cpp
  src/index/auto_rule.cpp
  src/index/brute_force.cpp
  src/index/cell_grid.cpp
  src/index/embree_bvh.cpp
  src/index/index_registry.cpp
  src/index/influence.cpp
  src/index/kdtree.cpp
  src/index/occupancy.cpp
  src/index/octree.cpp
  src/index/particle_atlas.cpp
  src/index/point_index_grid.cpp
  src/index/ray_grid.cpp
  src/index/vdb_grid.cpp
  src/field/blend.cpp
  src/field/delaunay_field.cpp
  src/field/extract.cpp
  src/field/kernel.cpp
  src/field/line_integral.cpp
  src/field/point_field.cpp
  src/field/procedural.cpp
  src/field/volume_sampler.cpp
  src/scene/animation.cpp
  src/scene/build_graph.cpp
  src/scene/cvg.cpp
  src/scene/diagnostics.cpp
  src/scene/load_sources.cpp
  src/scene/parse_sections.cpp
  src/scene/parse_terminals.cpp
  src/scene/parse_transform.cpp
  src/scene/render_spec.cpp
  src/scene/resolve_files.cpp
  src/scene/scene.cpp
  src/scene/scene_builder.cpp
  src/scene/spec_checks.cpp
  src/scene/term.cpp
  src/scene/validate.cpp
  src/scene/yaml_reader.cpp
  src/render/ball_rows.cpp
  src/render/box_traversal.cpp
  src/render/bricks.cpp
  src/render/camera.cpp
  src/render/dvr.cpp
  src/render/integrator_registry.cpp
  src/render/iso.cpp
  src/render/project.cpp
  src/render/render.cpp
  src/render/sample_lattice.cpp
)
add_library(pbvo::pbvo ALIAS pbvo)
target_include_directories(pbvo PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# What the fuzz harnesses feed (tests/fuzz: scene files, point files, volume files) gets
# libFuzzer's coverage instrumentation, which guides them: the readers and the scene loader. The
# rest is left without it, the point store and the voxel access (point_set.cpp, volume.cpp)
# included: they are hot paths of the test suite.
if(PBVO_FUZZ)
  set_property(SOURCE
      src/core/format.cpp src/core/spec.cpp src/core/transfer.cpp
      src/points/attribute_plan.cpp src/points/csv_reader.cpp src/points/file_columns.cpp
      src/points/hdf5_reader.cpp src/points/las_reader.cpp src/points/pcd_reader.cpp
      src/points/periodic.cpp src/points/ply.cpp src/points/point_io.cpp
      src/volume/inr_reader.cpp src/volume/nifti_reader.cpp src/volume/raw_reader.cpp
      src/volume/reader_support.cpp src/volume/vdb_reader.cpp src/volume/volume_formats.cpp
      src/scene/build_graph.cpp src/scene/cvg.cpp src/scene/diagnostics.cpp
      src/scene/load_sources.cpp src/scene/parse_sections.cpp src/scene/parse_terminals.cpp
      src/scene/parse_transform.cpp src/scene/render_spec.cpp src/scene/resolve_files.cpp
      src/scene/scene_builder.cpp src/scene/spec_checks.cpp src/scene/term.cpp
      src/scene/validate.cpp src/scene/yaml_reader.cpp
    APPEND PROPERTY COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
endif()
# Private headers are included by folder ("index/index_spec.hpp"), from src/.
target_include_directories(pbvo PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(pbvo PUBLIC cxx_std_20)
# No FMA contraction: every influence structure must round distance tests identically (math.hpp).
# -fno-math-errno: no code reads errno after a math call, and without it GCC neither inlines
# sqrt without a branch nor vectorises it (scatterBalls' distances).
target_compile_options(pbvo PRIVATE -ffp-contract=off -fno-math-errno)
# src/field/lanes.hpp's vector types only pass between always-inlined functions: GCC's note that
# their ABI would differ without AVX does not apply.
set_source_files_properties(src/field/kernel.cpp PROPERTIES COMPILE_OPTIONS -Wno-psabi)
# Public headers use only the standard library; the heavy dependencies stay private.
target_link_libraries(pbvo PRIVATE $<BUILD_INTERFACE:pbvo_warnings> TBB::tbb CGAL::CGAL CGAL::TBB_support OpenVDB::openvdb embree nanoflann::nanoflann
  yaml-cpp pbvo_nifti2 pbvo_teem pbvo_deflate PkgConfig::PBVO_HDF5 hwy::hwy ZLIB::ZLIB ${CMAKE_DL_LIBS})
# The modules beside libpbvo, each alone linking a heavy library, loaded from libpbvo's folder on
# first use (src/core/module.hpp): pbvo_module(NAME SOURCE LIBRARIES...).
function(pbvo_module name source)
  add_library(${name} MODULE ${source})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_features(${name} PRIVATE cxx_std_20)
  target_link_libraries(${name} PRIVATE pbvo_warnings ${ARGN})
  set_target_properties(${name} PROPERTIES
    PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY "$<TARGET_FILE_DIR:pbvo>")
  add_dependencies(pbvo ${name})
endfunction()
# OpenImageIO: when the first image is written (src/core/image_codec.hpp says why).
pbvo_module(pbvo_image_oiio src/core/image_oiio.cpp OpenImageIO::OpenImageIO)
# FFmpeg: when the first video is written (src/core/video_codec.hpp).
pbvo_module(pbvo_video src/core/video_ffmpeg.cpp PkgConfig::PBVO_FFMPEG)
# VTK: when the first .vti, .vtk, .mha/.mhd volume or .vtp/.vtu point set is read
# (src/core/vtk_module.hpp).
pbvo_module(pbvo_vtk src/core/vtk_io.cpp VTK::IOXML VTK::IOLegacy VTK::IOImage VTK::CommonCore
  VTK::CommonDataModel)
set_target_properties(pbvo PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  EXPORT_NAME pbvo
  INSTALL_RPATH "$ORIGIN")

include(CMakePackageConfigHelpers)
install(TARGETS pbvo_image_oiio pbvo_video pbvo_vtk LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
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
