// The SQP QP's reduced Newton matrix K = [s H + diag(dx), A^T; A, -diag(dy)] (backends/sqp/sqp_qp.hpp)
// assembled dense, with fixed variables and free rows decoupled as the sparse KKT does: the oracle of the
// tests of both factorizations (test_sqp_kkt.cpp, test_sqp_riccati.cpp).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "backends/nlp/nlp.hpp"

namespace tb::test_dense_newton {

/// h: the lower triangle of H (entries given twice are summed); a: the Jacobian's pattern.
inline Eigen::MatrixXd dense_newton_matrix(int n, int m, const Sparsity& h, const std::vector<double>& hv, double s,
                                           const Sparsity& a, const std::vector<double>& av,
                                           const Eigen::VectorXd& dx, const Eigen::VectorXd& dy,
                                           const std::vector<char>& fixed, const std::vector<char>& free_row) {
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
  for (int k = 0; k < h.nnz(); ++k) {
    K(h.rows[k], h.cols[k]) += s * hv[k];
    if (h.rows[k] != h.cols[k]) K(h.cols[k], h.rows[k]) += s * hv[k];
  }
  for (int k = 0; k < a.nnz(); ++k) K(n + a.rows[k], a.cols[k]) += av[k], K(a.cols[k], n + a.rows[k]) += av[k];
  for (int i = 0; i < n; ++i) K(i, i) += dx(i);
  for (int j = 0; j < m; ++j) K(n + j, n + j) = -dy(j);
  auto decouple = [&](int r, double d) {
    K.row(r).setZero();
    K.col(r).setZero();
    K(r, r) = d;
  };
  for (int i = 0; i < n; ++i)
    if (fixed[i]) decouple(i, 1.0);
  for (int j = 0; j < m; ++j)
    if (free_row[j]) decouple(n + j, -1.0);
  return K;
}

}  // namespace tb::test_dense_newton
