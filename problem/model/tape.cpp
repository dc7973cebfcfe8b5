#include "problem/model/tape.hpp"

#include <cmath>
#include <algorithm>
#include <atomic>
#include <cstring>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace tb {

using Op = Tape::Op;

// The tape being recorded by this thread (Tape::record sets it for the duration of fn).
class TapeRecorder {
 public:
  Tape& t;
  explicit TapeRecorder(Tape& tape) : t(tape) {}

  Op op(int id) const { return t.op_[id]; }
  int arg(int id) const { return t.a_[id]; }
  double konst(int id) const { return t.c_[id]; }

  int node(Op op, int a, int b, double c) {
    Key k{op, a, b, c};
    auto it = cse_.find(k);
    if (it != cse_.end()) return it->second;
    const int id = static_cast<int>(t.op_.size());
    t.op_.push_back(op);
    t.a_.push_back(a);
    t.b_.push_back(b);
    t.c_.push_back(c);
    cse_.emplace(k, id);
    return id;
  }

 private:
  struct Key {
    Op op;
    int a, b;
    double c;
    bool operator==(const Key& o) const {
      return op == o.op && a == o.a && b == o.b && std::memcmp(&c, &o.c, sizeof c) == 0;
    }
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      std::uint64_t bits;
      std::memcpy(&bits, &k.c, sizeof bits);
      std::size_t h = static_cast<std::size_t>(k.op);
      h = h * 1000003u ^ static_cast<std::size_t>(k.a);
      h = h * 1000003u ^ static_cast<std::size_t>(k.b);
      h = h * 1000003u ^ static_cast<std::size_t>(bits ^ (bits >> 29));
      return h;
    }
  };
  std::unordered_map<Key, int, KeyHash> cse_;
};

namespace {

thread_local TapeRecorder* g_recorder = nullptr;

TapeRecorder& recorder() {
  if (!g_recorder) throw std::logic_error("Trace: an operation on a traced value outside Tape::record");
  return *g_recorder;
}

Trace make(double v, Op op, int a, int b = -1, double c = 0.0) { return Trace(v, recorder().node(op, a, b, c)); }

// (x + c1) + c2 and (c1 x) c2 fold into one node (the model's masses times lengths times g).
Trace add_c(const Trace& a, double c) {
  if (c == 0.0) return a;
  const TapeRecorder& r = recorder();
  if (r.op(a.id) == Op::AddC) return make(a.v + c, Op::AddC, r.arg(a.id), -1, r.konst(a.id) + c);
  return make(a.v + c, Op::AddC, a.id, -1, c);
}
Trace mul_c(const Trace& a, double c) {
  if (c == 0.0) return Trace(0.0);
  if (c == 1.0) return a;
  const TapeRecorder& r = recorder();
  if (r.op(a.id) == Op::MulC) return make(a.v * c, Op::MulC, r.arg(a.id), -1, r.konst(a.id) * c);
  return make(a.v * c, Op::MulC, a.id, -1, c);
}
Trace recip(const Trace& a) { return make(1.0 / a.v, Op::Recip, a.id); }

}  // namespace

Trace operator+(const Trace& a, const Trace& b) {
  if (a.constant() && b.constant()) return Trace(a.v + b.v);
  if (a.constant()) return add_c(b, a.v);
  if (b.constant()) return add_c(a, b.v);
  // commutative: one node for a + b and b + a
  return make(a.v + b.v, Op::Add, std::min(a.id, b.id), std::max(a.id, b.id));
}

Trace operator-(const Trace& a, const Trace& b) {
  if (a.constant() && b.constant()) return Trace(a.v - b.v);
  if (b.constant()) return add_c(a, -b.v);
  if (a.constant()) return add_c(mul_c(b, -1.0), a.v);
  if (a.id == b.id) return Trace(0.0);
  return make(a.v - b.v, Op::Sub, a.id, b.id);
}

Trace operator*(const Trace& a, const Trace& b) {
  if (a.constant() && b.constant()) return Trace(a.v * b.v);
  if (a.constant()) return mul_c(b, a.v);
  if (b.constant()) return mul_c(a, b.v);
  return make(a.v * b.v, Op::Mul, std::min(a.id, b.id), std::max(a.id, b.id));
}

