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
  // An extra row whose entries all lie in one stage is condensed there as a path row: bordered, its
  // curvature would be invisible to the stages' pivots (see the header).
  std::vector<int> single(m, -1);  // the one stage of the row's entries, -2 for several
  for (int e = 0; e < jac.nnz(); ++e) {
    const int r = jac.rows[e], c = jac.cols[e];
    if (decoupled_[n + r] || decoupled_[c]) continue;
    if (single[r] == -1) single[r] = var_stage[c];
    else if (single[r] != var_stage[c]) single[r] = -2;
  }
  extra_.clear();
  for (int row : layout.extra_rows) {
    if (decoupled_[n + row]) continue;
    if (single[row] >= 0) {
      Stage& s = st_[single[row]];
      row_stage[row] = single[row], row_kind[row] = 2, row_pos[row] = static_cast<int>(s.path.size());
      s.path.push_back(row);
      continue;
    }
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
    s.ns = ns;
    s.kernel = s.nx == 6 && s.nu == 3 && ns == 6 ? 1 : s.nx == 6 && s.nu == 0 && ns == 0 ? 2 : 0;
    s.comp_all = k + 1 < N && ns == st_[k + 1].nx;
    for (int i = 0; i < ns; ++i)
      if (s.comp[i] != i) s.comp_all = false;
    s.var0 = s.nz > 0 ? s.var[0] : -1;
    for (int a = 0; a < s.nz; ++a)
      if (s.var[a] != s.var[0] + a) s.var0 = -1;
    s.H.setZero(s.nz, s.nz);
    s.F.setZero(ns, s.nz);
    s.e.setZero(ns);
    s.einv.setZero(ns);
    s.Ct.setZero(s.nz, np);
    s.w.setZero(np);
    s.lg.setZero(ns);
    s.Luu.setZero(s.nu, s.nu);
    s.Muinv.setZero(s.nu, s.nu);
    s.L0.setZero(k == 0 ? s.nx : 0, k == 0 ? s.nx : 0);
    s.dinv.setZero(ns);
    s.Ps.setZero(ns, ns);
    s.W.setZero(ns, ns);
    s.Pt.setZero(ns, ns);
    s.M.setZero(s.nz, s.nz);
    s.K.setZero(s.nu, s.nx);
    s.P.setZero(s.nx, s.nx);
    s.tu.setZero(s.nu);
    s.p.setZero(s.nx);
    s.z.setZero(s.nz);
    s.lam.setZero(ns);
    s.ps.setZero(ns);
  }
  E_.setZero(static_cast<int>(extra_.size()), n);
  X_.setZero(n + m, static_cast<int>(extra_.size()));
  dy_.setOnes(m);
  return true;
}

