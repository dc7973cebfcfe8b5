# Per tests/<folder> (mirroring the source folders) two GoogleTest executables, labelled with the folder:
# <folder>_tests of its test_*.cpp files and <folder>_tests_heavy of its test_*_heavy.cpp files, also
# labelled "heavy": those run in the optimized build only (scripts/test.sh), e.g. dense SLSQP on paper-scale
# NLPs; THROWBENCH_HEAVY_TESTS=OFF (the sanitizer build) leaves them out. Targets: tests_light and
# tests_heavy, so a build can make only the set it runs. With THROWBENCH_UNITY_BUILD (the presets), files of
# one executable share translation units: a test file keeps its helpers in a namespace of its own, and a
# test suite's name is unique in its folder.
add_custom_target(tests_light)
add_custom_target(tests_heavy)

# One ctest test per GoogleTest suite, `<target>/<Suite>` running `<target> --gtest_filter=<Suite>.*`, listed
# when ctest starts (the executable's --gtest_list_tests), so a new TEST needs no CMake change. Not one per
# TEST as gtest_discover_tests makes them: every process of a sanitized test executable costs about 0.25 CPU-s
# before its first test (the shadow memory, 44 shared libraries), which for 264 tests was a third of the
# sanitized tests' CPU time. A test executable that is not built becomes the failing test
# `<target>/NOT_BUILT`, so `ctest -L <folder>` reports it rather than skipping it.
function(_throwbench_test_suites target labels timeout)
  set(_weights "${THROWBENCH_SUITE_WEIGHTS}")
  set(_file ${CMAKE_CURRENT_BINARY_DIR}/${target}_suites.cmake)
  set(_exe $<TARGET_FILE:${target}>)
  set(_wd ${PROJECT_SOURCE_DIR})
  file(CONFIGURE OUTPUT ${_file}.in CONTENT [[
set(_exe [==[@_exe@]==])
set(_props LABELS [==[@labels@]==] TIMEOUT @timeout@ WORKING_DIRECTORY [==[@_wd@]==])
if(NOT EXISTS "${_exe}")
  add_test(@target@/NOT_BUILT @target@_NOT_BUILT)
  set_tests_properties(@target@/NOT_BUILT PROPERTIES ${_props})
  return()
endif()
execute_process(COMMAND "${_exe}" --gtest_list_tests WORKING_DIRECTORY [==[@_wd@]==] TIMEOUT 60
                OUTPUT_VARIABLE _out ERROR_VARIABLE _err RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "${_exe} --gtest_list_tests failed (${_rc}): ${_err}")
endif()
string(REPLACE "\n" ";" _lines "${_out}")
set(_suites)
foreach(_line IN LISTS _lines)
  # A suite's line is its name and a dot at the start of the line (typed suites add "  # TypeParam = ..."),
  # each of its tests an indented line below it.
  if(_line MATCHES "^([A-Za-z_][A-Za-z0-9_/]*)\\.")
    set(_suite ${CMAKE_MATCH_1})
    list(APPEND _suites ${_suite})
    set(_count_${_suite} 0)
  elseif(_line MATCHES "^  [A-Za-z_]" AND DEFINED _suite)
    math(EXPR _count_${_suite} "${_count_${_suite}} + 1")
  endif()
endforeach()
set(_weights [==[@_weights@]==])
foreach(_suite IN LISTS _suites)
  add_test(@target@/${_suite} "${_exe}" "--gtest_filter=${_suite}.*")
  # COST orders a run without timings of earlier runs (a clean clone): suites with more tests start first,
  # so that no long suite starts last; a suite in THROWBENCH_SUITE_WEIGHTS counts each test that many times.
  set(_weight 1)
  foreach(_w IN LISTS _weights)
    if(_w MATCHES "^${_suite}=([0-9]+)$")
      set(_weight ${CMAKE_MATCH_1})
    endif()
  endforeach()
  math(EXPR _cost "${_count_${_suite}} * ${_weight}")
  set_tests_properties(@target@/${_suite} PROPERTIES ${_props} COST ${_cost})
endforeach()
]] @ONLY)
  file(GENERATE OUTPUT ${_file} INPUT ${_file}.in)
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
    # Six test files per translation unit: each parses GoogleTest, Eigen and the layers' headers, and
    # instantiates what its files share, once (problem's tests: 98 CPU-s as two units, 127 as four; 2.1 GB
    # for the largest unit).
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
  endif()
  if(THROWBENCH_SANITIZE)
    # The test files themselves unoptimized under the sanitizers: they are half the test build's compile
    # time, while the time the tests run is spent in the libraries (-Og, the model -O1). -Og would compile
    # them no faster than -O0 (docs/decisions.md, "The test build's time").
    target_compile_options(${target} PRIVATE -O0)
  endif()
  _throwbench_test_suites(${target} "${labels}" 900)
endfunction()

# Suites whose every test renders a report through Python (15-25 CPU-s each, more than most whole suites):
# counted 20 times, they start first in a clean clone's ctest instead of last, when they would run on alone.
set(THROWBENCH_SUITE_WEIGHTS "Report=20;ReportPatched=20")
throwbench_add_tests(problem)
throwbench_add_tests(integrators)
throwbench_add_tests(backends)
throwbench_add_tests(bench)
add_subdirectory(layering)
add_subdirectory(cluster)  # the suite on a real single-node Slurm (label cluster)
add_subdirectory(scripts)  # the measurement scripts (label scripts, heavy)
