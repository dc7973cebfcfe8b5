# The continuous-dynamics interface the integrators consume (dynamics.hpp), RK4 (AD derivatives) and
# CVODES (forward sensitivities) behind integrators/integrator.hpp.
throwbench_layer(throwbench_integrators FOLDER integrators
  DEPS throwbench_model
  PRIVATE_DEPS SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
               SUNDIALS::sunlinsoldense_shared)
