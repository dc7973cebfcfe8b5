// The sqp backend's filter line search (Waechter & Biegler 2006, with Ipopt's constants) on
// theta = l1 constraint violation and f: backtracking by SqpOptions::backtrack, the switching condition
// and Armijo rule for f-steps, and one second-order correction (Maratos effect) with the QP's final
// Newton matrix when the full step is rejected and increases theta.
#pragma once

#include <Eigen/Core>
#include <string>

#include "backends/nlp/solver.hpp"
#include "backends/sqp/sqp_filter.hpp"
#include "backends/sqp/sqp_iterate.hpp"
#include "backends/sqp/sqp_solver.hpp"
#include "backends/sqp/sqp_step.hpp"

namespace tb::sqp {

class FilterLineSearch {
 public:
  /// How a trial point is accepted.
  enum Kind { kRejected = 0, kFStep = 1, kHStep = 2 };  // an h-step augments the filter
  struct Result {
    int kind = kRejected;
    double alpha = 1;       ///< the step length of the last trial
    bool used_soc = false;  ///< the accepted point is the second-order correction's
    Eigen::VectorXd step;   ///< the accepted step (alpha d, or the corrected step)
    std::string eval_problem;  ///< the last failed evaluation's message, if any
  };
  struct Stats {
    long trials = 0, soc_tried = 0, soc_accepted = 0;
  };

  FilterLineSearch(const SolverOptions& so, const SqpOptions& o, Clock::time_point deadline)
      : so_(so), o_(o), deadline_(deadline) {}
  /// theta_max and theta_min from the start point's violation theta0.
  void init(double theta0);
  /// Searches along d from the iterate, whose violation is theta. On acceptance the point is trial_w(),
  /// trial_c(), trial_f().
  Result search(SqpIterate& it, StepComputation& step, const Eigen::VectorXd& d, double theta);
  /// Adds the iterate (theta, f) to the filter with its margins.
  void augment(double theta, double f) { filter_.add((1 - o_.gamma_theta) * theta, f - o_.gamma_phi * theta); }
  bool filter_acceptable(double theta, double f) const { return filter_.acceptable(theta, f); }

  const Eigen::VectorXd& trial_w() const { return wt_; }
  const Eigen::VectorXd& trial_c() const { return ct_; }
  double trial_f() const { return ft_; }
  const Stats& stats() const { return stats_; }

 private:
  double alpha_min() const;
  /// The filter's verdict on a trial point (th, ft) at step length alpha.
  int acceptance(double th, double ft, double alpha) const;
  /// Tries the second-order correction of the rejected full step d, whose trial point has violation th.
  bool correct(SqpIterate& it, StepComputation& step, const Eigen::VectorXd& d, double th, Result& r);

  const SolverOptions& so_;
  const SqpOptions& o_;
  Clock::time_point deadline_;
  Filter filter_;
  double theta_max_ = 0, theta_min_ = 0;
  // the iterate's values during a search
  double theta_ = 0, f_ = 0, gd_ = 0, noise_ = 0;
  Eigen::VectorXd wt_, ct_, ad_;
  double ft_ = 0;
  Stats stats_;
};

}  // namespace tb::sqp