Trace operator/(const Trace& a, const Trace& b) {
  if (a.constant() && b.constant()) return Trace(a.v / b.v);
  if (b.constant()) return mul_c(a, 1.0 / b.v);
  if (a.constant()) return mul_c(recip(b), a.v);
  return a * recip(b);
}

Trace operator-(const Trace& a) { return a.constant() ? Trace(-a.v) : mul_c(a, -1.0); }

Trace sin(const Trace& a) { return a.constant() ? Trace(std::sin(a.v)) : make(std::sin(a.v), Op::Sin, a.id); }
Trace cos(const Trace& a) { return a.constant() ? Trace(std::cos(a.v)) : make(std::cos(a.v), Op::Cos, a.id); }
Trace sqrt(const Trace& a) { return a.constant() ? Trace(std::sqrt(a.v)) : make(std::sqrt(a.v), Op::Sqrt, a.id); }

Trace& Trace::operator+=(const Trace& b) { return *this = *this + b; }
Trace& Trace::operator-=(const Trace& b) { return *this = *this - b; }
Trace& Trace::operator*=(const Trace& b) { return *this = *this * b; }
Trace& Trace::operator/=(const Trace& b) { return *this = *this / b; }

Tape Tape::record(const Eigen::VectorXd& z, const std::function<std::vector<Trace>(const std::vector<Trace>&)>& fn) {
  const int n_in = static_cast<int>(z.size());
  if (n_in > 32) throw std::logic_error("Tape::record: at most 32 inputs (got " + std::to_string(n_in) + ")");
  Tape raw;
  raw.n_in_ = n_in;
  TapeRecorder rec(raw);
  std::vector<Trace> in(n_in);
  for (int i = 0; i < n_in; ++i) in[i] = Trace(z(i), rec.node(Op::Input, i, -1, 0.0));
  std::vector<Trace> out;
  {
    struct Scope {
      TapeRecorder* prev;
      explicit Scope(TapeRecorder* r) : prev(g_recorder) { g_recorder = r; }
      ~Scope() { g_recorder = prev; }
    } scope(&rec);
    out = fn(in);
  }
  for (Trace& o : out)
    if (o.constant()) o.id = rec.node(Op::Const, -1, -1, o.v);

  // Keep the nodes that reach an output (operands precede their users), renumbered in order.
  const int n_raw = static_cast<int>(raw.op_.size());
  std::vector<char> live(n_raw, 0);
  for (const Trace& o : out) live[o.id] = 1;
  for (int k = n_raw - 1; k >= 0; --k) {
    if (!live[k]) continue;
    const Op op = raw.op_[k];
    if (op == Op::Input || op == Op::Const) continue;
    live[raw.a_[k]] = 1;
    if (op == Op::Add || op == Op::Sub || op == Op::Mul) live[raw.b_[k]] = 1;
  }
  Tape t;
  t.n_in_ = n_in;
  std::vector<int> map(n_raw, -1);
  for (int k = 0; k < n_raw; ++k) {
    if (!live[k]) continue;
    map[k] = static_cast<int>(t.op_.size());
    const Op op = raw.op_[k];
    t.op_.push_back(op);
    const bool input = op == Op::Input, konst = op == Op::Const, binary = op == Op::Add || op == Op::Sub || op == Op::Mul;
    t.a_.push_back(input ? raw.a_[k] : konst ? -1 : map[raw.a_[k]]);
    t.b_.push_back(binary ? map[raw.b_[k]] : -1);
    t.c_.push_back(raw.c_[k]);
  }
  for (const Trace& o : out) t.out_.push_back(map[o.id]);
  // sin and cos of one angle (every link's e(a), eq. 3): the later reads the earlier's sincos.
  {
    std::unordered_map<int, int> sin_of, cos_of;  // operand -> node
    for (int k = 0; k < static_cast<int>(t.op_.size()); ++k) {
      if (t.op_[k] == Op::Sin) {
        if (auto it = cos_of.find(t.a_[k]); it != cos_of.end()) {
          t.op_[k] = Op::SinOfCos;
          t.b_[k] = it->second;
        } else {
          sin_of.emplace(t.a_[k], k);
        }
      } else if (t.op_[k] == Op::Cos) {
        if (auto it = sin_of.find(t.a_[k]); it != sin_of.end()) {
          t.op_[k] = Op::CosOfSin;
          t.b_[k] = it->second;
        } else {
          cos_of.emplace(t.a_[k], k);
        }
      }
    }
  }

  // dep: the inputs a node depends on; nl: those it depends on nonlinearly (a second derivative may not vanish).
  const int n = static_cast<int>(t.op_.size());
  std::vector<std::uint32_t> dep(n, 0), nl(n, 0);
  for (int k = 0; k < n; ++k) {
    const int a = t.a_[k], b = t.b_[k];
    switch (t.op_[k]) {
      case Op::Input: dep[k] = 1u << a; break;
      case Op::Const: break;
      case Op::Add:
      case Op::Sub: dep[k] = dep[a] | dep[b]; nl[k] = nl[a] | nl[b]; break;
      case Op::AddC:
      case Op::MulC: dep[k] = dep[a]; nl[k] = nl[a]; break;
      case Op::Mul: dep[k] = dep[a] | dep[b]; nl[k] = nl[a] | nl[b] | dep[a] | dep[b]; break;
      default: dep[k] = nl[k] = dep[a]; break;  // sin, cos, sqrt, 1/x
    }
  }
  std::uint32_t dep_out = 0, nl_out = 0;
  for (int o : t.out_) {
    dep_out |= dep[o];
    nl_out |= nl[o];
  }
  t.class_.assign(n_in, InputClass::Dead);
  for (int i = 0; i < n_in; ++i) {
    if (nl_out >> i & 1u) {
      t.class_[i] = InputClass::Lane;
      t.lane_input_.push_back(i);
    } else if (dep_out >> i & 1u) {
      t.class_[i] = InputClass::Linear;
    }
  }
  if (t.num_lanes() > kMaxLanes)
    throw std::logic_error("Tape::record: " + std::to_string(t.num_lanes()) + " inputs enter nonlinearly (at most " +
                           std::to_string(kMaxLanes) + ")");
  t.lane_of_node_.assign(n, -1);
  for (int k = 0; k < n; ++k)
    if (t.op_[k] == Op::Input && t.class_[t.a_[k]] == InputClass::Lane)
      for (int l = 0; l < t.num_lanes(); ++l)
        if (t.lane_input_[l] == t.a_[k]) t.lane_of_node_[k] = l;
  t.lanes_.assign(n, 0);
  static std::atomic<std::uint64_t> recordings{0};
  t.id_ = ++recordings;
  for (int k = 0; k < n; ++k) {
    const Op op = t.op_[k];
    if (op == Op::Input)
      t.lanes_[k] = t.lane_of_node_[k] >= 0 ? static_cast<std::uint8_t>(1u << t.lane_of_node_[k]) : 0;
    else if (op == Op::Add || op == Op::Sub || op == Op::Mul)
      t.lanes_[k] = t.lanes_[t.a_[k]] | t.lanes_[t.b_[k]];
    else if (op != Op::Const)
      t.lanes_[k] = t.lanes_[t.a_[k]];  // unary (SinOfCos / CosOfSin: b is only where the value is read)
    const unsigned m = t.lanes_[k];
    t.span_.push_back(m == 0 ? 0 : m < 4u ? 2 : m < 16u ? 4 : Tape::kMaxLanes);
    // a product's sparser factor first: the Hessian's outer product runs over its lanes (a b = b a exactly)
    if (op == Op::Mul && __builtin_popcount(t.lanes_[t.a_[k]]) > __builtin_popcount(t.lanes_[t.b_[k]]))
      std::swap(t.a_[k], t.b_[k]);
  }

  // The linear inputs' Jacobian columns: constants, propagated once through the affine nodes they reach.
  std::vector<double> d(n);
  for (int i = 0; i < n_in; ++i) {
    if (t.class_[i] != InputClass::Linear) continue;
    for (int k = 0; k < n; ++k) {
      const int a = t.a_[k], b = t.b_[k];
      switch (t.op_[k]) {
        case Op::Input: d[k] = a == i ? 1.0 : 0.0; break;
        case Op::Add: d[k] = d[a] + d[b]; break;
        case Op::Sub: d[k] = d[a] - d[b]; break;
        case Op::AddC: d[k] = d[a]; break;
        case Op::MulC: d[k] = t.c_[k] * d[a]; break;
        default: d[k] = 0.0; break;  // Const, and the nonlinear nodes, which do not depend on input i
      }
    }
    for (int o = 0; o < t.num_outputs(); ++o)
      if (d[t.out_[o]] != 0.0) t.const_jac_.push_back({o, i, d[t.out_[o]]});
  }
  return t;
}

