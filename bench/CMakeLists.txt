# execute/: a plan executed in MuJoCo with contacts (MJCF from RobotParams, tracking controller, verdict).
throwbench_layer(throwbench_execute FOLDER bench/execute
  DEPS throwbench_ocp mujoco::mujoco nlohmann_json::nlohmann_json)
# lib/: the experiment library (approach pipelines, the verified rule, run records, suite, max-range);
# cli/: argument parsing and printing; the executables `throwbench` and `throwbench-micro`.
throwbench_layer(throwbench_lib FOLDER bench/lib
  DEPS throwbench_ocp throwbench_backends throwbench_execute nlohmann_json::nlohmann_json
  PRIVATE_DEPS tomlplusplus::tomlplusplus)
throwbench_layer(throwbench_cli FOLDER bench/cli DEPS throwbench_lib CLI11::CLI11)
# Records, CSV/JSON, scheduling and argument parsing (nlohmann::json, CLI11's header-only parser) are cold code
# and the larger part of the compile time: unoptimized under the sanitizers, like the test files, and at -O1 in
# the optimized builds. The run time of tests and benchmarks is in the model, integrators, transcription and
# backends, which keep the build type's optimization.
if(THROWBENCH_SANITIZE)
  set(_cold_opt -O0)
else()
  set(_cold_opt $<$<NOT:$<CONFIG:Debug>>:-O1>)
endif()
foreach(_cold throwbench_lib throwbench_cli)
  target_compile_options(${_cold} PRIVATE ${_cold_opt})
endforeach()
if(THROWBENCH_UNITY_BUILD)
  # The CLI's files all include CLI11, which costs more to parse than they cost to compile: one unit.
  set_target_properties(throwbench_lib PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
  set_target_properties(throwbench_cli PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
endif()

# `throwbench --version`: the project's version and the source tree's git commit, read at every build by
# cmake/VersionInfo.cmake (no network; "unknown" outside a git checkout); the file changes only with the commit.
set(_version_cpp ${CMAKE_CURRENT_BINARY_DIR}/version_info.cpp)
add_custom_target(throwbench_version_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION} -DOUT=${_version_cpp}
          -P ${PROJECT_SOURCE_DIR}/cmake/VersionInfo.cmake
  BYPRODUCTS ${_version_cpp}
  COMMENT "throwbench version and git commit"
  VERBATIM)
add_executable(throwbench throwbench_main.cpp ${_version_cpp})
add_dependencies(throwbench throwbench_version_info)
target_link_libraries(throwbench PRIVATE throwbench_cli)

file(GLOB THROWBENCH_MICRO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/micro/*.cpp)
add_executable(throwbench-micro ${THROWBENCH_MICRO_SOURCES})
target_link_libraries(throwbench-micro PRIVATE throwbench_lib throwbench_sqp benchmark::benchmark)
