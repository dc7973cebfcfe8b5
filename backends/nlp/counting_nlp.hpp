// Wraps an Nlp and counts and times every evaluation, so that all backends are measured by the
// same code (evaluation counts and t_eval_s in SolveSummary).
#pragma once

#include "backends/nlp/nlp.hpp"
#include "backends/nlp/solver.hpp"
#include "problem/common/clock.hpp"

namespace tb {

class CountingNlp final : public Nlp {
 public:
  explicit CountingNlp(Nlp& inner) : inner_(inner) {}

  std::string name() const override { return inner_.name(); }
  int num_variables() const override { return inner_.num_variables(); }
  int num_constraints() const override { return inner_.num_constraints(); }
  void bounds(VecRef w_l, VecRef w_u, VecRef g_l, VecRef g_u) const override { inner_.bounds(w_l, w_u, g_l, g_u); }
  void initial_point(VecRef w0) const override { inner_.initial_point(w0); }
  const Sparsity& jacobian_sparsity() const override { return inner_.jacobian_sparsity(); }
  const Sparsity& hessian_sparsity() const override { return inner_.hessian_sparsity(); }
  bool has_exact_hessian() const override { return inner_.has_exact_hessian(); }
  const StageLayout* stage_layout() const override { return inner_.stage_layout(); }

  double objective(CVecRef w) override {
    ScopedTimer timer(t_eval_s_);
    ++counts_.f;
    return inner_.objective(w);
  }
  void gradient(CVecRef w, VecRef g) override {
    ScopedTimer timer(t_eval_s_);
    ++counts_.grad;
    inner_.gradient(w, g);
  }
  void constraints(CVecRef w, VecRef cv) override {
    ScopedTimer timer(t_eval_s_);
    ++counts_.con;
    inner_.constraints(w, cv);
  }
  void jacobian_values(CVecRef w, VecRef v) override {
    ScopedTimer timer(t_eval_s_);
    ++counts_.jac;
    inner_.jacobian_values(w, v);
  }
  void hessian_values(CVecRef w, double sigma, CVecRef lambda, VecRef v) override {
    ScopedTimer timer(t_eval_s_);
    ++counts_.hess;
    inner_.hessian_values(w, sigma, lambda, v);
  }

  const EvalCounts& counts() const { return counts_; }
  double eval_seconds() const { return t_eval_s_; }

 private:
  Nlp& inner_;
  EvalCounts counts_;
  double t_eval_s_ = 0;
};

}  // namespace tb