void TapeEval::reserve(int n) {
  if (v_.size() >= static_cast<std::size_t>(n)) return;
  zeros_of_ = 0;
  v_.resize(n);
  d1_.resize(n);
  d2_.resize(n);
  ab_.resize(n);
  t_.resize(static_cast<std::size_t>(kL) * n);
}

namespace {
// tk[l] = x(l) for the node's span S of lanes (a compile-time count: the loop is unrolled and vectorized).
template <class F>
inline void set_span(int S, double* tk, const F& x) {
  switch (S) {
    case 0: break;
    case 2: for (int l = 0; l < 2; ++l) tk[l] = x(l); break;
    case 4: for (int l = 0; l < 4; ++l) tk[l] = x(l); break;
    default: for (int l = 0; l < Tape::kMaxLanes; ++l) tk[l] = x(l); break;
  }
}

// f'' of a unary node from its value f0 = f(x), f1 = f'(x) and x: -f for sin and cos (and their partners), for
// sqrt -1/4 x^{-3/2} = -0.25 / (f0 x), for 1/x 2 / x^3 = -2 f1 f0. One formula for forward() and the batch.
inline double unary_second(Op o, double f0, double f1, double x) {
  return o == Op::Sqrt ? -0.25 / (f0 * x) : o == Op::Recip ? -2.0 * f1 * f0 : -f0;
}
}  // namespace

