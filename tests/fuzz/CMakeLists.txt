# libFuzzer harnesses (clang only): configure with -DPBVO_FUZZ=ON and clang++, see scripts/fuzz.
foreach(name scene term points volume snapshot)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE pbvo::pbvo)
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/lib/src)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer-no-link)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
# fuzz_snapshot writes the snapshots it describes with libhdf5 (the library's own, found in
# cmake/PBVODependencies.cmake).
target_link_libraries(fuzz_snapshot PRIVATE PkgConfig::PBVO_HDF5)
