// Step acceptance of the sqp backend: moving the iterate to an accepted point, with the QP's
// multipliers (Ipopt's sign convention) except on the rows the step leaves violated, and the BFGS update.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "backends/sqp/sqp_iterate.hpp"
#include "backends/sqp/sqp_qp.hpp"
#include "backends/sqp/sqp_step.hpp"

namespace tb::sqp {

class StepAcceptor {
 public:
  void init(int m) { elastic_row_.assign(m, 0); }
  /// Rows whose linearization the QP's step does not meet: they carry elastic multipliers +-nu_qp,
  /// which are not estimates of the NLP's.
  void mark_elastic(const QpResult& r, const Eigen::VectorXd& c);
  /// Moves the iterate to (w_new, c_new, f_new), evaluates its derivatives and updates BFGS with step.
  /// r: the QP whose multipliers are taken (none: the multipliers stay).
  void accept(SqpIterate& it, StepComputation& step_computation, const Eigen::VectorXd& w_new,
              const Eigen::VectorXd& c_new, double f_new, const QpResult* r, const Eigen::VectorXd& step);

 private:
  std::vector<char> elastic_row_;
};

}  // namespace tb::sqp