void TapeEval::forward(const Tape& T, const double* z) {
  tape_ = &T;
  const int n = T.num_nodes();
  reserve(n);
  if (zeros_of_ != T.id_) {  // another tape's tangents may be past this one's spans
    std::fill(t_.begin(), t_.end(), 0.0);
    zeros_of_ = T.id_;
  }
  const Op* op = T.op_.data();
  const int* A = T.a_.data();
  const int* B = T.b_.data();
  const double* C = T.c_.data();
  const std::uint8_t* span = T.span_.data();
  double* v = v_.data();
  double* t = t_.data();
  for (int k = 0; k < n; ++k) {
    double* tk = t + kL * k;
    const int a = A[k], b = B[k], S = span[k];
    const double* ta = t + kL * a;  // operand tangents (read only for the operands the node has)
    const double* tb = t + kL * b;
    switch (op[k]) {
      case Op::Input:
        v[k] = z[a];
        if (T.lane_of_node_[k] >= 0) tk[T.lane_of_node_[k]] = 1.0;  // the other lanes hold zeros
        break;
      case Op::Const: v[k] = C[k]; break;
      case Op::Add:
        v[k] = v[a] + v[b];
        set_span(S, tk, [&](int l) { return ta[l] + tb[l]; });
        break;
      case Op::Sub:
        v[k] = v[a] - v[b];
        set_span(S, tk, [&](int l) { return ta[l] - tb[l]; });
        break;
      case Op::AddC:
        v[k] = v[a] + C[k];
        set_span(S, tk, [&](int l) { return ta[l]; });
        break;
      case Op::MulC: {
        const double c = C[k];
        v[k] = c * v[a];
        set_span(S, tk, [&](int l) { return c * ta[l]; });
        break;
      }
      case Op::Mul: {
        const double va = v[a], vb = v[b];
        v[k] = va * vb;
        set_span(S, tk, [&](int l) { return va * tb[l] + vb * ta[l]; });
        break;
      }
      default: {
        const double x = v[a];
        double f0, f1;
        switch (op[k]) {
          case Op::Sin: f0 = std::sin(x); f1 = std::cos(x); break;
          case Op::Cos: f0 = std::cos(x); f1 = -std::sin(x); break;
          case Op::SinOfCos: f0 = -d1_[b]; f1 = v[b]; break;  // b: cos, d1 = -sin
          case Op::CosOfSin: f0 = d1_[b]; f1 = -v[b]; break;  // b: sin, d1 = cos
          case Op::Sqrt: f0 = std::sqrt(x); f1 = 0.5 / f0; break;
          default: f0 = 1.0 / x; f1 = -f0 * f0; break;  // 1/x
        }
        v[k] = f0;
        d1_[k] = f1;
        d2_[k] = unary_second(op[k], f0, f1, x);
        set_span(S, tk, [&](int l) { return f1 * ta[l]; });
        break;
      }
    }
  }
}

