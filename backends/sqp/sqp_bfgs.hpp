// Damped BFGS approximation of the Lagrangian Hessian for the sqp backend, block diagonal over the
// connected components of the NLP's Hessian sparsity pattern (partitioned quasi-Newton).
//
// Why blocks: for multiple shooting the Lagrangian is a sum of stage terms in (x_i, u_i), so its
// Hessian is block diagonal with 9 x 9 blocks and a BFGS update per block keeps that structure (and
// the sparsity of the KKT matrix) while each block learns its own curvature. A dense BFGS would fill
// the whole n x n block of the KKT matrix (816^2 for the paper's NLPs), which makes every
// factorization dense. Where the pattern couples every variable (small dense problems) this is the
// ordinary dense damped BFGS. A missing (empty) pattern is treated as one dense block.
//
// Each block is updated by Powell's damped BFGS formula (Nocedal & Wright, Procedure 18.2), which
// keeps it positive definite; the first update of a block scales it by y^T y / s^T y.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "backends/nlp/nlp.hpp"

namespace tb::sqp {

class BlockBfgs {
 public:
  /// Builds the blocks from the Hessian pattern (lower or upper triangle, duplicates allowed).
  void init(int n, const Sparsity& hessian_pattern);
  /// Lower-triangle pattern of the block-diagonal approximation (fixed).
  const Sparsity& pattern() const { return pattern_; }
  /// Values in the order of pattern().
  const std::vector<double>& values() const { return values_; }
  /// B = I, every block unscaled.
  void reset();
  /// Damped update with s = w+ - w and y = grad L(w+) - grad L(w) (same multipliers).
  void update(const Eigen::VectorXd& s, const Eigen::VectorXd& y);
  int num_blocks() const { return static_cast<int>(blocks_.size()); }
  int largest_block() const;

 private:
  struct Block {
    std::vector<int> vars;
    Eigen::MatrixXd B;
    bool scaled = false;
    int offset = 0;  // first entry in values_
  };
  void write_values();
  std::vector<Block> blocks_;
  Sparsity pattern_;
  std::vector<double> values_;
};

}  // namespace tb::sqp
