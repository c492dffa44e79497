cmake_minimum_required(VERSION 3.20)
project(PBVO VERSION 0.1.0 DESCRIPTION "Point-based volume objects in CVG scene graphs" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(PBVO_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined or thread")
# -O2 rather than CMake's default -O3: the guide asks for it and it compiles faster on small CI
# machines. Instrumented builds (sanitizers, fuzzers) use -O1 with line tables only: a report
# names file and line per frame, and the OpenVDB units compile 30-40 % faster than with full -g.
if(PBVO_SANITIZE OR PBVO_FUZZ)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    set(CMAKE_CXX_FLAGS_RELEASE "-O1 -gline-tables-only -DNDEBUG" CACHE STRING "" FORCE)
  else()
    set(CMAKE_CXX_FLAGS_RELEASE "-O1 -g1 -DNDEBUG" CACHE STRING "" FORCE)
  endif()
else()
  set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG" CACHE STRING "" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(PBVO_BUILD_TOOLS "Build cvg-render, pbvo-probe, pbvo-extract" ON)
option(PBVO_BUILD_TESTS "Build the test suite" ON)
option(PBVO_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(PBVO_WITH_MPI "Build cvg-render with distributed rendering over MPI when MPI is found" ON)
option(PBVO_WITH_PYTHON "Build the Python module pbvo (pybind11, NumPy)" ON)
option(PBVO_FUZZ "Build the libFuzzer harnesses (clang, with PBVO_SANITIZE=address,undefined)" OFF)

if(PBVO_SANITIZE)
  add_compile_options(-fsanitize=${PBVO_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all
    $<$<CXX_COMPILER_ID:Clang>:-fsanitize-ignorelist=${PROJECT_SOURCE_DIR}/cmake/sanitizer-ignorelist.txt>)
  add_link_options(-fsanitize=${PBVO_SANITIZE})
endif()
# ThreadSanitizer must see oneTBB's own hand-off of tasks between threads, which happens inside
# libtbb.so: Debian's is not instrumented, so every parallel_for body would be reported as racing
# with the code that prepared its data. scripts/test --tsan builds an instrumented libtbb.so.12
# (same version, same headers) and names its folder here; DT_RPATH (not RUNPATH) makes OpenVDB
# and Embree load it too.
set(PBVO_TSAN_TBB_LIBDIR "" CACHE PATH "Folder of a ThreadSanitizer-instrumented libtbb.so.12")
if(PBVO_TSAN_TBB_LIBDIR)
  add_link_options("LINKER:--disable-new-dtags,-rpath,${PBVO_TSAN_TBB_LIBDIR}")
endif()
# The fuzz harnesses share the sanitized build (scripts/test --sanitize and scripts/fuzz both use
# build-asan/), so CI compiles the library instrumented once rather than twice. libFuzzer's
# coverage instrumentation goes only on the code the harnesses feed (lib/CMakeLists.txt, the
# harnesses themselves): on every target it made the sanitized suite 50 % slower.
if(PBVO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PBVO_FUZZ needs clang++ (libFuzzer), got ${CMAKE_CXX_COMPILER_ID}")
  endif()
  if(NOT PBVO_SANITIZE MATCHES "address")
    message(FATAL_ERROR "PBVO_FUZZ needs PBVO_SANITIZE=address,undefined (got '${PBVO_SANITIZE}')")
  endif()
endif()

# The warnings every target of the project compiles with (linked privately, never exported).
add_library(pbvo_warnings INTERFACE)
target_compile_options(pbvo_warnings INTERFACE -Wall -Wextra
  # GCC 12 reports false maybe-uninitialized warnings inside std::variant copies.
  $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(GNUInstallDirs)
include(cmake/PBVODependencies.cmake)

add_subdirectory(lib)
if(PBVO_BUILD_TOOLS)
  add_subdirectory(tools)
elseif(PBVO_BUILD_BENCHMARKS)
  # pbvo-make-cloud shares the tools' command-line handling (exit codes, --threads).
  add_subdirectory(tools/common)
endif()
if(PBVO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PBVO_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
# Not in sanitized builds (the fuzzing build is one): an instrumented extension needs the
# sanitizer runtime preloaded into an uninstrumented interpreter.
if(PBVO_WITH_PYTHON AND NOT PBVO_SANITIZE)
  # Debian's interpreter with Debian's NumPy and pybind11 (scripts/common.sh passes
  # Python_EXECUTABLE: the first python3 on PATH may be another one without them).
  find_package(Python 3 COMPONENTS Interpreter Development.Module REQUIRED)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  add_subdirectory(python)
endif()
if(PBVO_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