void TapeEval::values(const Tape& T, const double* z) {
  tape_ = &T;
  const int n = T.num_nodes();
  reserve(n);
  const Op* op = T.op_.data();
  const int* A = T.a_.data();
  const int* B = T.b_.data();
  const double* C = T.c_.data();
  double* v = v_.data();
  for (int k = 0; k < n; ++k) {
    const int a = A[k], b = B[k];
    switch (op[k]) {
      case Op::Input: v[k] = z[a]; break;
      case Op::Const: v[k] = C[k]; break;
      case Op::Add: v[k] = v[a] + v[b]; break;
      case Op::Sub: v[k] = v[a] - v[b]; break;
      case Op::AddC: v[k] = v[a] + C[k]; break;
      case Op::MulC: v[k] = C[k] * v[a]; break;
      case Op::Mul: v[k] = v[a] * v[b]; break;
      // sin keeps cos in d1 for its CosOfSin partner; cos keeps -sin for SinOfCos
      case Op::Sin: v[k] = std::sin(v[a]); d1_[k] = std::cos(v[a]); break;
      case Op::Cos: v[k] = std::cos(v[a]); d1_[k] = -std::sin(v[a]); break;
      case Op::SinOfCos: v[k] = -d1_[b]; break;
      case Op::CosOfSin: v[k] = d1_[b]; break;
      case Op::Sqrt: v[k] = std::sqrt(v[a]); break;
      default: v[k] = 1.0 / v[a]; break;  // 1/x
    }
  }
}

void TapeEval::values_batch(const Tape& T, const double* Z, int count, double* out) {
  // chunks of kBatchChunk points through the batch sweep, each chunk's inputs gathered at the chunk's stride
  const std::size_t B = static_cast<std::size_t>(count);
  zb_.resize(static_cast<std::size_t>(T.num_inputs()) * kBatchChunk);
  for (int p0 = 0; p0 < count; p0 += kBatchChunk) {
    const int c = std::min(kBatchChunk, count - p0);
    for (int i = 0; i < T.num_inputs(); ++i)
      std::copy_n(Z + B * static_cast<std::size_t>(i) + p0, c, zb_.data() + static_cast<std::size_t>(i) * c);
    sweep_batch<false>(T, zb_.data(), c);
    for (int o = 0; o < T.num_outputs(); ++o)
      std::copy_n(vf_.data() + static_cast<std::size_t>(kBatchChunk) * T.out_[o], c,
                  out + B * static_cast<std::size_t>(o) + p0);
  }
}

void TapeEval::forward_batch(const Tape& T, const double* Z, int count) {
  if (count < 1 || count > kBatchChunk)
    throw std::invalid_argument("TapeEval::forward_batch: count must be in [1, " + std::to_string(kBatchChunk) +
                                "] (got " + std::to_string(count) + ")");
  sweep_batch<true>(T, Z, count);
  batch_count_ = count;
}

