// A relative derivative checker for the tests: every entry of an exact derivative A is judged against a
// finite-difference estimate D by
//
//     err = |A - D| / max(|A|, floor * scale)
//
// (scale: the largest |A| of the entry's row, so a row's small entries, e.g. the O(1e-3) control columns
// of the RK4 defects, are judged relative to themselves down to floor times the row's size). D is
// Richardson-extrapolated central differences, (4 D(h/2) - D(h)) / 3 with error O(h^4), at a sweep of
// steps; an entry's error is the smallest over the sweep, so that neither truncation (large h) nor
// round-off (small h) can fail a correct entry, while a wrong entry is wrong at every step.
//
// Sparse derivatives are differenced by groups of structurally orthogonal columns (Curtis-Powell-Reid): one
// perturbation per group, read back through the pattern. Entries outside the pattern are not seen that way;
// the dense form (one column at a time) checks that they vanish.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "backends/nlp/nlp.hpp"

namespace tb::derivative_check {

using Fn = std::function<Eigen::VectorXd(const Eigen::VectorXd&)>;

struct Options {
  /// Base steps of the sweep, relative: h_j = step * max(1, |w_j|).
  std::vector<double> steps{1e-2, 1e-3};
  /// An entry smaller than floor * (its row's largest |A|) is judged against that size instead.
  double floor = 1e-6;
  /// |D| above which a structural zero counts as nonzero (dense check), relative to the row's scale.
  double zero_tol = 1e-8;
};

struct Report {
  double worst = 0;       ///< largest relative error over the checked entries
  int row = -1, col = -1;  ///< where
  double exact = 0, numeric = 0;
  int checked = 0;        ///< entries judged
  int nonzero_outside = 0;  ///< structural zeros with |A| != 0 or |D| > zero_tol * scale (dense check only)
  std::string describe() const {
    std::ostringstream o;
    o << "worst relative error " << worst << " at (" << row << ", " << col << "): exact " << exact << " vs fd "
      << numeric << " (" << checked << " entries";
    if (nonzero_outside) o << ", " << nonzero_outside << " structural zeros not zero";
    o << ")";
    return o.str();
  }
};

/// Richardson-extrapolated central difference of f along direction d (a step h in each perturbed entry).
inline Eigen::VectorXd richardson(const Fn& f, const Eigen::VectorXd& w, const Eigen::VectorXd& d) {
  auto central = [&](double s) { return Eigen::VectorXd((f(w + s * d) - f(w - s * d)) / (2 * s)); };
  return (4 * central(0.5) - central(1.0)) / 3;
}

/// Column groups in which no two columns share a row of the pattern (greedy colouring).
inline std::vector<std::vector<int>> column_groups(const Sparsity& p, int m, int n) {
  std::vector<std::vector<int>> rows_of(n), cols_of(m);
  for (int k = 0; k < p.nnz(); ++k) {
    rows_of[p.cols[k]].push_back(p.rows[k]);
    cols_of[p.rows[k]].push_back(p.cols[k]);
  }
  std::vector<int> color(n, -1);
  std::vector<int> mark;
  int colors = 0;
  for (int j = 0; j < n; ++j) {
    mark.assign(colors + 1, 0);
    for (int r : rows_of[j])
      for (int c : cols_of[r])
        if (color[c] >= 0) mark[color[c]] = 1;
    int k = 0;
    while (mark[k]) ++k;
    color[j] = k;
    colors = std::max(colors, k + 1);
  }
  std::vector<std::vector<int>> groups(colors);
  for (int j = 0; j < n; ++j) groups[color[j]].push_back(j);
  return groups;
}

namespace detail {
inline std::vector<double> row_scales(const Sparsity& p, const std::vector<double>& a, int m) {
  std::vector<double> s(m, 0.0);
  for (int k = 0; k < p.nnz(); ++k) s[p.rows[k]] = std::max(s[p.rows[k]], std::abs(a[k]));
  return s;
}
inline void judge(Report& r, int row, int col, double exact, double numeric, double size) {
  const double err = std::abs(exact - numeric) / size;
  if (err > r.worst || r.row < 0) {
    r.worst = std::max(r.worst, err);
    r.row = row;
    r.col = col;
    r.exact = exact;
    r.numeric = numeric;
  }
}
}  // namespace detail

/// Finite differences of the entries of a sparse m x n Jacobian of f at w: for each step of the sweep, one
/// Richardson difference per group of structurally orthogonal columns, read back through the pattern.
struct SparseDifferences {
  int m = 0;
  Sparsity q;                          ///< the pattern's distinct entries, in column order
  std::vector<std::vector<double>> d;  ///< per step, per entry of q
};

inline SparseDifferences sparse_differences(const Fn& f, const Eigen::VectorXd& w, int m, const Sparsity& p,
                                            const Options& o = {}) {
  const int n = static_cast<int>(w.size());
  std::vector<std::vector<int>> rows_of(n);
  for (int k = 0; k < p.nnz(); ++k) {
    auto& c = rows_of[p.cols[k]];
    if (std::find(c.begin(), c.end(), p.rows[k]) == c.end()) c.push_back(p.rows[k]);
  }
  SparseDifferences out;
  out.m = m;
  std::vector<int> start(n + 1, 0);
  for (int j = 0; j < n; ++j) {
    for (int r : rows_of[j]) out.q.rows.push_back(r), out.q.cols.push_back(j);
    start[j + 1] = out.q.nnz();
  }
  const auto groups = column_groups(out.q, m, n);
  for (double step : o.steps) {
    std::vector<double> dk(out.q.nnz(), 0.0);
    for (const auto& g : groups) {
      Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
      for (int j : g) d(j) = step * std::max(1.0, std::abs(w(j)));
      const Eigen::VectorXd D = richardson(f, w, d);
      // Each row of the group's columns belongs to one of them only.
      for (int j : g)
        for (int k = start[j]; k < start[j + 1]; ++k) dk[k] = D(out.q.rows[k]) / d(j);
    }
    out.d.push_back(std::move(dk));
  }
  return out;
}

/// Judges the entries `a` (in the order of pattern p, duplicates summed; p the pattern the differences were
/// taken with) against the differences: each entry's smallest relative error over the sweep.
inline Report judge_sparse(const SparseDifferences& diff, const Sparsity& p, const std::vector<double>& a,
                           const Options& o = {}) {
  const Sparsity& q = diff.q;
  std::vector<double> qa(q.nnz(), 0.0);
  std::vector<std::vector<int>> entries_of_col;
  for (int k = 0; k < q.nnz(); ++k) {
    if (q.cols[k] >= static_cast<int>(entries_of_col.size())) entries_of_col.resize(q.cols[k] + 1);
    entries_of_col[q.cols[k]].push_back(k);
  }
  for (int k = 0; k < p.nnz(); ++k)
    for (int e : entries_of_col.at(p.cols[k]))
      if (q.rows[e] == p.rows[k]) qa[e] += a[k];
  const std::vector<double> scale = detail::row_scales(q, qa, diff.m);
  Report r;
  for (int k = 0; k < q.nnz(); ++k) {
    const double size = std::max(std::abs(qa[k]), o.floor * std::max(scale[q.rows[k]], 1e-300));
    double best = std::numeric_limits<double>::infinity(), best_d = 0;
    for (const auto& d : diff.d)
      if (std::abs(qa[k] - d[k]) / size < best) best = std::abs(qa[k] - d[k]) / size, best_d = d[k];
    detail::judge(r, q.rows[k], q.cols[k], qa[k], best_d, size);
    ++r.checked;
  }
  return r;
}

/// Checks the entries `a` (in the order of pattern p; duplicates summed) of the m x n Jacobian of f at w.
inline Report check_sparse(const Fn& f, const Eigen::VectorXd& w, int m, const Sparsity& p,
                           const std::vector<double>& a, const Options& o = {}) {
  return judge_sparse(sparse_differences(f, w, m, p, o), p, a, o);
}

/// Checks a dense m x n Jacobian A of f at w, one column at a time; entries outside `in_pattern` must be
/// zero in A and in the differences.
inline Report check_dense(const Fn& f, const Eigen::VectorXd& w, const Eigen::MatrixXd& A,
                          const std::function<bool(int, int)>& in_pattern, const Options& o = {}) {
  const int m = static_cast<int>(A.rows()), n = static_cast<int>(A.cols());
  Eigen::MatrixXd best = Eigen::MatrixXd::Constant(m, n, std::numeric_limits<double>::infinity());
  Eigen::MatrixXd best_d = Eigen::MatrixXd::Zero(m, n);
  Eigen::VectorXd scale(m);
  for (int i = 0; i < m; ++i) scale(i) = std::max(A.row(i).cwiseAbs().maxCoeff(), 1e-300);
  for (double step : o.steps)
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
      d(j) = step * std::max(1.0, std::abs(w(j)));
      const Eigen::VectorXd D = richardson(f, w, d);
      for (int i = 0; i < m; ++i) {
        const double size = std::max(std::abs(A(i, j)), o.floor * scale(i));
        const double dij = D(i) / d(j);
        const double err = std::abs(A(i, j) - dij) / size;
        if (err < best(i, j)) best(i, j) = err, best_d(i, j) = dij;
      }
    }
  Report r;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < m; ++i) {
      if (!in_pattern(i, j)) {
        // A structural zero: zero in A, and differences that vanish at some step of the sweep.
        const double smallest = std::abs(best_d(i, j));
        if (A(i, j) != 0.0 || smallest > o.zero_tol * std::max(scale(i), 1.0)) ++r.nonzero_outside;
        continue;
      }
      detail::judge(r, i, j, A(i, j), best_d(i, j), std::max(std::abs(A(i, j)), o.floor * scale(i)));
      ++r.checked;
    }
  return r;
}

/// Judges a derivative A against a reference B computed another way (no differences: e.g. CVODES's forward
/// sensitivities against the AD Jacobian of RK4 with many substeps), entry by entry with the same rule.
inline Report compare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Options& o = {}) {
  Report r;
  for (int i = 0; i < A.rows(); ++i) {
    const double scale = std::max(A.row(i).cwiseAbs().maxCoeff(), 1e-300);
    for (int j = 0; j < A.cols(); ++j) {
      detail::judge(r, i, j, A(i, j), B(i, j), std::max(std::abs(A(i, j)), o.floor * scale));
      ++r.checked;
    }
  }
  return r;
}

}  // namespace tb::derivative_check
