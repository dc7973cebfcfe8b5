// Ipopt's gradient-based NLP scaling (nlp_scaling_method = gradient-based), written once for the
// backends that scale the NLP themselves (the sparse SQP and SLSQP; Ipopt applies its own, the same rule).
//
//   s_f = min(1, g_max / ||grad f(w0)||_inf),   s_j = min(1, g_max / ||grad c_j(w0)||_inf),
//
// both floored at 1e-8 (Ipopt's nlp_scaling_min_value); the scaled NLP is  min s_f f  s.t.
// s_j g_l_j <= s_j c_j(w) <= s_j g_u_j. Rows take the norm over non-fixed columns only (Ipopt removes
// fixed variables before it scales).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "backends/nlp/nlp.hpp"

namespace tb {

struct NlpScaling {
  double s_f = 1;          ///< objective factor
  Eigen::VectorXd s_c;     ///< constraint row factors (size m)
};

/// The scaling from the gradient and the Jacobian values (order of `jac`) at the start point;
/// fixed[i] != 0 marks a fixed variable (w_l == w_u).
NlpScaling gradient_based_scaling(const Eigen::VectorXd& grad_f, const Eigen::VectorXd& jac_values,
                                  const Sparsity& jac, int m, const std::vector<char>& fixed,
                                  double g_max = 100.0);

}  // namespace tb
