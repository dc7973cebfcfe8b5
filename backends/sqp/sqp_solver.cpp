// The sqp backend's Solver: one SqpRun per solve (backends/sqp/sqp_run.hpp), its statuses and timings.
#include "backends/sqp/sqp_solver.hpp"

#include <exception>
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
    });
  }

 private:
  SqpOptions o_;
};

}  // namespace

std::unique_ptr<Solver> make_sqp_solver(const SqpOptions& options) { return std::make_unique<SqpSolver>(options); }
std::unique_ptr<Solver> make_sqp_solver() { return make_sqp_solver(SqpOptions{}); }

}  // namespace tb
