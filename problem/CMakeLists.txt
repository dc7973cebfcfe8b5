# common/: what every layer may use (the clock, the TOML reader with its "file: key: reason" errors).
throwbench_layer(throwbench_common FOLDER problem/common)
# model/ (robot, the templated model, AD scalars: below the integrators) and ocp/ (the OCP,
# scenarios, transcription, validation: above the integrators and the NLP contract).
throwbench_layer(throwbench_model FOLDER problem/model
  DEPS throwbench_common Eigen3::Eigen PRIVATE_DEPS tomlplusplus::tomlplusplus)
# tb::source_dir() (built-in robots, scenarios and matrices are found below it); only this file knows it.
set_source_files_properties(model/robot.cpp PROPERTIES COMPILE_DEFINITIONS THROWBENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
