# One GoogleTest executable per tests/<folder>/test_*.cpp, mirroring the source folders, labelled with its
# folder. A file named test_*_heavy.cpp is also labelled "heavy": it runs in the optimized build only
# (scripts/test.sh), e.g. dense SLSQP on paper-scale NLPs; THROWBENCH_HEAVY_TESTS=OFF (the sanitizer
# build) leaves these executables out. Targets: tests_light (every executable but the heavy ones) and
# tests_heavy, so a build can make only the set it runs.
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
  file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/test_*.cpp)
  foreach(_src ${_tests})
    get_filename_component(_name ${_src} NAME_WE)
    set(_target ${folder}_${_name})
    if(_name MATCHES "_heavy$")
      if(NOT THROWBENCH_HEAVY_TESTS)
        continue()
      endif()
      set(_labels "heavy;${folder}")
    else()
      set(_labels "${folder}")
    endif()
    add_executable(${_target} ${_src})
    if(_name MATCHES "_heavy$")
      add_dependencies(tests_heavy ${_target})
    else()
      add_dependencies(tests_light ${_target})
    endif()
    target_link_libraries(${_target} PRIVATE throwbench_cli throwbench_ipopt throwbench_slsqp throwbench_sqp GTest::gtest GTest::gtest_main mujoco::mujoco)
    target_include_directories(${_target} PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_definitions(${_target} PRIVATE THROWBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    set_target_properties(${_target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    if(THROWBENCH_SANITIZE)
      # The test files themselves unoptimized under the sanitizers: they are half the test build's compile
      # time, while the time the tests run is spent in the (still -O1) libraries.
      target_compile_options(${_target} PRIVATE -O0)
    endif()
    gtest_discover_tests(${_target} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    _throwbench_test_properties(${_target} "${_labels}" 900)
  endforeach()
endfunction()

throwbench_add_tests(problem)
throwbench_add_tests(integrators)
throwbench_add_tests(backends)
throwbench_add_tests(bench)
add_subdirectory(layering)
