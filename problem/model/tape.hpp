// A recorded expression tape of the templated model, for exact first and second derivatives at a fraction of
// the cost of second-order forward mode (problem/model/hyperdual.hpp).
//
// The model (model.hpp) is evaluated once with the tracing scalar Trace: every operation on a non-constant
// value appends a node (constants are folded, 0 and 1 factors dropped, repeated subexpressions shared), so the
// tape holds the straight-line program of the model's function with the robot's parameters baked in. The
// model takes no branch on a traced value (ground dynamics and balance margins, eqs. 3-6, 10), so one tape is
// exact at every point. Recording keeps only the nodes that reach an output and classifies each input:
//   dead      no output depends on it (x_b in the dynamics: the model is measured from the base),
//   linear    every path to an output is affine with constant coefficients (xd_b: it enters phi only as
//             the first component of qd_r, eq. 5): its Jacobian column is a constant, its Hessian row zero,
//   a lane    the rest: one tangent direction each in the evaluation below.
// TapeEval evaluates the tape forward (values and tangents in the lanes: the Jacobian) and, for a weight
// vector w, backward (the adjoints of w^T f), summing each nonlinear node's second-order term weighted by its
// adjoint: the Hessian of w^T f in the lanes. Most of the model's nodes depend on two lanes or fewer (the
// configuration's angles), so these terms are small outer products of sparse tangents.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

namespace tb {

/// Tracing scalar: a value (the recording point's, for comparisons) and its node in the tape being
/// recorded (-1: a constant, folded).
struct Trace {
  double v = 0.0;
  int id = -1;
  Trace() = default;
  Trace(double c) : v(c) {}  // NOLINT: implicit, as for double
  Trace(double value, int node) : v(value), id(node) {}
  bool constant() const { return id < 0; }
  Trace& operator+=(const Trace& b);
  Trace& operator-=(const Trace& b);
  Trace& operator*=(const Trace& b);
  Trace& operator/=(const Trace& b);
};

Trace operator+(const Trace& a, const Trace& b);
Trace operator-(const Trace& a, const Trace& b);
Trace operator*(const Trace& a, const Trace& b);
Trace operator/(const Trace& a, const Trace& b);
Trace operator-(const Trace& a);
Trace sin(const Trace& a);
Trace cos(const Trace& a);
Trace sqrt(const Trace& a);
inline bool operator<(const Trace& a, const Trace& b) { return a.v < b.v; }
inline bool operator>(const Trace& a, const Trace& b) { return a.v > b.v; }
inline bool operator<=(const Trace& a, const Trace& b) { return a.v <= b.v; }
inline bool operator>=(const Trace& a, const Trace& b) { return a.v >= b.v; }
inline bool operator==(const Trace& a, const Trace& b) { return a.v == b.v; }
inline bool operator!=(const Trace& a, const Trace& b) { return a.v != b.v; }

/// The straight-line program of f: R^n_in -> R^n_out, recorded from a templated function.
class Tape {
 public:
  static constexpr int kMaxLanes = 8;  // tangent directions per node (the evaluation's fixed stride)
  // SinOfCos / CosOfSin: sin / cos of an angle whose cos / sin node b precedes it (one sincos for the pair).
  enum class Op : std::uint8_t { Input, Const, Add, Sub, Mul, AddC, MulC, Sin, Cos, Sqrt, Recip, SinOfCos, CosOfSin };
  enum class InputClass : std::uint8_t { Dead, Linear, Lane };

  /// Records fn at the point z (the values only decide nothing: the program has no branch on them).
  /// Throws std::logic_error if more than kMaxLanes inputs enter the outputs nonlinearly.
  static Tape record(const Eigen::VectorXd& z,
                     const std::function<std::vector<Trace>(const std::vector<Trace>&)>& fn);

