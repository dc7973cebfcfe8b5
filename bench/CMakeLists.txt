# execute/: a plan executed in MuJoCo with contacts (MJCF from RobotParams, tracking controller, verdict).
throwbench_layer(throwbench_execute FOLDER bench/execute
  DEPS throwbench_ocp mujoco::mujoco nlohmann_json::nlohmann_json)
# lib/: the experiment library (approach pipelines, the verified rule, run records, suite, max-range);
# cli/: argument parsing and printing; the executables `throwbench` and `throwbench-micro`.
throwbench_layer(throwbench_lib FOLDER bench/lib
  DEPS throwbench_ocp throwbench_backends throwbench_execute nlohmann_json::nlohmann_json
  PRIVATE_DEPS tomlplusplus::tomlplusplus)
throwbench_layer(throwbench_cli FOLDER bench/cli DEPS throwbench_lib CLI11::CLI11)
if(THROWBENCH_SANITIZE)
  # Records, CSV/JSON, scheduling and argument parsing unoptimized under the sanitizers, like the test files:
  # they are a third of the test build's compile time (nlohmann::json, CLI11), while the tests' run time
  # is spent in the model, integrators, transcription and backends (still -O1).
  target_compile_options(throwbench_lib PRIVATE -O0)
  target_compile_options(throwbench_cli PRIVATE -O0)
endif()

add_executable(throwbench throwbench_main.cpp)
target_link_libraries(throwbench PRIVATE throwbench_cli)

file(GLOB THROWBENCH_MICRO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/micro/*.cpp)
add_executable(throwbench-micro ${THROWBENCH_MICRO_SOURCES})
target_link_libraries(throwbench-micro PRIVATE throwbench_lib throwbench_sqp benchmark::benchmark)
