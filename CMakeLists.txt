cmake_minimum_required(VERSION 3.25)
project(throwbench VERSION 0.1.0 LANGUAGES C CXX)

# Planning throwing motions for a planar mobile manipulator, and comparing NLP solvers on it.
# Layout: problem/ (model/, ocp/, robots/, scenarios/), integrators/, backends/ (nlp/, one folder per
# backend, factory/), bench/ (lib/, cli/, micro/), tests/ (mirrors the source folders), reports/.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(THROWBENCH_WERROR "Treat warnings as errors" OFF)
option(THROWBENCH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(THROWBENCH_TESTS "Build the tests" ON)
option(THROWBENCH_HEAVY_TESTS "Also define the heavy (paper-scale) tests; off in the sanitizer build" ON)
# On in the presets (scripts/test.sh, scripts/demo.sh) to cut build time; off by default, so that a plain build
# compiles every file alone and catches a file that relies on another's includes.
option(THROWBENCH_UNITY_BUILD "Compile the tests and every layer a few files per translation unit" OFF)

# Code tuned for the CPU that builds it (-march=native), the same as THROWBENCH_ISA=native (cmake/Isa.cmake:
# the instruction set, by default x86-64-v3 where the configuring machine runs it).
option(THROWBENCH_NATIVE "Compile with -march=native (recorded in meta.json's build)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
include(cmake/Isa.cmake)
if(THROWBENCH_WERROR)
  add_compile_options(-Werror)
endif()
if(THROWBENCH_SANITIZE)
  # float-cast-overflow is not part of GCC's "undefined": a double out of an int's range cast to int (an
  # interval count from a huge horizon) is undefined behaviour that only this check catches.
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined,float-cast-overflow)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
  # GCC 12's flow analysis under the sanitizers reports libstdc++'s own std::regex/std::function
  # internals as maybe-uninitialized (a known false positive); keep every other warning an error.
  add_compile_options(-Wno-maybe-uninitialized)
endif()

# ---- dependencies: Debian packages only (scripts/deps.sh installs them) ----
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(NLopt REQUIRED)
find_package(SUNDIALS REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(benchmark REQUIRED)
find_package(mujoco REQUIRED)  # bench/execute: plans executed with contacts (and the tests' reference model)
include(cmake/SuiteSparse.cmake)
include(cmake/Layers.cmake)

# Eigen's AutoDiff module emits these on nested scalars; they are not ours to fix.
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wno-deprecated-enum-enum-conversion>)

# Layers, lowest first (each folder's CMakeLists.txt says what it may link):
# problem/common -> problem/model -> integrators -> backends/nlp -> backends/{ipopt,slsqp,sqp} -> backends/factory
#   -> problem/ocp -> bench/execute -> bench/lib -> bench/cli, bench/micro
add_subdirectory(problem)
add_subdirectory(integrators)
add_subdirectory(backends)
add_subdirectory(problem/ocp)
add_subdirectory(bench)

if(THROWBENCH_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