  int num_inputs() const { return n_in_; }
  int num_outputs() const { return static_cast<int>(out_.size()); }
  int num_nodes() const { return static_cast<int>(op_.size()); }
  int num_lanes() const { return static_cast<int>(lane_input_.size()); }
  InputClass input_class(int i) const { return class_[i]; }
  /// The input of lane l.
  int lane_input(int l) const { return lane_input_[l]; }

 private:
  friend class TapeEval;
  friend class TapeRecorder;
  int n_in_ = 0;
  std::vector<Op> op_;
  std::vector<int> a_, b_;     // operands (Input: the input's index in a_; b_ unused by unary ops)
  std::vector<double> c_;      // constant of AddC, MulC, Const
  std::vector<int> out_;       // output nodes
  std::vector<int> lane_of_node_;  // Input nodes: their lane, -1 otherwise
  std::vector<std::uint8_t> lanes_;  // the lanes a node's tangent may be nonzero in (bit l: lane l)
  // The leading lanes that hold them, 0, 2, 4 or kMaxLanes: the evaluation computes only these, the rest of
  // a node's tangent stays zero (most nodes depend on the two angles, lanes 0 and 1).
  std::vector<std::uint8_t> span_;
  std::uint64_t id_ = 0;  // one per recording (copies share it): whose zeros a TapeEval's tangents hold
  std::vector<int> lane_input_;
  std::vector<InputClass> class_;
  struct Entry {
    int row, col;
    double value;
  };
  std::vector<Entry> const_jac_;  // the Jacobian's nonzero entries in the linear inputs' columns
  // The program's arrays for the evaluation loops: auto [n, op, a, b, c, lanes, span] = tape.program().
  struct Program {
    int n;
    const Op* op;
    const int *a, *b;
    const double* c;
    const std::uint8_t *lanes, *span;
  };
  Program program() const {
    return {num_nodes(), op_.data(), a_.data(), b_.data(), c_.data(), lanes_.data(), span_.data()};
  }
};

/// Evaluation workspace (grown to the largest tape seen, then reused without allocating; not thread safe).
/// forward() names the tape; jacobian() and lane_hessian() refer to that tape and point, which must outlive them.
class TapeEval {
 public:
  /// Values and tangents of `tape` at z (tape.num_inputs() entries).
  void forward(const Tape& tape, const double* z);
  /// Values only (the same operations as forward(), so the same values to the bit).
  void values(const Tape& tape, const double* z);
  /// Values only at `count` points at once, the same operations per point as values() (the same values to the
  /// bit): input i of point p at Z[i * count + p], output o of point p written to out[o * count + p]. One pass
  /// per node over a chunk of kBatchChunk points, so the node's dispatch is paid once per chunk and its loop
  /// vectorizes.
  void values_batch(const Tape& tape, const double* Z, int count, double* out);
  /// A batch size whose values (a tape of ~250 nodes) stay in the first-level cache.
  static constexpr int kBatchChunk = 16;
  /// Values and tangents at `count` <= kBatchChunk points at once (Z as in values_batch()), the same operations
  /// per point as forward(): read them with batch_value() and batch_jacobian(), the Hessians with
  /// lane_hessian_batch() (a values_batch() on the same evaluator in between replaces that state).
  void forward_batch(const Tape& tape, const double* Z, int count);
  /// W_p = Hessian of w_p^T f in the lanes at each point p of the last forward_batch(), as lane_hessian() gives it
  /// after forward() (the same operations per point, so the same values): weight o of point p at w[o * count + p],
  /// W_p at W + p * Tape::kMaxLanes^2 (row-major, stride Tape::kMaxLanes). One reverse pass per node for all the points.
  void lane_hessian_batch(const double* w, double* W);
  double batch_value(int o, int p) const { return vf_[kBatchChunk * batch_tape_->out_[o] + p]; }
  /// J = df/dz at point p of the last forward_batch(), as jacobian() gives it after forward().
  template <class Mat>
  void batch_jacobian(int p, Mat& J) const {
    const Tape& T = *batch_tape_;
    J.setZero();
    for (const Tape::Entry& c : T.const_jac_) J(c.row, c.col) = c.value;
    for (int o = 0; o < T.num_outputs(); ++o)
      for (int l = 0; l < T.num_lanes(); ++l)
        J(o, T.lane_input_[l]) = tf_[(static_cast<std::size_t>(kL) * T.out_[o] + l) * kBatchChunk + p];
  }
  double value(int o) const { return v_[tape_->out_[o]]; }
  /// J = df/dz (num_outputs() x num_inputs()) at the last forward() point.
  template <class Mat>
  void jacobian(Mat& J) const {
    J.setZero();
    for (const Tape::Entry& c : tape_->const_jac_) J(c.row, c.col) = c.value;
    for (int o = 0; o < tape_->num_outputs(); ++o) {
      const double* t = &t_[kL * tape_->out_[o]];
      for (int l = 0; l < tape_->num_lanes(); ++l) J(o, tape_->lane_input_[l]) = t[l];
    }
  }
  /// W = Hessian of w^T f in the lanes (num_lanes() x num_lanes(), row-major with stride Tape::kMaxLanes) at
  /// the last forward() point; the dead and linear inputs' rows are zero and not computed.
  void lane_hessian(const double* w, double* W);
  /// Adds scale * (Hessian of w^T f) to H (num_inputs() x num_inputs()).
  template <class Mat>
  void add_hessian(const double* w, double scale, Mat& H) {
    double W[kL * kL];
    lane_hessian(w, W);
    add_lane_hessian(*tape_, W, scale, H);
  }
  /// H(lane_input(a), lane_input(b)) += scale * W(a, b): a lane Hessian (lane_hessian(), lane_hessian_batch())
  /// carried to the tape's inputs.
  template <class Mat>
  static void add_lane_hessian(const Tape& tape, const double* W, double scale, Mat& H) {
    const int L = tape.num_lanes();
    for (int a = 0; a < L; ++a)
      for (int b = 0; b < L; ++b) H(tape.lane_input_[a], tape.lane_input_[b]) += scale * W[kL * a + b];
  }
  const Tape& tape() const { return *tape_; }

