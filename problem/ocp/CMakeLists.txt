# The OCP with its stages, scenarios, the multiple-shooting transcription and the validation.
throwbench_layer(throwbench_ocp FOLDER problem/ocp
  DEPS throwbench_model throwbench_integrators throwbench_nlp)
# The transcription alone: its private types live in an anonymous namespace (which GCC refuses in a file
# included by a unity unit), and it is the layer's largest unit anyway.
set_source_files_properties(transcription.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