// Values (and, with kTangents, tangents) of count <= kBatchChunk points, node by node: the operations per
// point of values() and forward(), so the same results to the bit.
template <bool kTangents>
void TapeEval::sweep_batch(const Tape& T, const double* Z, int count) {
  constexpr std::size_t S = kBatchChunk;
  batch_tape_ = &T;
  const int n = T.num_nodes();
  const std::size_t P = static_cast<std::size_t>(count);
  if (vf_.size() < S * n) {
    vf_.resize(S * n);
    d1f_.resize(S * n);
  }
  if constexpr (kTangents) {
    if (tf_.size() < S * kL * n) {
      tf_.assign(S * kL * n, 0.0);
      zeros_batch_of_ = 0;
    }
    if (zeros_batch_of_ != T.id_) {  // another tape's tangents may be past this one's spans
      std::fill(tf_.begin(), tf_.end(), 0.0);
      zeros_batch_of_ = T.id_;
    }
  }
  const Op* op = T.op_.data();
  const int* A = T.a_.data();
  const int* Bn = T.b_.data();
  const double* C = T.c_.data();
  const std::uint8_t* span = T.span_.data();
  double* v = vf_.data();
  double* d1 = d1f_.data();
  double* t = tf_.data();
  // operands' rows, taken only where the node has them (a unary node's b is no node)
  const auto vrow = [&](double* base, int node) { return base + S * static_cast<std::size_t>(node); };
  const auto trow = [&](int node, int l) { return t + S * (static_cast<std::size_t>(kL) * node + l); };
  for (int k = 0; k < n; ++k) {
    double* __restrict vk = vrow(v, k);
    const int L = kTangents ? span[k] : 0;
    switch (op[k]) {
      case Op::Input:
        std::copy_n(Z + P * static_cast<std::size_t>(A[k]), P, vk);
        if (kTangents && T.lane_of_node_[k] >= 0)
          std::fill_n(trow(k, T.lane_of_node_[k]), P, 1.0);  // the others hold zeros
        break;
      case Op::Const: std::fill_n(vk, P, C[k]); break;
      case Op::Add:
      case Op::Sub: {
        const double *va = vrow(v, A[k]), *vb = vrow(v, Bn[k]);
        const bool add = op[k] == Op::Add;
        for (std::size_t p = 0; p < P; ++p) vk[p] = add ? va[p] + vb[p] : va[p] - vb[p];
        for (int l = 0; l < L; ++l) {
          double* __restrict tk = trow(k, l);
          const double *ta = trow(A[k], l), *tb = trow(Bn[k], l);
          for (std::size_t p = 0; p < P; ++p) tk[p] = add ? ta[p] + tb[p] : ta[p] - tb[p];
        }
        break;
      }
      case Op::AddC: {
        const double* va = vrow(v, A[k]);
        const double c = C[k];
        for (std::size_t p = 0; p < P; ++p) vk[p] = va[p] + c;
        for (int l = 0; l < L; ++l) std::copy_n(trow(A[k], l), P, trow(k, l));
        break;
      }
      case Op::MulC: {
        const double* va = vrow(v, A[k]);
        const double c = C[k];
        for (std::size_t p = 0; p < P; ++p) vk[p] = c * va[p];
        for (int l = 0; l < L; ++l) {
          double* __restrict tk = trow(k, l);
          const double* ta = trow(A[k], l);
          for (std::size_t p = 0; p < P; ++p) tk[p] = c * ta[p];
        }
        break;
      }
      case Op::Mul: {
        const double *va = vrow(v, A[k]), *vb = vrow(v, Bn[k]);
        for (std::size_t p = 0; p < P; ++p) vk[p] = va[p] * vb[p];
        for (int l = 0; l < L; ++l) {
          double* __restrict tk = trow(k, l);
          const double *ta = trow(A[k], l), *tb = trow(Bn[k], l);
          for (std::size_t p = 0; p < P; ++p) tk[p] = va[p] * tb[p] + vb[p] * ta[p];
        }
        break;
      }
      default: {  // unary: f0 = f(a), f1 = f'(a), as forward() computes them; sin's d1 (cos) and cos's (-sin)
                  // serve their CosOfSin / SinOfCos partners
        const double* va = vrow(v, A[k]);
        double* __restrict dk = vrow(d1, k);
        const Op o = op[k];
        for (std::size_t p = 0; p < P; ++p) {
          const double x = va[p];
          double f0, f1;
          switch (o) {
            case Op::Sin: f0 = std::sin(x); f1 = std::cos(x); break;
            case Op::Cos: f0 = std::cos(x); f1 = -std::sin(x); break;
            case Op::SinOfCos: f0 = -vrow(d1, Bn[k])[p]; f1 = vrow(v, Bn[k])[p]; break;  // b: cos, d1 = -sin
            case Op::CosOfSin: f0 = vrow(d1, Bn[k])[p]; f1 = -vrow(v, Bn[k])[p]; break;  // b: sin, d1 = cos
            case Op::Sqrt: f0 = std::sqrt(x); f1 = 0.5 / f0; break;
            default: f0 = 1.0 / x; f1 = -f0 * f0; break;  // 1/x
          }
          vk[p] = f0;
          dk[p] = f1;
        }
        for (int l = 0; l < L; ++l) {
          double* __restrict tk = trow(k, l);
          const double* ta = trow(A[k], l);
          for (std::size_t p = 0; p < P; ++p) tk[p] = dk[p] * ta[p];
        }
        break;
      }
    }
  }
}

