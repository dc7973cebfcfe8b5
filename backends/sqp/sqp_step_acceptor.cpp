// Step acceptance of the sqp backend.
#include "backends/sqp/sqp_step_acceptor.hpp"

#include <cmath>

namespace tb::sqp {

void StepAcceptor::mark_elastic(const QpResult& r, const Eigen::VectorXd& c) {
  // Read from the QP's elastic variables, not from the linearized rows' values: those also hold the
  // interior point's own residual, up to tol (1 + ||c||) a row, and freezing the multipliers of rows
  // that only carry that residual stalls the iteration (docs/decisions.md, "SQP iteration").
  const int m = static_cast<int>(elastic_row_.size());
  for (int j = 0; j < m; ++j) elastic_row_[j] = r.elastic.size() == m && r.elastic(j) > 1e-9 * (1 + std::abs(c(j)));
}

void StepAcceptor::accept(SqpIterate& it, StepComputation& step_computation, const Eigen::VectorXd& w_new,
                          const Eigen::VectorXd& c_new, double f_new, const QpResult* r, const Eigen::VectorXd& step) {
  if (r) {
    for (int j = 0; j < it.m; ++j)
      if (!elastic_row_[j]) it.lambda(j) = r->y(j);
    it.zl = r->z_l;
    it.zu = r->z_u;
  }
  step_computation.before_move(it);
  it.w = w_new;
  it.c = c_new;
  it.f = f_new;
  it.eval_first(it.w);
  step_computation.after_move(it, step);
}

}  // namespace tb::sqp