void RiccatiKkt::set_values(const double* hess_values, double hess_scale, const double* jac_values) {
  for (Stage& s : st_) {
    s.H.setZero();
    s.F.setZero();
    s.e.setZero();
    s.Ct.setZero();
  }
  E_.setZero();
  for (std::size_t e = 0; e < hmap_.size(); ++e) {
    const HessEntry& h = hmap_[e];
    if (h.stage < 0) continue;
    const double v = hess_scale * hess_values[e];
    Stage& s = st_[h.stage];
    s.H(h.a, h.b) += v;
    if (h.a != h.b) s.H(h.b, h.a) += v;
  }
  for (std::size_t e = 0; e < jmap_.size(); ++e) {
    const double v = jac_values[e];
    const JacEntry& j = jmap_[e];
    switch (j.kind) {
      case 0: st_[j.stage].F(j.row, j.col) += v; break;
      case 1: st_[j.stage].e(j.row) += v; break;
      case 2: st_[j.stage].Ct(j.col, j.row) += v; break;
      case 3: E_(j.row, j.col) += v; break;
      default: break;
    }
  }
  // F = -G / e: the dynamics normalized to x_{k+1} = F z + ...
  for (Stage& s : st_) {
    s.einv = s.e.cwiseInverse();
    for (int i = 0; i < s.F.rows(); ++i) s.F.row(i) *= -1.0 / s.e(i);
  }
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

namespace {

// Small dense kernels on the stage blocks, written as plain loops: with fixed sizes they unroll and stay
// in registers, where Eigen's LLT and triangular solves with a matrix right-hand side take their generic
// blocked paths (TRSM and GEMM with packing), slower than the arithmetic for 3x3 and 6x6 blocks. The loops
// update independent entries in the inner loop (no chain of dependent additions); each entry's sum is
// taken in the order of the textbook formula.

// A = L L^T in place: L over A's lower triangle (its strict upper triangle neither read nor written).
// False unless every pivot is positive and finite (A positive definite). The elimination runs as
// LDL^T (Schur complement updates by t_i t_j / p), so the square roots are off its critical path;
// L(i, k) = t_i / sqrt(p_k) at the end.
template <class MatA>
bool riccati_llt_in_place(MatA& A) {
  constexpr int kMax = MatA::MaxRowsAtCompileTime;
  const Eigen::Index n = A.rows();
  Eigen::Matrix<double, MatA::RowsAtCompileTime, 1, 0, kMax, 1> t(n);
  #pragma GCC unroll 9
  for (Eigen::Index k = 0; k < n; ++k) {
    const double p = A(k, k);
    if (!(p > 0) || !(p < kInf)) return false;
    const double r = 1.0 / p;
    #pragma GCC unroll 9
    for (Eigen::Index i = k + 1; i < n; ++i) t(i) = A(i, k);
    #pragma GCC unroll 9
    for (Eigen::Index j = k + 1; j < n; ++j) {
      const double tj = t(j) * r;
      #pragma GCC unroll 9
      for (Eigen::Index i = j; i < n; ++i) A(i, j) -= t(i) * tj;
    }
  }
  #pragma GCC unroll 9
  for (Eigen::Index k = 0; k < n; ++k) {
    const double d = std::sqrt(A(k, k)), rd = 1.0 / d;
    A(k, k) = d;
    #pragma GCC unroll 9
    for (Eigen::Index i = k + 1; i < n; ++i) A(i, k) *= rd;
  }
  return true;
}

// X <- L^{-1} X (L lower triangular), row by row (one division per row: by its reciprocal)
template <class MatL, class MatX>
void riccati_lower_solve(const MatL& L, MatX& X) {
  const Eigen::Index n = L.rows();
  #pragma GCC unroll 9
  for (Eigen::Index i = 0; i < n; ++i) {
    #pragma GCC unroll 9
    for (Eigen::Index j = 0; j < i; ++j)
      for (Eigen::Index c = 0; c < X.cols(); ++c) X(i, c) -= L(i, j) * X(j, c);
    const double r = 1.0 / L(i, i);
    for (Eigen::Index c = 0; c < X.cols(); ++c) X(i, c) *= r;
  }
}

// X <- L^{-T} X (L lower triangular), row by row
template <class MatL, class MatX>
void riccati_lower_transpose_solve(const MatL& L, MatX& X) {
  const Eigen::Index n = L.rows();
  #pragma GCC unroll 9
  for (Eigen::Index i = n - 1; i >= 0; --i) {
    #pragma GCC unroll 9
    for (Eigen::Index j = i + 1; j < n; ++j)
      for (Eigen::Index c = 0; c < X.cols(); ++c) X(i, c) -= L(j, i) * X(j, c);
    const double r = 1.0 / L(i, i);
    for (Eigen::Index c = 0; c < X.cols(); ++c) X(i, c) *= r;
  }
}

// W = (L L^T)^{-1}
template <class MatL, class MatW>
void riccati_llt_inverse(const MatL& L, MatW& W) {
  W.setIdentity();
  riccati_lower_solve(L, W);
  riccati_lower_transpose_solve(L, W);
}

// the strict upper triangle of A from its lower triangle (A exactly symmetric)
template <class MatA>
void riccati_mirror_lower(MatA& A) {
  for (Eigen::Index j = 0; j < A.cols(); ++j)
      for (Eigen::Index i = j + 1; i < A.rows(); ++i) A(j, i) = A(i, j);
}

}  // namespace

// One stage's factorization and solve passes for sizes NX, NU (inputs) and NS (kept dynamics rows) known
// at compile time, or Eigen::Dynamic: fixed sizes keep the small blocks in registers and off the heap.
template <int NX, int NU, int NS>
struct RiccatiStageKernel {
  static constexpr int NZ = NX == Eigen::Dynamic || NU == Eigen::Dynamic ? Eigen::Dynamic : NX + NU;
  using MZ = Eigen::Matrix<double, NZ, NZ>;
  using VZ = Eigen::Matrix<double, NZ, 1>;
  using MS = Eigen::Matrix<double, NS, NS>;
  using VS = Eigen::Matrix<double, NS, 1>;
  using MSZ = Eigen::Matrix<double, NS, NZ>;
  using MU = Eigen::Matrix<double, NU, NU>;
  using MUX = Eigen::Matrix<double, NU, NX>;
  using MX = Eigen::Matrix<double, NX, NX>;
  using VX = Eigen::Matrix<double, NX, 1>;
  using VU = Eigen::Matrix<double, NU, 1>;
  using Stage = RiccatiKkt::Stage;
  // a stage size, a compile-time constant where the kernel fixes it (the loops then unroll)
  template <int Fixed>
  static constexpr int size(int runtime) { return Fixed == Eigen::Dynamic ? runtime : Fixed; }

  // M_k, its u elimination and P_k; 0 done, 1 a pivot block not positive definite, 2 breakdown.
  // The blocks are built in local matrices and stored into the stage at the end: stores through the
  // stage's pointers could alias every other input, which keeps the compiler from holding them in registers.
  static int factor(Stage& s, const Stage* next, const Eigen::VectorXd& dx, const Eigen::VectorXd& dy) {
    const int nx = size<NX>(s.nx), nu = size<NU>(s.nu), nz = size<NZ>(s.nz), ns = size<NS>(s.ns);
    MZ M = Eigen::Map<const MZ>(s.H.data(), nz, nz);
    for (int a = 0; a < nz; ++a) M(a, a) = s.fixed[a] ? 1.0 : M(a, a) + dx(s.var[a]);
    for (int j = 0; j < static_cast<int>(s.path.size()); ++j) {
      const double w = 1.0 / dy(s.path[j]);
      s.w(j) = w;
      const VZ c = Eigen::Map<const VZ>(s.Ct.col(j).data(), nz);
      // M += w c c^T on the lower triangle, mirrored
      for (int b = 0; b < nz; ++b) {
        const double wc = w * c(b);
        for (int a = b; a < nz; ++a) M(a, b) += c(a) * wc;
      }
    }
    if constexpr (NS != 0) if (ns > 0) {
      VS sq(ns);
      MS Ps(ns, ns);
      for (int i = 0; i < ns; ++i) {
        if (!(s.e(i) != 0) || !std::isfinite(s.e(i))) return 2;
        sq(i) = std::sqrt(dy(s.dyn[i])) / std::abs(s.e(i));
        if (!s.comp_all)
          for (int j = 0; j < ns; ++j) Ps(i, j) = next->P(s.comp[i], s.comp[j]);
      }
      if (s.comp_all) Ps = Eigen::Map<const MS>(next->P.data(), ns, ns);
      // G = P + D^{-1}, the pivot of x_{k+1}
      const VS dinv = sq.cwiseAbs2().cwiseInverse();
      MS L = Ps;
      L.diagonal() += dinv;
      if (!riccati_llt_in_place(L)) return 1;
      // G^{-1} explicitly: the solves then take two small products instead of triangular solves
      MS W(ns, ns);
      riccati_llt_inverse(L, W);
      // P~ = (P^{-1} + D)^{-1} = Y^T Y, Y = R^{-1} L_P^T, R R^T = I + L_P^T D L_P (L_P L_P^T = P) when P
      // is positive definite: a product, no cancellation, so P~ keeps its digits whether D is tiny
      // (equality rows, D^{-1} ~ 1e10: the G form below loses eps |D^{-1}| to cancellation) or P carries
      // barrier terms of 1e16. Otherwise (the tail alone not convex) the G form, exact as well.
      MS LP = Ps, T(ns, ns), Pt(ns, ns);
      bool product_form = riccati_llt_in_place(LP);
      if (product_form) {
        LP.template triangularView<Eigen::StrictlyUpper>().setZero();
        T.noalias() = (LP.transpose() * sq.cwiseAbs2().asDiagonal()).lazyProduct(LP);
        T.diagonal().array() += 1.0;
        product_form = riccati_llt_in_place(T);
      }
      const MSZ F = Eigen::Map<const MSZ>(s.F.data(), ns, nz);
      // lazy (coefficient-based) products: for these sizes Eigen would otherwise take its GEMM path
      if (product_form) {
        MS Y = LP.transpose();  // then R^{-1} L_P^T
        riccati_lower_solve(T, Y);
        Pt.noalias() = Y.transpose().lazyProduct(Y);
        riccati_mirror_lower(Pt);
        // F^T P~ F = (Y F)^T (Y F), on the lower triangle (mirrored below)
        const MSZ Z = Y.lazyProduct(F);
        for (int j = 0; j < nz; ++j)
          for (int i = j; i < nz; ++i) M(i, j) += Z.col(i).dot(Z.col(j));
      } else {
        for (int j = 0; j < ns; ++j)
          for (int i = 0; i < ns; ++i) Pt(i, j) = -(dinv(i) * W(i, j) * dinv(j)) + (i == j ? dinv(i) : 0.0);
        const MSZ PtF = Pt.lazyProduct(F);
        M.noalias() += F.transpose().lazyProduct(PtF);
      }
      Eigen::Map<VS>(s.dinv.data(), ns) = dinv;
      Eigen::Map<MS>(s.Ps.data(), ns, ns) = Ps;
      Eigen::Map<VS>(s.lg.data(), ns) = L.diagonal();
      Eigen::Map<MS>(s.W.data(), ns, ns) = W;
      Eigen::Map<MS>(s.Pt.data(), ns, ns) = Pt;
    }
    riccati_mirror_lower(M);  // exactly symmetric
    if (!M.allFinite()) return 2;
    Eigen::Map<MZ>(s.M.data(), nz, nz) = M;
    Eigen::Map<MX> P(s.P.data(), nx, nx);
    if constexpr (NU != 0) if (nu > 0) {
      MU Luu = M.template block<NU, NU>(nx, nx, nu, nu);
      if (!riccati_llt_in_place(Luu)) return 1;
      MU Muinv(nu, nu);
      riccati_llt_inverse(Luu, Muinv);
      const MUX Mux = M.template block<NU, NX>(nx, 0, nu, nx);
      Eigen::Map<MUX>(s.K.data(), nu, nx).noalias() = Muinv.lazyProduct(Mux);
      // P = M_xx - (L_uu^{-1} M_ux)^T (L_uu^{-1} M_ux): symmetric by construction, no explicit inverse
      MUX Y = Mux;
      riccati_lower_solve(Luu, Y);
      MX Pk = M.template block<NX, NX>(0, 0, nx, nx);
      Pk.noalias() -= Y.transpose().lazyProduct(Y);
      riccati_mirror_lower(Pk);
      P = Pk;
      Eigen::Map<MU>(s.Luu.data(), nu, nu) = Luu;
      Eigen::Map<MU>(s.Muinv.data(), nu, nu) = Muinv;
      return 0;
    }
    P = M.template block<NX, NX>(0, 0, nx, nx);
    return 0;
  }

  // z_k's entries of x (contiguous in w for the transcription's stages)
  static VZ gather(const Stage& s, const Eigen::VectorXd& x, int nz) {
    if (s.var0 >= 0) return x.template segment<NZ>(s.var0, nz);
    VZ z(nz);
    for (int a = 0; a < nz; ++a) z(a) = x(s.var[a]);
    return z;
  }

  // g_k and p_k from the right-hand side (x: primal then rows) and p_{k+1}; as in factor(), locals
  // stored into the stage at the end
  static void backward(Stage& s, const Stage* next, const Eigen::VectorXd& x, int n) {
    const int nx = size<NX>(s.nx), nu = size<NU>(s.nu), nz = size<NZ>(s.nz), ns = size<NS>(s.ns);
    const double* b = x.data() + n;
    VZ g = gather(s, x, nz);
    for (int j = 0; j < static_cast<int>(s.path.size()); ++j)
      g.noalias() += (b[s.path[j]] * s.w(j)) * Eigen::Map<const VZ>(s.Ct.col(j).data(), nz);
    if constexpr (NS != 0) if (ns > 0) {
      VS ps(ns), rn(ns);
      for (int i = 0; i < ns; ++i) rn(i) = b[s.dyn[i]] * s.einv(i);
      if (s.comp_all) ps = Eigen::Map<const VS>(next->p.data(), ns);
      else
        for (int i = 0; i < ns; ++i) ps(i) = next->p(s.comp[i]);
      // p~ - P~ r
      const Eigen::Map<const VS> dinv(s.dinv.data(), ns);
      const Eigen::Map<const MS> Ginv(s.W.data(), ns, ns), Pt(s.Pt.data(), ns, ns);
      VS q = (Ginv * ps).cwiseProduct(dinv);  // p~ = (I + P D)^{-1} p = D^{-1} G^{-1} p
      q.noalias() -= Pt * rn;
      g.noalias() += Eigen::Map<const MSZ>(s.F.data(), ns, nz).transpose() * q;
      Eigen::Map<VS>(s.ps.data(), ns) = ps;
      Eigen::Map<VS>(s.lam.data(), ns) = rn;
    }
    VX p = g.template segment<NX>(0, nx);
    if constexpr (NU != 0) if (nu > 0) {
      const VU tu = Eigen::Map<const MU>(s.Muinv.data(), nu, nu) * g.template segment<NU>(nx, nu);
      p.noalias() -= Eigen::Map<const MZ>(s.M.data(), nz, nz).template block<NU, NX>(nx, 0, nu, nx).transpose() * tu;
      Eigen::Map<VU>(s.tu.data(), nu) = tu;
    }
    Eigen::Map<VX>(s.p.data(), nx) = p;
  }

  // y += the stage's part of K x (its z and row entries, and the dynamics' term in x_{k+1})
  static void multiply(const Stage& s, const Stage* next, const Eigen::VectorXd& dx, const Eigen::VectorXd& dy,
                       const Eigen::VectorXd& x, Eigen::VectorXd& y, int n) {
    const int nz = size<NZ>(s.nz), ns = size<NS>(s.ns);
    const VZ z = gather(s, x, nz);
    VZ yz(nz);
    // lazy products: with a depth of 9 Eigen would call its generic matrix-vector kernel
    yz.noalias() = Eigen::Map<const MZ>(s.H.data(), nz, nz).lazyProduct(z);
    for (int j = 0; j < static_cast<int>(s.path.size()); ++j) {
      const int row = s.path[j];
      const Eigen::Map<const VZ> c(s.Ct.col(j).data(), nz);
      y(n + row) = c.dot(z) - dy(row) * x(n + row);
      yz.noalias() += x(n + row) * c;
    }
    if constexpr (NS != 0) if (ns > 0) {
      // row i: e_i (x_{k+1}[comp_i] - F_i z) - D_i lambda_i; its column: -e_i F_i^T in z, e_i in x_{k+1}
      const Eigen::Map<const MSZ> F(s.F.data(), ns, nz);
      VS el(ns), xn(ns);
      for (int i = 0; i < ns; ++i) {
        el(i) = s.e(i) * x(n + s.dyn[i]);
        xn(i) = x(next->var[s.comp[i]]);
      }
      const VS Fz = F.lazyProduct(z);
      for (int i = 0; i < ns; ++i) {
        y(n + s.dyn[i]) = s.e(i) * (xn(i) - Fz(i)) - dy(s.dyn[i]) * x(n + s.dyn[i]);
        y(next->var[s.comp[i]]) += el(i);
      }
      yz.noalias() -= F.transpose() * el;
    }
    for (int a = 0; a < nz; ++a) {
      const int i = s.var[a];
      y(i) += s.fixed[a] ? z(a) : yz(a) + dx(i) * z(a);
    }
  }

  // z_k from x_k, the multipliers of the stage's rows, and x_{k+1}
  static void forward(Stage& s, Stage* next, Eigen::VectorXd& x, int n, const Eigen::VectorXd& dy) {
    const int nx = size<NX>(s.nx), nu = size<NU>(s.nu), nz = size<NZ>(s.nz), ns = size<NS>(s.ns);
    VZ z = Eigen::Map<const VZ>(s.z.data(), nz);
    if constexpr (NU != 0) if (nu > 0) {
      VU zu = Eigen::Map<const VU>(s.tu.data(), nu);
      zu.noalias() -= Eigen::Map<const MUX>(s.K.data(), nu, nx) * z.template segment<NX>(0, nx);
      z.template segment<NU>(nx, nu) = zu;
    }
    if (s.var0 >= 0) x.template segment<NZ>(s.var0, nz) = z;
    else
      for (int a = 0; a < nz; ++a) x(s.var[a]) = z(a);
    for (int j = 0; j < static_cast<int>(s.path.size()); ++j) {
      const int row = s.path[j];
      x(n + row) = (Eigen::Map<const VZ>(s.Ct.col(j).data(), nz).dot(z) - x(n + row)) / dy(row);
    }
    if (!next) return;
    if (!s.comp_all) next->z.head(next->nx) = next->p;  // the components without dynamics are fixed: P's row is the unit row
    if constexpr (NS != 0) if (ns > 0) {
      // x_{k+1} = (I + D P)^{-1} (F z + r + D p),  (I + D P)^{-1} = G^{-1} D^{-1}
      const Eigen::Map<const VS> dinv(s.dinv.data(), ns), ps(s.ps.data(), ns), rn(s.lam.data(), ns);
      const Eigen::Map<const MS> Ps(s.Ps.data(), ns, ns);
      VS v = rn;
      v.noalias() += Eigen::Map<const MSZ>(s.F.data(), ns, nz).lazyProduct(z);
      // x_{k+1} = G^{-1} (D^{-1} (F z + r) + p)
      const VS xs = Eigen::Map<const MS>(s.W.data(), ns, ns) * (v.cwiseProduct(dinv) + ps);
      VS lam = ps;
      lam.noalias() -= Ps * xs;
      if (s.comp_all) Eigen::Map<VS>(next->z.data(), ns) = xs;
      else
        for (int i = 0; i < ns; ++i) next->z(s.comp[i]) = xs(i);
      for (int i = 0; i < ns; ++i) x(n + s.dyn[i]) = lam(i) * s.einv(i);
    }
  }
};

namespace {

using KernelDyn = RiccatiStageKernel<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>;
using Kernel1 = RiccatiStageKernel<6, 3, 6>;  // a stage of the robot's transcription: nx 6, nu 3, 6 defects
using Kernel2 = RiccatiStageKernel<6, 0, 0>;  // its last stage: x_N alone

}  // namespace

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
    const Stage* next = k + 1 < N ? &st_[k + 1] : nullptr;
    const int r = s.kernel == 1   ? Kernel1::factor(s, next, dx, dy)
                  : s.kernel == 2 ? Kernel2::factor(s, next, dx, dy)
                                  : KernelDyn::factor(s, next, dx, dy);
    if (r == 2) return false;
    if (r == 1) return report(false);
    track_pivots(s.lg);
    track_pivots(s.Luu.diagonal());
  }
  if (N > 0) {
    Stage& s0 = st_[0];
    s0.L0 = s0.P;
    if (!riccati_llt_in_place(s0.L0)) return report(false);
    track_pivots(s0.L0.diagonal());
  }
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
  for (int k = N - 1; k >= 0; --k) {
    Stage& s = st_[k];
    const Stage* next = k + 1 < N ? &st_[k + 1] : nullptr;
    if (s.kernel == 1) Kernel1::backward(s, next, x, n_);
    else if (s.kernel == 2) Kernel2::backward(s, next, x, n_);
    else KernelDyn::backward(s, next, x, n_);
  }
  if (N == 0) return;
  Stage& s0 = st_[0];
  s0.z.head(s0.nx) = s0.p;
  auto z0 = s0.z.head(s0.nx);  // x_0 = P_0^{-1} p_0
  riccati_lower_solve(s0.L0, z0);
  riccati_lower_transpose_solve(s0.L0, z0);
  for (int k = 0; k < N; ++k) {
    Stage& s = st_[k];
    Stage* next = k + 1 < N ? &st_[k + 1] : nullptr;
    if (s.kernel == 1) Kernel1::forward(s, next, x, n_, dy_);
    else if (s.kernel == 2) Kernel2::forward(s, next, x, n_, dy_);
    else KernelDyn::forward(s, next, x, n_, dy_);
  }
}

