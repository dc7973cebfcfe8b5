# Per tests/<folder> (mirroring the source folders) two GoogleTest executables, labelled with the folder:
# <folder>_tests of its test_*.cpp files and <folder>_tests_heavy of its test_*_heavy.cpp files, also
# labelled "heavy": those run in the optimized build only (scripts/test.sh), e.g. dense SLSQP on paper-scale
# NLPs; THROWBENCH_HEAVY_TESTS=OFF (the sanitizer build) leaves them out. Targets: tests_light and
# tests_heavy, so a build can make only the set it runs. With THROWBENCH_UNITY_BUILD (the presets), files of
# one executable share translation units: a test file keeps its helpers in a namespace of its own, and a
# test suite's name is unique in its folder.
add_custom_target(tests_light)
add_custom_target(tests_heavy)

# Properties of the tests gtest_discover_tests finds when ctest runs. Its PROPERTIES option splits a
# list value ("heavy;bench" became LABELS heavy and a property named "bench"), so they are set here, from a
# file ctest reads after the discovered tests; a test executable that is not built gets them too, so
# `ctest -L <folder>` reports it as not built rather than skipping it.
function(_throwbench_test_properties target labels timeout)
  set(_file ${CMAKE_CURRENT_BINARY_DIR}/${target}_properties.cmake)
  file(CONFIGURE OUTPUT ${_file} CONTENT [[
if(DEFINED @target@_TESTS)
  set(_tests ${@target@_TESTS})
else()
  set(_tests @target@_NOT_BUILT)
endif()
if(_tests)
  set_tests_properties(${_tests} PROPERTIES LABELS [==[@labels@]==] TIMEOUT @timeout@)
endif()
]] @ONLY)
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_file})
endfunction()

function(throwbench_add_tests folder)
  file(GLOB _all CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/test_*.cpp)
  set(_light)
  set(_heavy)
  foreach(_src ${_all})
    get_filename_component(_name ${_src} NAME_WE)
    if(_name MATCHES "_heavy$")
      list(APPEND _heavy ${_src})
    else()
      list(APPEND _light ${_src})
    endif()
  endforeach()
  _throwbench_test_executable(${folder}_tests tests_light "${folder}" "${_light}")
  if(THROWBENCH_HEAVY_TESTS)
    _throwbench_test_executable(${folder}_tests_heavy tests_heavy "heavy;${folder}" "${_heavy}")
  endif()
endfunction()

# One executable of the given test files, labelled, made by the aggregate target <set>.
function(_throwbench_test_executable target set labels sources)
  if(NOT sources)
    return()
  endif()
  add_executable(${target} ${sources})
  add_dependencies(${set} ${target})
  target_link_libraries(${target} PRIVATE throwbench_cli throwbench_ipopt throwbench_slsqp throwbench_sqp GTest::gtest GTest::gtest_main mujoco::mujoco)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE THROWBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  if(THROWBENCH_UNITY_BUILD)
    # A few test files per translation unit: each parses GoogleTest, Eigen and the layers' headers once.
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 3)
  endif()
  if(THROWBENCH_SANITIZE)
    # The test files themselves unoptimized under the sanitizers: they are half the test build's compile
    # time, while the time the tests run is spent in the (still -O1) libraries.
    target_compile_options(${target} PRIVATE -O0)
  endif()
  gtest_discover_tests(${target} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  _throwbench_test_properties(${target} "${labels}" 900)
endfunction()

throwbench_add_tests(problem)
throwbench_add_tests(integrators)
throwbench_add_tests(backends)
throwbench_add_tests(bench)
add_subdirectory(layering)
