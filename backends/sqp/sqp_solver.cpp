// The sqp backend's Solver: one SqpRun per solve (backends/sqp/sqp_run.hpp), its statuses and timings.
#include "backends/sqp/sqp_solver.hpp"

#include <exception>
#include <stdexcept>
#include <string>

#include "backends/nlp/run_solve.hpp"
#include "backends/sqp/sqp_run.hpp"

namespace tb {
namespace {

using sqp::InputError;
using sqp::SqpRun;

class SqpSolver final : public Solver {
 public:
  explicit SqpSolver(const SqpOptions& o) : o_(o) {}
  std::string name() const override { return "sqp"; }

  SolveSummary solve(Nlp& inner, const SolverOptions& options) override {
    return run_solve("sqp", inner, options, [&](CountingNlp& nlp, const Stopwatch& clock, SolveSummary& s) {
      SqpRun run(nlp, options, o_, clock);
      try {
        run.run(s);
      } catch (const InputError& e) {
        sqp::set_status(s, "invalid_input", std::string("sqp: ") + e.what());
      } catch (const std::exception& e) {
        // Evaluations that throw or return NaN / Inf end the solve with the last accepted point.
        sqp::set_status(s, "evaluation_error", std::string("sqp: ") + e.what());
        try {
          run.fill(s);
        } catch (...) {
        }
      } catch (...) {
        sqp::set_status(s, "evaluation_error", "sqp: unknown exception");
      }
    });
  }

 private:
  SqpOptions o_;
};

}  // namespace

const std::vector<std::pair<std::string, Termination>>& sqp_statuses() {
  static const std::vector<std::pair<std::string, Termination>> list = {
      {"converged", Termination::kSuccess},
      {"max_iter", Termination::kIterationLimit},
      {"time_limit", Termination::kTimeLimit},
      {"infeasible_stationary", Termination::kInfeasible},
      {"restoration_failure", Termination::kRestorationFailed},
      {"line_search_failure", Termination::kNumericalTrouble},
      {"qp_failure", Termination::kNumericalTrouble},
      {"evaluation_error", Termination::kNumericalTrouble},
      {"invalid_problem", Termination::kInvalidInput},
      {"invalid_input", Termination::kInvalidInput},
  };
  return list;
}

Termination sqp_termination(const std::string& native_status) {
  for (const auto& [name, status] : sqp_statuses())
    if (name == native_status) return status;
  throw std::logic_error("sqp: native status '" + native_status + "' is not in sqp_statuses()");
}

std::unique_ptr<Solver> make_sqp_solver(const SqpOptions& options) { return std::make_unique<SqpSolver>(options); }
std::unique_ptr<Solver> make_sqp_solver() { return make_sqp_solver(SqpOptions{}); }

}  // namespace tb
