include(GoogleTest)

add_executable(pbvo_tests
  test_animation.cpp
  test_attributes.cpp
  test_blend.cpp
  test_bricks.cpp
  test_cvg.cpp
  test_delaunay.cpp
  test_extract.cpp
  test_frames.cpp
  test_hostile.cpp
  test_index_auto.cpp
  test_indexes.cpp
  test_kernels.cpp
  test_movies.cpp
  test_numerics.cpp
  test_octree.cpp
  test_point_field.cpp
  test_point_io.cpp
  test_point_set.cpp
  test_probe_cli.cpp
  test_render.cpp
  test_scene.cpp
  test_scene_builder.cpp
  test_video.cpp
  test_volume.cpp
  video_decode.cpp
)
target_link_libraries(pbvo_tests PRIVATE pbvo::pbvo GTest::gtest GTest::gtest_main
  nlohmann_json::nlohmann_json ZLIB::ZLIB OpenImageIO::OpenImageIO TBB::tbb OpenVDB::openvdb
  hwy::hwy  # hwy: a projection test chooses the SIMD target libpbvo dispatches to
  PkgConfig::PBVO_FFMPEG)  # FFmpeg's decoders check the videos libpbvo encodes (video_decode.cpp)
target_link_libraries(pbvo_tests PRIVATE pbvo_warnings)
target_compile_definitions(pbvo_tests PRIVATE
  PBVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PBVO_BINARY_DIR="${PROJECT_BINARY_DIR}"
  PBVO_PROBE_EXE="$<TARGET_FILE:pbvo-probe>"
  PBVO_RENDER_EXE="$<TARGET_FILE:cvg-render>"
  PBVO_EXTRACT_EXE="$<TARGET_FILE:pbvo-extract>")
add_dependencies(pbvo_tests pbvo-probe cvg-render pbvo-extract)
# pbvo-make-cloud is a benchmark program; its streamed kinds are tested when it is built.
if(PBVO_BUILD_BENCHMARKS)
  target_sources(pbvo_tests PRIVATE test_make_cloud.cpp)
  target_compile_definitions(pbvo_tests PRIVATE
    PBVO_MAKE_CLOUD_EXE="$<TARGET_FILE:pbvo-make-cloud>")
  add_dependencies(pbvo_tests pbvo-make-cloud)
endif()
# cvg-view's HTTP API, talked to with cpp-httplib's client.
if(TARGET cvg-view)
  target_sources(pbvo_tests PRIVATE test_viewer.cpp)
  target_link_libraries(pbvo_tests PRIVATE PkgConfig::HTTPLIB)
  target_compile_definitions(pbvo_tests PRIVATE PBVO_VIEW_EXE="$<TARGET_FILE:cvg-view>")
  add_dependencies(pbvo_tests cvg-view)
endif()
# cvg-view in Debian's Chromium (tests/browser/viewer_test.mjs), skipped, saying why, without
# Chromium or the playwright-core that scripts/test installs into <build>/node. Not in sanitized
# builds: the page is the same there, and ViewerApi tests the instrumented server.
find_program(PBVO_NODE node)
if(TARGET cvg-view AND PBVO_NODE AND NOT PBVO_SANITIZE)
  add_test(NAME viewer.browser
    COMMAND ${PBVO_NODE} ${PROJECT_SOURCE_DIR}/tests/browser/viewer_test.mjs)
  set_tests_properties(viewer.browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS browser
    ENVIRONMENT "CVG_VIEW=$<TARGET_FILE:cvg-view>;CVG_RENDER=$<TARGET_FILE:cvg-render>;PBVO_SOURCE_DIR=${PROJECT_SOURCE_DIR};PBVO_NODE_MODULES=${PROJECT_BINARY_DIR}/node/node_modules;OUT=${PROJECT_BINARY_DIR}/test-scratch/viewer.browser")
endif()
# cvg-render over MPI, when it is built with MPI: mpirun starts the ranks.
if(MPI_CXX_FOUND)
  target_sources(pbvo_tests PRIVATE test_mpi_render.cpp)
  target_compile_definitions(pbvo_tests PRIVATE PBVO_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
# Sanitized builds run the brute-force comparisons 5-20 times slower.
if(PBVO_SANITIZE)
  set(PBVO_TEST_TIMEOUT 3600)
else()
  set(PBVO_TEST_TIMEOUT 600)
endif()
gtest_discover_tests(pbvo_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${PBVO_TEST_TIMEOUT})

# The house rules that a refactor must keep: folders include only the floors below them
# (docs/architecture.md), and no function is longer than 120 lines without a reason beside it.
find_program(PBVO_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(PBVO_CTAGS NAMES ctags-universal ctags)
if(PBVO_PYTHON3)
  add_test(NAME house.layers COMMAND "${PBVO_PYTHON3}" "${PROJECT_SOURCE_DIR}/scripts/check_layers.py"
           "${PROJECT_SOURCE_DIR}")
  if(PBVO_CTAGS)
    add_test(NAME house.function_lengths
             COMMAND "${PBVO_PYTHON3}" "${PROJECT_SOURCE_DIR}/scripts/function_lengths.py" --limit 120
                     --ctags "${PBVO_CTAGS}")
  endif()
endif()