 private:
  /// The workspaces sized for n nodes (grown, never shrunk: one evaluator serves several tapes).
  void reserve(int n);
  static constexpr int kL = Tape::kMaxLanes;
  const Tape* tape_ = nullptr;
  std::uint64_t zeros_of_ = 0;  // the tape whose lanes past each node's span t_ holds as zeros (0: none)
  std::vector<double> v_, t_, d1_, d2_, ab_;  // values, tangents, f' and f'' of unary nodes, adjoints
  // The batch sweeps (values_batch, forward_batch): the tape, values, d1 and tangents (node, lane, point) at the
  // stride kBatchChunk, and values_batch's chunk of inputs. The lanes past a node's span hold zeros for the tape
  // zeros_batch_of_ (0: none). Apart from forward()'s state, which jacobian() and lane_hessian() read.
  template <bool kTangents>
  void sweep_batch(const Tape& tape, const double* Z, int count);
  const Tape* batch_tape_ = nullptr;
  std::vector<double> vf_, d1f_, tf_, zb_;
  std::vector<double> abf_, mf_;  // lane_hessian_batch(): adjoints (node, point) and the half sums (lane, lane, point)
  int batch_count_ = 0;           // the points of the last forward_batch()
  std::uint64_t zeros_batch_of_ = 0;
};

}  // namespace tb

namespace Eigen {
template <>
struct NumTraits<tb::Trace> : NumTraits<double> {
  using Real = tb::Trace;
  using NonInteger = tb::Trace;
  using Nested = tb::Trace;
  using Literal = tb::Trace;
  enum { IsComplex = 0, IsInteger = 0, IsSigned = 1, RequireInitialization = 1, ReadCost = 1, AddCost = 1, MulCost = 1 };
};
}  // namespace Eigen
