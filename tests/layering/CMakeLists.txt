# Layering, checked twice:
#  layering.includes: every #include in problem/, integrators/, backends/, bench/ names a header of its
#    own layer or of one it links; the table comes from the targets' links (cmake/Layers.cmake), so the
#    rule is written down once. layering.includes_self_test runs the same check on fixture/, which breaks
#    it in each way it is meant to catch.
#  layering.upward_include_fails: the build enforces it. probe.cpp, compiled with the model layer's view
#    (linked to throwbench_model only), fails to build when it includes an OCP header; the same file with
#    a model header builds (layering.same_layer_include_builds, run first as a fixture), so the upward
#    probe cannot pass by failing for another reason.
# Debian's python3 (scripts/deps.sh) first: a version manager's shim on PATH takes seconds to start.
find_program(THROWBENCH_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(THROWBENCH_PYTHON3 python3 REQUIRED)

set(_table ${CMAKE_CURRENT_BINARY_DIR}/layers.txt)
throwbench_write_layer_table(${_table})
set(_check ${THROWBENCH_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_includes.py --table ${_table})
add_test(NAME layering.includes COMMAND ${_check} --root ${PROJECT_SOURCE_DIR})
add_test(NAME layering.includes_self_test COMMAND ${_check} --root ${CMAKE_CURRENT_SOURCE_DIR}/fixture
  --expect [[^problem/model/bad.hpp:5: .*scenario.hpp.*: not a header of this layer]]
  --expect [[^problem/model/bad.hpp:6: .*: relative include]]
  --expect [[^problem/model/bad.hpp:7: .*near.hpp.*: relative include]]
  --expect [[^problem/stray/stray.hpp: in no layer folder]])

foreach(_probe same_layer upward)
  add_library(layering_probe_${_probe} OBJECT EXCLUDE_FROM_ALL probe.cpp)
  target_link_libraries(layering_probe_${_probe} PRIVATE throwbench_model)
endforeach()
target_compile_definitions(layering_probe_upward PRIVATE THROWBENCH_LAYERING_UPWARD)
add_test(NAME layering.same_layer_include_builds
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target layering_probe_same_layer)
add_test(NAME layering.upward_include_fails
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target layering_probe_upward)
set_tests_properties(layering.same_layer_include_builds PROPERTIES FIXTURES_SETUP layering_probe)
set_tests_properties(layering.upward_include_fails PROPERTIES FIXTURES_REQUIRED layering_probe
  PASS_REGULAR_EXPRESSION "scenario.hpp: No such file or directory")
set_tests_properties(layering.same_layer_include_builds layering.upward_include_fails PROPERTIES
  ENVIRONMENT "LC_ALL=C" RESOURCE_LOCK build_tree TIMEOUT 300)
set_tests_properties(layering.includes layering.includes_self_test layering.same_layer_include_builds
  layering.upward_include_fails PROPERTIES LABELS layering)
