# nlp/: the NLP contract, the solver interface, counting, the KKT measure, scaling. One folder per
# backend above it, fed only by that contract; factory/ chooses among them by name.
throwbench_layer(throwbench_nlp FOLDER backends/nlp DEPS throwbench_common Eigen3::Eigen)
throwbench_layer(throwbench_ipopt FOLDER backends/ipopt DEPS throwbench_nlp PRIVATE_DEPS PkgConfig::IPOPT)
throwbench_layer(throwbench_slsqp FOLDER backends/slsqp DEPS throwbench_nlp PRIVATE_DEPS NLopt::nlopt)
throwbench_layer(throwbench_sqp FOLDER backends/sqp DEPS throwbench_nlp PRIVATE_DEPS throwbench_suitesparse)
throwbench_layer(throwbench_backends FOLDER backends/factory
  DEPS throwbench_nlp PRIVATE_DEPS throwbench_ipopt throwbench_slsqp throwbench_sqp)
