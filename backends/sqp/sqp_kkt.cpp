#include "backends/sqp/sqp_kkt.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

extern "C" {
#include <amd.h>
#include <camd.h>
#include <ldl.h>
}

#include "problem/common/clock.hpp"

namespace tb::sqp {
void SparseKkt::analyze(int n, int m, const Sparsity& hess, const Sparsity& jac, const std::vector<char>& var_fixed,
                        const std::vector<char>& row_free, KktOrdering ordering) {
  n_ = n;
  m_ = m;
  N_ = n + m;
  decoupled_.assign(N_, 0);
  diag_fixed_.assign(N_, 0.0);
  for (int i = 0; i < n && i < static_cast<int>(var_fixed.size()); ++i)
    if (var_fixed[i]) decoupled_[i] = 1, diag_fixed_[i] = 1.0;
  for (int j = 0; j < m && j < static_cast<int>(row_free.size()); ++j)
    if (row_free[j]) decoupled_[n + j] = 1, diag_fixed_[n + j] = -1.0;

  // Entries of the lower triangle of K in original numbering: H, A, then the full diagonal.
  const int nh = hess.nnz(), nj = jac.nnz();
  std::vector<int> er, ec;  // -1 marks a dropped entry
  er.reserve(nh + nj + N_);
  ec.reserve(nh + nj + N_);
  for (int k = 0; k < nh; ++k) {
    int r = hess.rows[k], c = hess.cols[k];
    if (r < 0 || c < 0 || r >= n || c >= n) throw std::invalid_argument("sqp: Hessian pattern entry out of range");
    if (r < c) std::swap(r, c);
    const bool drop = decoupled_[r] || decoupled_[c];
    er.push_back(drop ? -1 : r);
    ec.push_back(drop ? -1 : c);
  }
  for (int k = 0; k < nj; ++k) {
    const int r = jac.rows[k], c = jac.cols[k];
    if (r < 0 || c < 0 || r >= m || c >= n) throw std::invalid_argument("sqp: Jacobian pattern entry out of range");
    const bool drop = decoupled_[n + r] || decoupled_[c];
    er.push_back(drop ? -1 : n + r);
    ec.push_back(drop ? -1 : c);
  }
  for (int i = 0; i < N_; ++i) er.push_back(i), ec.push_back(i);
  const int ne = static_cast<int>(er.size());

  // Full symmetric pattern without the diagonal, for the ordering.
  std::vector<std::vector<int>> adj(N_);
  for (int k = 0; k < ne; ++k)
    if (er[k] >= 0 && er[k] != ec[k]) adj[er[k]].push_back(ec[k]), adj[ec[k]].push_back(er[k]);
  std::vector<int> sp(N_ + 1, 0), si;
  for (int i = 0; i < N_; ++i) {
    auto& a = adj[i];
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
    sp[i + 1] = sp[i] + static_cast<int>(a.size());
  }
  si.reserve(sp[N_]);
  for (auto& a : adj) si.insert(si.end(), a.begin(), a.end());
  adj.clear();

  P_.assign(N_, 0);
  if (N_ > 0) {
    int status;
    if (ordering == KktOrdering::kDualFirst) {
      std::vector<int> C(N_);
      for (int i = 0; i < N_; ++i) C[i] = i >= n ? 0 : 1;
      status = camd_order(N_, sp.data(), si.data(), P_.data(), nullptr, nullptr, C.data());
      if (status != CAMD_OK && status != CAMD_OK_BUT_JUMBLED) throw std::runtime_error("sqp: CAMD ordering failed");
    } else {
      status = amd_order(N_, sp.data(), si.data(), P_.data(), nullptr, nullptr);
      if (status != AMD_OK && status != AMD_OK_BUT_JUMBLED) throw std::runtime_error("sqp: AMD ordering failed");
    }
  }
  Pinv_.assign(N_, 0);
  for (int k = 0; k < N_; ++k) Pinv_[P_[k]] = k;

  // Permuted upper triangle in CSC: column max(Pinv), row min(Pinv).
  std::vector<std::vector<int>> colrows(N_);
  std::vector<int> ecol(ne, -1), erow(ne, -1);
  for (int k = 0; k < ne; ++k) {
    if (er[k] < 0) continue;
    const int a = Pinv_[er[k]], b = Pinv_[ec[k]];
    ecol[k] = std::max(a, b);
    erow[k] = std::min(a, b);
    colrows[ecol[k]].push_back(erow[k]);
  }
  Ap_.assign(N_ + 1, 0);
  Ai_.clear();
  for (int j = 0; j < N_; ++j) {
    auto& c = colrows[j];
    std::sort(c.begin(), c.end());
    c.erase(std::unique(c.begin(), c.end()), c.end());
    Ap_[j + 1] = Ap_[j] + static_cast<int>(c.size());
    Ai_.insert(Ai_.end(), c.begin(), c.end());
  }
  auto position = [&](int k) {
    if (ecol[k] < 0) return -1;
    const auto b = Ai_.begin() + Ap_[ecol[k]], e = Ai_.begin() + Ap_[ecol[k] + 1];
    return static_cast<int>(std::lower_bound(b, e, erow[k]) - Ai_.begin());
  };
  hess_pos_.resize(nh);
  jac_pos_.resize(nj);
  diag_pos_.resize(N_);
  for (int k = 0; k < nh; ++k) hess_pos_[k] = position(k);
  for (int k = 0; k < nj; ++k) jac_pos_[k] = position(nh + k);
  for (int i = 0; i < N_; ++i) diag_pos_[i] = position(nh + nj + i);
  Ax0_.assign(Ai_.size(), 0.0);
  Ax_.assign(Ai_.size(), 0.0);

  // Symbolic factorization, once.
  Lp_.assign(N_ + 1, 0);
  Parent_.assign(N_, 0);
  Lnz_.assign(N_, 0);
  Flag_.assign(N_, 0);
  Pattern_.assign(N_, 0);
  if (N_ > 0)
    ldl_symbolic(N_, Ap_.data(), Ai_.data(), Lp_.data(), Parent_.data(), Lnz_.data(), Flag_.data(), nullptr,
                 nullptr);
  Li_.assign(std::max(1, Lp_[N_]), 0);
  Lx_.assign(std::max(1, Lp_[N_]), 0.0);
  D_.assign(N_, 0.0);
  Y_.assign(N_, 0.0);
  work_.setZero(N_);
}

void SparseKkt::set_values(const double* hess_values, double hess_scale, const double* jac_values) {
  std::fill(Ax0_.begin(), Ax0_.end(), 0.0);
  for (std::size_t k = 0; k < hess_pos_.size(); ++k)
    if (hess_pos_[k] >= 0) Ax0_[hess_pos_[k]] += hess_scale * hess_values[k];
  for (std::size_t k = 0; k < jac_pos_.size(); ++k)
    if (jac_pos_[k] >= 0) Ax0_[jac_pos_[k]] += jac_values[k];
}

bool SparseKkt::factor(const Eigen::VectorXd& dx, const Eigen::VectorXd& dy, Inertia* inertia) {
  ScopedTimer t(seconds_);
  ++factorizations_;
  std::copy(Ax0_.begin(), Ax0_.end(), Ax_.begin());
  for (int i = 0; i < n_; ++i)
    Ax_[diag_pos_[i]] = decoupled_[i] ? diag_fixed_[i] : Ax_[diag_pos_[i]] + dx(i);
  for (int j = 0; j < m_; ++j) Ax_[diag_pos_[n_ + j]] = decoupled_[n_ + j] ? diag_fixed_[n_ + j] : -dy(j);
  Inertia in;
  if (N_ == 0) {
    if (inertia) *inertia = in;
    min_pivot_ratio_ = 1;
    return true;
  }
  const int d = ldl_numeric(N_, Ap_.data(), Ai_.data(), Ax_.data(), Lp_.data(), Parent_.data(), Lnz_.data(),
                            Li_.data(), Lx_.data(), D_.data(), Y_.data(), Pattern_.data(), Flag_.data(), nullptr,
                            nullptr);
  bool ok = d == N_;
  double dmin = kInf, dmax = 0;
  for (int k = 0; k < N_; ++k) {
    const double v = D_[k];
    if (!std::isfinite(v)) ok = false;
    if (v > 0) ++in.positive;
    else if (v < 0) ++in.negative;
    else ++in.zero;
    dmin = std::min(dmin, std::abs(v));
    dmax = std::max(dmax, std::abs(v));
  }
  if (d != N_) in.zero = std::max(in.zero, 1);
  min_pivot_ratio_ = dmax > 0 ? dmin / dmax : 0;
  if (inertia) *inertia = in;
  return ok;
}

void SparseKkt::solve(Eigen::VectorXd& x) {
  ScopedTimer t(seconds_);
  ++solves_;
  if (N_ == 0) return;
  double* w = work_.data();
  for (int k = 0; k < N_; ++k) w[k] = x(P_[k]);
  ldl_lsolve(N_, w, Lp_.data(), Li_.data(), Lx_.data());
  ldl_dsolve(N_, w, D_.data());
  ldl_ltsolve(N_, w, Lp_.data(), Li_.data(), Lx_.data());
  for (int k = 0; k < N_; ++k) x(P_[k]) = w[k];
}

void SparseKkt::multiply(const Eigen::VectorXd& dx, const Eigen::VectorXd& dy, const Eigen::VectorXd& x,
                         Eigen::VectorXd& y) const {
  // In the permuted order the columns are read in sequence with no index translation; each column of
  // the upper triangle ends with its diagonal entry (rows sorted, i <= j), which is taken from dx/dy.
  xp_.resize(N_);
  yp_.setZero(N_);
  for (int k = 0; k < N_; ++k) xp_(k) = x(P_[k]);
  const int* ap = Ap_.data();
  const int* ai = Ai_.data();
  const double* ax = Ax0_.data();
  double* yp = yp_.data();
  const double* xp = xp_.data();
  for (int j = 0; j < N_; ++j) {
    const double xj = xp[j];
    double acc = 0;
    const int end = ap[j + 1] - 1;  // the diagonal
    for (int p = ap[j]; p < end; ++p) {
      const int i = ai[p];
      acc += ax[p] * xp[i];
      yp[i] += ax[p] * xj;
    }
    yp[j] += acc;
  }
  y.resize(N_);
  for (int k = 0; k < N_; ++k) {
    const int o = P_[k];
    double diag;
    if (decoupled_[o]) diag = diag_fixed_[o];
    else if (o < n_) diag = Ax0_[diag_pos_[o]] + dx(o);
    else diag = -dy(o - n_);
    y(o) = yp[k] + diag * xp[k];
  }
}

}  // namespace tb::sqp
