# common/: what every layer may use (the clock, the TOML reader with its "file: key: reason" errors, number text).
# toml_reader.hpp shows toml++'s table type, so toml++ is a public dependency.
throwbench_layer(throwbench_common FOLDER problem/common DEPS tomlplusplus::tomlplusplus)
# model/ (robot, the templated model, AD scalars: below the integrators) and ocp/ (the OCP,
# scenarios, transcription, validation: above the integrators and the NLP contract).
throwbench_layer(throwbench_model FOLDER problem/model
  DEPS throwbench_common Eigen3::Eigen)
if(THROWBENCH_SANITIZE)
  # The test build's libraries are at -Og (CMakePresets.json), the model at -O1: every test that integrates
  # or differentiates runs its code, and -O1 here saves the tests more time than it costs to compile.
  target_compile_options(throwbench_model PRIVATE -O1)
endif()
# tb::source_dir() (built-in robots, scenarios and matrices are found below it); only this file knows it.
set_source_files_properties(model/robot.cpp PROPERTIES COMPILE_DEFINITIONS THROWBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