void RiccatiKkt::solve(Eigen::VectorXd& x) {
  ScopedTimer t(seconds_);
  ++solves_;
  // the right-hand side's entries read after the stage solve: extra rows, then free rows
  const int ne = num_extra_rows(), nf = static_cast<int>(free_rows_.size());
  v0_.resize(ne + nf);
  for (int q = 0; q < ne; ++q) v0_(q) = x(n_ + extra_[q]);
  for (int f = 0; f < nf; ++f) v0_(ne + f) = x(n_ + free_rows_[f]);
  solve_stages(x);
  if (ne > 0) {
    Vec r(ne);
    for (int q = 0; q < ne; ++q) r(q) = E_.row(q).dot(x.head(n_)) - v0_(q);
    const Vec nu = Le_.solve(r);
    x.noalias() -= X_ * nu;
    for (int q = 0; q < ne; ++q) x(n_ + extra_[q]) = nu(q);
  }
  for (int f = 0; f < nf; ++f) x(n_ + free_rows_[f]) = -v0_(ne + f);
}

void RiccatiKkt::multiply(const Eigen::VectorXd& dx, const Eigen::VectorXd& dy, const Eigen::VectorXd& x,
                          Eigen::VectorXd& y) const {
  // In stage form, from the blocks set_values() filled: the same base values as the patterns'.
  y.setZero(n_ + m_);
  const int N = num_stages();
  for (int k = N - 1; k >= 0; --k) {  // backwards: stage k adds its dynamics' term to x_{k+1}'s entries first
    const Stage& s = st_[k];
    const Stage* next = k + 1 < N ? &st_[k + 1] : nullptr;
    if (s.kernel == 1) Kernel1::multiply(s, next, dx, dy, x, y, n_);
    else if (s.kernel == 2) Kernel2::multiply(s, next, dx, dy, x, y, n_);
    else KernelDyn::multiply(s, next, dx, dy, x, y, n_);
  }
  for (int q = 0; q < num_extra_rows(); ++q) {
    const int row = extra_[q];
    y(n_ + row) = E_.row(q).dot(x.head(n_)) - dy(row) * x(n_ + row);
    y.head(n_) += x(n_ + row) * E_.row(q).transpose();
  }
  for (int j : free_rows_) y(n_ + j) = -x(n_ + j);
}

}  // namespace tb::sqp