void TapeEval::lane_hessian(const double* w, double* W) {
  const Tape& T = *tape_;
  const auto [n, op, A, B, C, lanes, span] = T.program();
  const double* v = v_.data();
  const double* t = t_.data();
  double* ab = ab_.data();
  std::fill(ab, ab + n, 0.0);
  for (int o = 0; o < T.num_outputs(); ++o) ab[T.out_[o]] += w[o];
  // The Hessian of w^T f is the sum over the nodes of adjoint x the node's second derivative in its operands,
  // carried to the lanes by their tangents (ab_k is complete when node k is reached in reverse order):
  //   v = a b:   ab_k (t_a t_b^T + t_b t_a^T),     v = f(a):   ab_k f''(a) t_a t_a^T.
  // M collects one half of each (W = M + M^T); a term's rows run over its first factor's nonzero lanes.
  double M[kL * kL] = {};
  const auto add_outer = [&](double s, int row_node, int col_node) {
    const double* x = t + kL * row_node;
    const double* y = t + kL * col_node;
    const int S = span[col_node];
    for (unsigned m = lanes[row_node]; m != 0; m &= m - 1) {
      const int r = __builtin_ctz(m);
      const double sr = s * x[r];
      double* Mr = M + kL * r;
      switch (S) {  // y is zero past its span
        case 2: for (int l = 0; l < 2; ++l) Mr[l] += sr * y[l]; break;
        case 4: for (int l = 0; l < 4; ++l) Mr[l] += sr * y[l]; break;
        default: for (int l = 0; l < kL; ++l) Mr[l] += sr * y[l]; break;
      }
    }
  };
  for (int k = n - 1; k >= 0; --k) {
    const double g = ab[k];
    const int a = A[k], b = B[k];
    switch (op[k]) {
      case Op::Input:
      case Op::Const: break;
      case Op::Add:
        ab[a] += g;
        ab[b] += g;
        break;
      case Op::Sub:
        ab[a] += g;
        ab[b] -= g;
        break;
      case Op::AddC: ab[a] += g; break;
      case Op::MulC: ab[a] += C[k] * g; break;
      case Op::Mul: {
        ab[a] += g * v[b];
        ab[b] += g * v[a];
        if (g != 0.0) add_outer(g, a, b);  // a: the sparser factor (Tape::record)
        break;
      }
      default: {  // f(a)
        ab[a] += g * d1_[k];
        const double h = 0.5 * g * d2_[k];
        if (h != 0.0) add_outer(h, a, a);
        break;
      }
    }
  }
  const int L = T.num_lanes();
  for (int l = 0; l < kL * kL; ++l) W[l] = 0.0;
  for (int r = 0; r < L; ++r)
    for (int c = 0; c <= r; ++c) W[kL * r + c] = W[kL * c + r] = M[kL * r + c] + M[kL * c + r];
}

