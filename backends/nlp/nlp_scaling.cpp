#include "backends/nlp/nlp_scaling.hpp"

#include <algorithm>
#include <cmath>

namespace tb {

NlpScaling gradient_based_scaling(const Eigen::VectorXd& grad_f, const Eigen::VectorXd& jac_values,
                                  const Sparsity& jac, int m, const std::vector<char>& fixed, double g_max) {
  constexpr double kMinValue = 1e-8;  // Ipopt's nlp_scaling_min_value
  NlpScaling s;
  const double gn = grad_f.lpNorm<Eigen::Infinity>();
  s.s_f = gn > g_max ? std::max(kMinValue, g_max / gn) : 1.0;
  s.s_c = Eigen::VectorXd::Ones(m);
  Eigen::VectorXd rmax = Eigen::VectorXd::Zero(m);
  for (int k = 0; k < jac.nnz(); ++k)
    if (!fixed[static_cast<size_t>(jac.cols[k])])
      rmax(jac.rows[k]) = std::max(rmax(jac.rows[k]), std::abs(jac_values(k)));
  for (int j = 0; j < m; ++j)
    if (rmax(j) > g_max) s.s_c(j) = std::max(kMinValue, g_max / rmax(j));
  return s;
}

}  // namespace tb
