# The OCP with its stages, scenarios, the multiple-shooting transcription and the validation.
throwbench_layer(throwbench_ocp FOLDER problem/ocp
  DEPS throwbench_model throwbench_integrators throwbench_nlp)
