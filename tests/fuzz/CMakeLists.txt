# libFuzzer harnesses (clang only): configure with -DPBVO_FUZZ=ON and clang++, see scripts/fuzz.
foreach(name scene term points volume)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE pbvo::pbvo)
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/lib/src)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer-no-link)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
