# A project outside the pbvo tree that uses the installed package, as a user would:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/where/pbvo/is/installed
cmake_minimum_required(VERSION 3.20)
project(pbvo_consumer LANGUAGES CXX)
find_package(PBVO 0.1 REQUIRED)
add_executable(pbvo-consumer main.cpp)
target_link_libraries(pbvo-consumer PRIVATE pbvo::pbvo)