void TapeEval::lane_hessian_batch(const double* w, double* W) {
  // lane_hessian()'s reverse sweep with every quantity a row over the points (stride kBatchChunk). Where
  // lane_hessian() skips a second-order term because its factor s is zero, the point adds s x y = +-0.0 instead
  // (finite tangents), which leaves its sum as it is to the bit: a sum that starts at +0.0 is never -0.0. So
  // every point's sums are those of lane_hessian(), and the loops over the points have no branch.
  constexpr std::size_t S = kBatchChunk;
  const Tape& T = *batch_tape_;
  const auto [n, op, A, B, C, lanes, span] = T.program();
  const std::size_t P = static_cast<std::size_t>(batch_count_);
  abf_.assign(S * n, 0.0);
  mf_.assign(S * kL * kL, 0.0);
  const double* v = vf_.data();
  const double* d1 = d1f_.data();
  const double* t = tf_.data();
  double* ab = abf_.data();
  double* M = mf_.data();
  const auto row = [&](const double* base, int node) { return base + S * static_cast<std::size_t>(node); };
  const auto trow = [&](int node, int l) { return t + S * (static_cast<std::size_t>(kL) * node + l); };
  for (int o = 0; o < T.num_outputs(); ++o) {
    double* ao = ab + S * static_cast<std::size_t>(T.out_[o]);
    for (std::size_t p = 0; p < P; ++p) ao[p] += w[o * P + p];
  }
  // M(r, l) += s x_r y_l (lane_hessian's add_outer, there only where s != 0)
  const auto add_outer = [&](const double* s, int row_node, int col_node) {
    const int Sc = span[col_node] == 2 ? 2 : span[col_node] == 4 ? 4 : kL;  // add_outer's three loop lengths
    for (unsigned m = lanes[row_node]; m != 0; m &= m - 1) {
      const int r = __builtin_ctz(m);
      const double* x = trow(row_node, r);
      double sr[S];
      for (std::size_t p = 0; p < P; ++p) sr[p] = s[p] * x[p];
      for (int l = 0; l < Sc; ++l) {
        double* __restrict Mrl = M + S * (static_cast<std::size_t>(kL) * r + l);
        const double* y = trow(col_node, l);
        for (std::size_t p = 0; p < P; ++p) Mrl[p] += sr[p] * y[p];
      }
    }
  };
  double h[S];
  for (int k = n - 1; k >= 0; --k) {
    const double* g = row(ab, k);
    const int a = A[k], b = B[k];
    switch (op[k]) {
      case Op::Input:
      case Op::Const: break;
      case Op::Add:
      case Op::Sub: {
        double *aa = ab + S * a, *abb = ab + S * b;
        const bool add = op[k] == Op::Add;
        for (std::size_t p = 0; p < P; ++p) aa[p] += g[p];
        for (std::size_t p = 0; p < P; ++p) abb[p] = add ? abb[p] + g[p] : abb[p] - g[p];
        break;
      }
      case Op::AddC: {
        double* aa = ab + S * a;
        for (std::size_t p = 0; p < P; ++p) aa[p] += g[p];
        break;
      }
      case Op::MulC: {
        double* aa = ab + S * a;
        const double c = C[k];
        for (std::size_t p = 0; p < P; ++p) aa[p] += c * g[p];
        break;
      }
      case Op::Mul: {
        double *aa = ab + S * a, *abb = ab + S * b;
        const double *va = row(v, a), *vb = row(v, b);
        for (std::size_t p = 0; p < P; ++p) aa[p] += g[p] * vb[p];
        for (std::size_t p = 0; p < P; ++p) abb[p] += g[p] * va[p];
        add_outer(g, a, b);
        break;
      }
      default: {  // f(a): f'' from the forward sweep's f0 = v_k, f1 = d1_k and x = v_a
        double* aa = ab + S * a;
        const double *vk = row(v, k), *dk = row(d1, k), *va = row(v, a);
        const Op o = op[k];
        for (std::size_t p = 0; p < P; ++p) {
          aa[p] += g[p] * dk[p];
          h[p] = 0.5 * g[p] * unary_second(o, vk[p], dk[p], va[p]);
        }
        add_outer(h, a, a);
        break;
      }
    }
  }
  const int L = T.num_lanes();
  for (std::size_t p = 0; p < P; ++p) {
    double* Wp = W + p * kL * kL;
    for (int l = 0; l < kL * kL; ++l) Wp[l] = 0.0;
    for (int r = 0; r < L; ++r)
      for (int c = 0; c <= r; ++c)
        Wp[kL * r + c] = Wp[kL * c + r] = M[S * (kL * r + c) + p] + M[S * (kL * c + r) + p];
  }
}

}  // namespace tb
