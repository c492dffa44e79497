# Benchmarks are programs and scripts apart from the tests: they measure, they do not assert.
add_executable(pbvo-make-cloud make_cloud.cpp)
target_link_libraries(pbvo-make-cloud PRIVATE pbvo::pbvo CLI11::CLI11)
target_compile_options(pbvo-make-cloud PRIVATE -Wall -Wextra)
