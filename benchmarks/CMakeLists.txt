# Benchmarks are programs and scripts apart from the tests: they measure, they do not assert.
add_executable(pbvo-make-cloud make_cloud.cpp cloud_kinds.cpp cloud_ply.cpp)
target_link_libraries(pbvo-make-cloud PRIVATE pbvo::pbvo pbvo_tool_support CLI11::CLI11 CGAL::CGAL
  TBB::tbb)
target_link_libraries(pbvo-make-cloud PRIVATE pbvo_warnings)

add_executable(pbvo-image-diff image_diff.cpp)
target_link_libraries(pbvo-image-diff PRIVATE OpenImageIO::OpenImageIO)
target_link_libraries(pbvo-image-diff PRIVATE pbvo_warnings)

# CGAL (and its -frounding-math) only in the peer's own translation unit.
add_library(pbvo_cgal_peer STATIC cgal_peer.cpp)
target_link_libraries(pbvo_cgal_peer PRIVATE pbvo::pbvo CGAL::CGAL pbvo_warnings)

# One file per section (bench_<section>.cpp), what they share in bench.hpp / bench_common.cpp.
add_executable(pbvo-bench bench.cpp bench_common.cpp bench_workloads.cpp bench_indexes.cpp
  bench_renders.cpp bench_table1.cpp bench_table2.cpp bench_error.cpp bench_stiff.cpp
  bench_atlas.cpp bench_peers.cpp bench_delaunay.cpp)
target_link_libraries(pbvo-bench PRIVATE pbvo::pbvo pbvo_cgal_peer CLI11::CLI11
  nlohmann_json::nlohmann_json TBB::tbb OpenVDB::openvdb nanoflann::nanoflann)
target_link_libraries(pbvo-bench PRIVATE pbvo_warnings)

add_executable(pbvo-micro micro.cpp)
target_link_libraries(pbvo-micro PRIVATE pbvo::pbvo benchmark::benchmark)
target_link_libraries(pbvo-micro PRIVATE pbvo_warnings)

# Evidence for a past choice (the point store at 10^8 points, docs/performance.md), not part of
# benchmarks/run: built on demand (cmake --build build --target pbvo-point-store-bench), as its one
# unit takes longer to compile than any other.
add_executable(pbvo-point-store-bench EXCLUDE_FROM_ALL point_store_bench.cpp)
target_link_libraries(pbvo-point-store-bench PRIVATE pbvo::pbvo CLI11::CLI11
  nlohmann_json::nlohmann_json TBB::tbb OpenVDB::openvdb)
target_link_libraries(pbvo-point-store-bench PRIVATE pbvo_warnings)

# ωC's ln/expm1 chain through pbvo's lanes, SLEEF and Highway: evidence for a choice
# (docs/numerics.md), not part of benchmarks/run, so built on demand (cmake --build build --target
# pbvo-simd-math). Its one unit is compiled for AVX2 + FMA; it includes the private lanes.hpp.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SLEEF REQUIRED IMPORTED_TARGET sleef)
pkg_check_modules(HWY REQUIRED IMPORTED_TARGET libhwy)
add_executable(pbvo-simd-math EXCLUDE_FROM_ALL simd_math.cpp)
target_include_directories(pbvo-simd-math PRIVATE ${PROJECT_SOURCE_DIR}/lib/src)
target_compile_options(pbvo-simd-math PRIVATE -mavx2 -mfma -mbmi -mbmi2 -mf16c -mpclmul -maes
  -ffp-contract=off)
target_link_libraries(pbvo-simd-math PRIVATE PkgConfig::SLEEF PkgConfig::HWY benchmark::benchmark
  pbvo_warnings)
