# One GoogleTest executable per tests/<folder>/test_*.cpp, mirroring the source folders.
# A file named test_*_heavy.cpp gets the label "heavy": it runs in the optimized build only
# (scripts/test.sh), e.g. dense SLSQP on paper-scale NLPs.
function(throwbench_add_tests folder)
  file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/test_*.cpp)
  foreach(_src ${_tests})
    get_filename_component(_name ${_src} NAME_WE)
    set(_target ${folder}_${_name})
    add_executable(${_target} ${_src})
    target_link_libraries(${_target} PRIVATE throwbench_cli throwbench_ipopt throwbench_slsqp throwbench_sqp GTest::gtest GTest::gtest_main mujoco::mujoco)
    target_include_directories(${_target} PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_definitions(${_target} PRIVATE THROWBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    set_target_properties(${_target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    if(_name MATCHES "_heavy$")
      set(_labels "heavy;${folder}")
    else()
      set(_labels "${folder}")
    endif()
    gtest_discover_tests(${_target} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} PROPERTIES LABELS "${_labels}" TIMEOUT 900)
  endforeach()
endfunction()

throwbench_add_tests(problem)
throwbench_add_tests(integrators)
throwbench_add_tests(backends)
throwbench_add_tests(bench)
add_subdirectory(layering)
