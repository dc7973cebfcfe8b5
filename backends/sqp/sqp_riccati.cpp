#include "backends/sqp/sqp_riccati.hpp"

#include <algorithm>
#include <cmath>

#include "problem/common/clock.hpp"

namespace tb::sqp {

bool RiccatiKkt::analyze(int n, int m, const Sparsity& hess, const Sparsity& jac, const std::vector<char>& var_fixed,
                         const std::vector<char>& row_free, const StageLayout& layout, std::string* why) {
  auto fail = [why](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  if (std::string e = check_stage_layout(layout, n, m, jac, hess); !e.empty()) return fail(e);
  n_ = n;
  m_ = m;
  hess_ = hess;
  jac_ = jac;
  decoupled_.assign(n + m, 0);
  fixed_vars_.clear();
  free_rows_.clear();
  for (int i = 0; i < n && i < static_cast<int>(var_fixed.size()); ++i)
    if (var_fixed[i]) decoupled_[i] = 1, fixed_vars_.push_back(i);
  for (int j = 0; j < m && j < static_cast<int>(row_free.size()); ++j)
    if (row_free[j]) decoupled_[n + j] = 1, free_rows_.push_back(j);

  const int N = layout.num_stages();
  st_.assign(N, Stage{});
  std::vector<int> var_stage(n, -1), var_local(n, -1);
  // per row: stage, kind (0 kept dynamics, 2 path, 3 extra) and position in its list
  std::vector<int> row_stage(m, -1), row_kind(m, -1), row_pos(m, -1);
  for (int k = 0; k < N; ++k) {
    const StageLayout::Stage& ls = layout.stages[k];
    Stage& s = st_[k];
    s.nx = ls.nx;
    s.nu = ls.nu;
    s.nz = ls.nx + ls.nu;
    for (int i = 0; i < ls.nx; ++i) s.var.push_back(ls.x + i);
    for (int i = 0; i < ls.nu; ++i) s.var.push_back(ls.u + i);
    s.fixed.resize(s.nz);
    for (int a = 0; a < s.nz; ++a) {
      var_stage[s.var[a]] = k;
      var_local[s.var[a]] = a;
      s.fixed[a] = decoupled_[s.var[a]];
    }
  }
  for (int k = 0; k < N; ++k) {
    const StageLayout::Stage& ls = layout.stages[k];
    Stage& s = st_[k];
    for (int r = 0; r < ls.ndyn; ++r) {
      const int row = ls.dyn + r;
      if (decoupled_[n + row]) return fail("stage " + std::to_string(k) + ": dynamics row " + std::to_string(row) + " is free");
      if (decoupled_[layout.stages[k + 1].x + r]) {  // x_{k+1}[r] fixed: no coupling left, a path row
        row_stage[row] = k, row_kind[row] = 2, row_pos[row] = static_cast<int>(s.path.size());
        s.path.push_back(row);
      } else {
        row_stage[row] = k, row_kind[row] = 0, row_pos[row] = static_cast<int>(s.dyn.size());
        s.dyn.push_back(row);
        s.comp.push_back(r);
      }
    }
    for (int row : ls.path) {
      if (decoupled_[n + row]) continue;
      row_stage[row] = k, row_kind[row] = 2, row_pos[row] = static_cast<int>(s.path.size());
      s.path.push_back(row);
    }
  }
  extra_.clear();
  for (int row : layout.extra_rows) {
    if (decoupled_[n + row]) continue;
    row_kind[row] = 3, row_pos[row] = static_cast<int>(extra_.size());
    extra_.push_back(row);
  }

  hmap_.assign(hess.nnz(), HessEntry{});
  for (int e = 0; e < hess.nnz(); ++e) {
    const int r = hess.rows[e], c = hess.cols[e];
    if (decoupled_[r] || decoupled_[c]) continue;
    hmap_[e] = {var_stage[r], var_local[r], var_local[c]};
  }
  jmap_.assign(jac.nnz(), JacEntry{});
  std::vector<int> e_count(m, 0);
  for (int e = 0; e < jac.nnz(); ++e) {
    const int r = jac.rows[e], c = jac.cols[e];
    if (decoupled_[n + r] || decoupled_[c]) continue;
    const int kind = row_kind[r];
    if (kind == 3) {
      jmap_[e] = {3, -1, row_pos[r], c};
    } else if (var_stage[c] == row_stage[r]) {
      jmap_[e] = {kind == 0 ? 0 : 2, row_stage[r], row_pos[r], var_local[c]};
    } else {  // a dynamics row's entry on its own component of x_{k+1} (check_stage_layout)
      jmap_[e] = {1, row_stage[r], row_pos[r], 0};
      ++e_count[r];
    }
  }
  for (const Stage& s : st_)
    for (int row : s.dyn)
      if (e_count[row] == 0) return fail("dynamics row " + std::to_string(row) + " has no entry in x_{k+1}");

  for (int k = 0; k < N; ++k) {
    Stage& s = st_[k];
    const int ns = static_cast<int>(s.dyn.size()), np = static_cast<int>(s.path.size());
    s.H.setZero(s.nz, s.nz);
    s.F.setZero(ns, s.nz);
    s.e.setZero(ns);
    s.C.setZero(np, s.nz);
    s.sq.setZero(ns);
    s.Ps.setZero(ns, ns);
    s.W.setZero(ns, ns);
    s.Pt.setZero(ns, ns);
    s.M.setZero(s.nz, s.nz);
    s.K.setZero(s.nu, s.nx);
    s.P.setZero(s.nx, s.nx);
    s.g.setZero(s.nz);
    s.tu.setZero(s.nu);
    s.p.setZero(s.nx);
    s.z.setZero(s.nz);
    s.lam.setZero(ns);
    s.ps.setZero(ns);
  }
  E_.setZero(static_cast<int>(extra_.size()), n);
  X_.setZero(n + m, static_cast<int>(extra_.size()));
  hv_.assign(hess.nnz(), 0.0);
  jv_.assign(jac.nnz(), 0.0);
  dy_.setOnes(m);
  return true;
}

void RiccatiKkt::set_values(const double* hess_values, double hess_scale, const double* jac_values) {
  for (Stage& s : st_) {
    s.H.setZero();
    s.F.setZero();
    s.e.setZero();
    s.C.setZero();
  }
  E_.setZero();
  for (std::size_t e = 0; e < hmap_.size(); ++e) {
    hv_[e] = hess_scale * hess_values[e];
    const HessEntry& h = hmap_[e];
    if (h.stage < 0) continue;
    Stage& s = st_[h.stage];
    s.H(h.a, h.b) += hv_[e];
    if (h.a != h.b) s.H(h.b, h.a) += hv_[e];
  }
  for (std::size_t e = 0; e < jmap_.size(); ++e) {
    const double v = jv_[e] = jac_values[e];
    const JacEntry& j = jmap_[e];
    switch (j.kind) {
      case 0: st_[j.stage].F(j.row, j.col) += v; break;
      case 1: st_[j.stage].e(j.row) += v; break;
      case 2: st_[j.stage].C(j.row, j.col) += v; break;
      case 3: E_(j.row, j.col) += v; break;
      default: break;
    }
  }
  // F = -G / e: the dynamics normalized to x_{k+1} = F z + ...
  for (Stage& s : st_)
    for (int i = 0; i < s.F.rows(); ++i) s.F.row(i) *= -1.0 / s.e(i);
}

bool RiccatiKkt::chol(Eigen::LLT<Mat>& llt, const Mat& A) {
  if (A.rows() == 0) return true;
  llt.compute(A);
  if (llt.info() != Eigen::Success) return false;
  const auto d = llt.matrixLLT().diagonal();
  for (int i = 0; i < d.size(); ++i) {
    if (!(d(i) > 0) || !std::isfinite(d(i))) return false;
    pmin_ = std::min(pmin_, d(i) * d(i));
    pmax_ = std::max(pmax_, d(i) * d(i));
  }
  return true;
}

bool RiccatiKkt::factor(const Eigen::VectorXd& dx, const Eigen::VectorXd& dy, Inertia* inertia) {
  ScopedTimer t(seconds_);
  ++factorizations_;
  dy_ = dy;
  pmin_ = kInf;
  pmax_ = 0;
  Inertia wrong;  // reported when a pivot block is not positive definite
  wrong.positive = n_ - 1;
  wrong.negative = m_ + 1;
  auto report = [&](bool good) {
    if (inertia) *inertia = good ? Inertia{n_, m_, 0} : wrong;
    min_pivot_ratio_ = pmax_ > 0 ? pmin_ / pmax_ : 0;
    return true;
  };
  const int N = num_stages();
  for (int k = N - 1; k >= 0; --k) {
    Stage& s = st_[k];
    s.M = s.H;
    for (int a = 0; a < s.nz; ++a) s.M(a, a) = s.fixed[a] ? 1.0 : s.M(a, a) + dx(s.var[a]);
    for (int j = 0; j < s.C.rows(); ++j) s.M.noalias() += (1.0 / dy(s.path[j])) * s.C.row(j).transpose() * s.C.row(j);
    const int ns = static_cast<int>(s.dyn.size());
    if (ns > 0) {
      const Stage& nx = st_[k + 1];
      for (int i = 0; i < ns; ++i) {
        if (!(s.e(i) != 0) || !std::isfinite(s.e(i))) return false;
        s.sq(i) = std::sqrt(dy(s.dyn[i])) / std::abs(s.e(i));
        for (int j = 0; j < ns; ++j) s.Ps(i, j) = nx.P(s.comp[i], s.comp[j]);
      }
      // I + D^{1/2} P D^{1/2}: positive definite iff the pivot P + D^{-1} of x_{k+1} is
      Mat S = s.sq.asDiagonal() * s.Ps * s.sq.asDiagonal();
      S.diagonal().array() += 1.0;
      if (!chol(s.Ls, S)) return report(false);
      s.W = s.Ls.matrixL().solve(s.sq.asDiagonal() * s.Ps);
      s.Pt = s.Ps;
      s.Pt.noalias() -= s.W.transpose() * s.W;
      s.M.noalias() += s.F.transpose() * s.Pt * s.F;
    }
    if (!s.M.allFinite()) return false;
    if (s.nu > 0) {
      if (!chol(s.Luu, s.M.bottomRightCorner(s.nu, s.nu))) return report(false);
      s.K = s.Luu.solve(s.M.bottomLeftCorner(s.nu, s.nx));
      s.P = s.M.topLeftCorner(s.nx, s.nx);
      s.P.noalias() -= s.M.bottomLeftCorner(s.nu, s.nx).transpose() * s.K;
      s.P = 0.5 * (s.P + s.P.transpose()).eval();
    } else {
      s.P = s.M.topLeftCorner(s.nx, s.nx);
    }
  }
  if (N > 0 && !chol(L0_, st_[0].P)) return report(false);
  const int ne = num_extra_rows();
  if (ne > 0) {
    Vec v(n_ + m_);
    for (int q = 0; q < ne; ++q) {
      v.setZero();
      v.head(n_) = E_.row(q).transpose();
      solve_stages(v);
      X_.col(q) = v;
    }
    Mat Se = E_ * X_.topRows(n_);
    Se = 0.5 * (Se + Se.transpose()).eval();
    for (int q = 0; q < ne; ++q) Se(q, q) += dy(extra_[q]);
    if (!Se.allFinite()) return false;
    if (!chol(Le_, Se)) return report(false);
  }
  return report(true);
}

void RiccatiKkt::solve_stages(Vec& x) {
  const int N = num_stages();
  const double* b = x.data() + n_;
  for (int k = N - 1; k >= 0; --k) {
    Stage& s = st_[k];
    for (int a = 0; a < s.nz; ++a) s.g(a) = x(s.var[a]);
    for (int j = 0; j < s.C.rows(); ++j) s.g.noalias() += (b[s.path[j]] / dy_(s.path[j])) * s.C.row(j).transpose();
    const int ns = static_cast<int>(s.dyn.size());
    if (ns > 0) {
      const Stage& nx = st_[k + 1];
      for (int i = 0; i < ns; ++i) {
        s.ps(i) = nx.p(s.comp[i]);
        s.lam(i) = b[s.dyn[i]] / s.e(i);  // r, normalized
      }
      // p~ - P~ r, with p~ = (I + P D)^{-1} p = p - W^T L^{-1} D^{1/2} p
      Vec t = s.Ls.matrixL().solve(s.sq.cwiseProduct(s.ps));
      Vec q = s.ps - s.W.transpose() * t - s.Pt * s.lam;
      s.g.noalias() += s.F.transpose() * q;
    }
    if (s.nu > 0) {
      s.tu = s.Luu.solve(s.g.tail(s.nu));
      s.p = s.g.head(s.nx);
      s.p.noalias() -= s.M.bottomLeftCorner(s.nu, s.nx).transpose() * s.tu;
    } else {
      s.p = s.g.head(s.nx);
    }
  }
  if (N == 0) return;
  st_[0].z.head(st_[0].nx) = L0_.solve(st_[0].p);
  for (int k = 0; k < N; ++k) {
    Stage& s = st_[k];
    if (s.nu > 0) s.z.tail(s.nu) = s.tu - s.K * s.z.head(s.nx);
    for (int a = 0; a < s.nz; ++a) x(s.var[a]) = s.z(a);
    for (int j = 0; j < s.C.rows(); ++j) {
      const int row = s.path[j];
      x(n_ + row) = (s.C.row(j).dot(s.z) - b[row]) / dy_(row);
    }
    const int ns = static_cast<int>(s.dyn.size());
    if (k + 1 < N) {
      Stage& nx = st_[k + 1];
      nx.z.head(nx.nx) = nx.p;  // the components without dynamics are fixed: P's row is the unit row
      if (ns > 0) {
        // x_{k+1} = (I + D P)^{-1} (F z + r + D p),  (I + D P)^{-1} = I - D^{1/2} S^{-1} D^{1/2} P
        Vec v = s.F * s.z + s.lam + s.sq.cwiseAbs2().cwiseProduct(s.ps);
        Vec xs = v - s.sq.cwiseProduct(s.Ls.solve(s.sq.cwiseProduct(s.Ps * v)));
        Vec lam = s.ps - s.Ps * xs;
        for (int i = 0; i < ns; ++i) {
          nx.z(s.comp[i]) = xs(i);
          x(n_ + s.dyn[i]) = lam(i) / s.e(i);
        }
      }
    }
  }
}

void RiccatiKkt::solve(Eigen::VectorXd& x) {
  ScopedTimer t(seconds_);
  ++solves_;
  v0_ = x;
  solve_stages(x);
  const int ne = num_extra_rows();
  if (ne > 0) {
    Vec r(ne);
    for (int q = 0; q < ne; ++q) r(q) = E_.row(q).dot(x.head(n_)) - v0_(n_ + extra_[q]);
    const Vec nu = Le_.solve(r);
    x.noalias() -= X_ * nu;
    for (int q = 0; q < ne; ++q) x(n_ + extra_[q]) = nu(q);
  }
  for (int j : free_rows_) x(n_ + j) = -v0_(n_ + j);
}

void RiccatiKkt::multiply(const Eigen::VectorXd& dx, const Eigen::VectorXd& dy, const Eigen::VectorXd& x,
                          Eigen::VectorXd& y) const {
  y.setZero(n_ + m_);
  for (std::size_t e = 0; e < hmap_.size(); ++e) {
    if (hmap_[e].stage < 0) continue;
    const int r = hess_.rows[e], c = hess_.cols[e];
    y(r) += hv_[e] * x(c);
    if (r != c) y(c) += hv_[e] * x(r);
  }
  for (std::size_t e = 0; e < jmap_.size(); ++e) {
    if (jmap_[e].kind < 0) continue;
    const int r = n_ + jac_.rows[e], c = jac_.cols[e];
    y(r) += jv_[e] * x(c);
    y(c) += jv_[e] * x(r);
  }
  for (int i = 0; i < n_; ++i) y(i) += decoupled_[i] ? x(i) : dx(i) * x(i);
  for (int j = 0; j < m_; ++j) y(n_ + j) -= decoupled_[n_ + j] ? x(n_ + j) : dy(j) * x(n_ + j);
}

}  // namespace tb::sqp
