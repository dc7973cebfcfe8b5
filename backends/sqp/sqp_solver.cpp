// The sqp backend's Solver: one SqpRun per solve (backends/sqp/sqp_run.hpp), its statuses and timings.
#include "backends/sqp/sqp_solver.hpp"

#include <chrono>
#include <ctime>
#include <exception>
#include <limits>
#include <string>

#include "backends/nlp/counting_nlp.hpp"
#include "backends/sqp/sqp_run.hpp"

namespace tb {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

using sqp::InputError;
using sqp::SqpRun;

class SqpSolver final : public Solver {
 public:
  explicit SqpSolver(const SqpOptions& o) : o_(o) {}
  std::string name() const override { return "sqp"; }

  SolveSummary solve(Nlp& inner, const SolverOptions& options) override {
    const auto t0 = Clock::now();
    const std::clock_t c0 = std::clock();
    SolveSummary s;
    s.backend = "sqp";
    s.primal_inf = kNaN;
    s.dual_inf = kNaN;
    s.objective = kNaN;
    std::string error;
    if (!options.IsValid(&error)) {
      s.status = Termination::kInvalidInput;
      s.native_status = "invalid_options";
      s.message = "sqp: " + error;
      return s;
    }
    CountingNlp nlp(inner);
    SqpRun run(nlp, options, o_, t0);
    try {
      run.run(s);
    } catch (const InputError& e) {
      s.status = Termination::kInvalidInput;
      s.native_status = "invalid_input";
      s.message = std::string("sqp: ") + e.what();
    } catch (const std::exception& e) {
      // Evaluations that throw or return NaN / Inf end the solve with the last accepted point.
      s.status = Termination::kNumericalTrouble;
      s.native_status = "evaluation_error";
      s.message = std::string("sqp: ") + e.what();
      try {
        run.fill(s);
      } catch (...) {
      }
    } catch (...) {
      s.status = Termination::kNumericalTrouble;
      s.native_status = "evaluation_error";
      s.message = "sqp: unknown exception";
    }
    s.wall_s = seconds_since(t0);
    s.cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    s.t_eval_s = nlp.eval_seconds();
    s.evals = nlp.counts();
    return s;
  }

 private:
  SqpOptions o_;
};

}  // namespace

std::unique_ptr<Solver> make_sqp_solver(const SqpOptions& options) { return std::make_unique<SqpSolver>(options); }
std::unique_ptr<Solver> make_sqp_solver() { return make_sqp_solver(SqpOptions{}); }

}  // namespace tb
