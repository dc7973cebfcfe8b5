#include "backends/sqp/sqp_bfgs.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace tb::sqp {

void BlockBfgs::init(int n, const Sparsity& hp) {
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  if (hp.nnz() == 0) {
    for (int i = 1; i < n; ++i) parent[find(i)] = find(0);
  }
  for (int k = 0; k < hp.nnz(); ++k) {
    const int a = find(hp.rows[k]), b = find(hp.cols[k]);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  std::vector<int> block_of(n, -1);
  blocks_.clear();
  for (int i = 0; i < n; ++i) {
    const int r = find(i);
    if (block_of[r] < 0) {
      block_of[r] = static_cast<int>(blocks_.size());
      blocks_.emplace_back();
    }
    blocks_[block_of[r]].vars.push_back(i);
  }
  pattern_ = Sparsity{};
  int offset = 0;
  for (auto& b : blocks_) {
    const int nb = static_cast<int>(b.vars.size());
    b.B = Eigen::MatrixXd::Identity(nb, nb);
    b.offset = offset;
    for (int c = 0; c < nb; ++c)
      for (int r = c; r < nb; ++r) {
        pattern_.rows.push_back(b.vars[r]);
        pattern_.cols.push_back(b.vars[c]);
        ++offset;
      }
  }
  values_.assign(offset, 0.0);
  write_values();
}

void BlockBfgs::reset() {
  for (auto& b : blocks_) {
    b.B.setIdentity();
    b.scaled = false;
  }
  write_values();
}

int BlockBfgs::largest_block() const {
  int mx = 0;
  for (const auto& b : blocks_) mx = std::max(mx, static_cast<int>(b.vars.size()));
  return mx;
}

void BlockBfgs::write_values() {
  for (const auto& b : blocks_) {
    const int nb = static_cast<int>(b.vars.size());
    int k = b.offset;
    for (int c = 0; c < nb; ++c)
      for (int r = c; r < nb; ++r) values_[k++] = b.B(r, c);
  }
}

void BlockBfgs::update(const Eigen::VectorXd& s, const Eigen::VectorXd& y) {
  for (auto& b : blocks_) {
    const int nb = static_cast<int>(b.vars.size());
    Eigen::VectorXd sb(nb), yb(nb);
    for (int i = 0; i < nb; ++i) sb(i) = s(b.vars[i]), yb(i) = y(b.vars[i]);
    const double ss = sb.squaredNorm();
    if (!(ss > 1e-24) || !yb.allFinite()) continue;
    double sy = sb.dot(yb);
    if (!b.scaled && sy > 0) {
      // Shanno-Phua initial scaling, once per block
      const double g = yb.squaredNorm() / sy;
      if (std::isfinite(g) && g > 0) b.B *= g;
      b.scaled = true;
    }
    const Eigen::VectorXd Bs = b.B * sb;
    const double sBs = sb.dot(Bs);
    if (!(sBs > 0)) continue;
    // Powell damping: r = theta y + (1 - theta) B s with s^T r >= 0.2 s^T B s
    const double theta = sy >= 0.2 * sBs ? 1.0 : 0.8 * sBs / (sBs - sy);
    const Eigen::VectorXd r = theta * yb + (1 - theta) * Bs;
    const double sr = sb.dot(r);
    if (!(sr > 0)) continue;
    b.B += r * r.transpose() / sr - Bs * Bs.transpose() / sBs;
    b.B = 0.5 * (b.B + b.B.transpose()).eval();
  }
  write_values();
}

}  // namespace tb::sqp
