// throwbench-micro: the QPs of the SQP's cold solves of paper-a2 ((26), RK4, tol 1e-6) at the 16 goals of the
// goals matrix (12.0-13.5 m), from the transcription's start point, recorded once (SqpOptions::on_qp) and solved
// again, each from the data, the start multipliers and the delta_last its solve had, by the interior-point QP with
// one variant of its options.
// The SQP's path moves with any change of its QP (docs/decisions.md, "One goal is one draw"); on these fixed
// QPs a variant's interior-point iterations are its own, not a path's. Argument: the variant (kVariants).
// Counters: qps, ip_iterations (summed), not_optimal (QPs the variant does not solve), recorded_iterations
// (the SQP's own over the same QPs, so that variant 0 checks the replay).
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "backends/sqp/sqp_qp.hpp"
#include "backends/sqp/sqp_solver.hpp"
#include "integrators/rk4.hpp"
#include "problem/ocp/scenario.hpp"
#include "problem/ocp/transcription.hpp"

namespace {
using namespace tb;

// One recorded QP: its data with the values copied (QpData's pointers are the SQP's, valid during the call).
struct RecordedQp {
  sqp::QpData qp;
  std::vector<double> h, a;
  double delta_last = 0;
  bool alternate_start = false;
};

struct Corpus {
  std::vector<std::unique_ptr<Rk4Integrator>> integrators;
  std::vector<std::unique_ptr<MultipleShootingNlp>> nlps;  // the patterns and stage layouts the QPs point to
  std::vector<std::vector<RecordedQp>> qps;                // per NLP
  long sqp_iterations = 0;  // the SQP's interior-point iterations over the same QPs ("qp iterations N")
};

const Corpus& corpus() {
  static const Corpus c = [] {
    Corpus c;
    for (int k = 0; k <= 15; ++k) {
      Scenario s = load_scenario("paper-a2");
      s.goal = 12.0 + 0.1 * k;
      c.integrators.push_back(std::make_unique<Rk4Integrator>());
      c.nlps.push_back(std::make_unique<MultipleShootingNlp>(make_ocp_26(s), *c.integrators.back()));
      MultipleShootingNlp& nlp = *c.nlps.back();
      std::vector<RecordedQp>& out = c.qps.emplace_back();
      SqpOptions o;
      o.on_qp = [&](const sqp::QpData& qp, double delta_last, bool alternate_start) {
        RecordedQp r;
        r.qp = qp;
        r.h.assign(qp.h_values, qp.h_values + qp.h_pattern->nnz());
        r.a.assign(qp.a_values, qp.a_values + qp.a_pattern->nnz());
        r.delta_last = delta_last;
        r.alternate_start = alternate_start;
        out.push_back(std::move(r));
      };
      SolverOptions so;
      so.tol = 1e-6;
      so.time_limit_s = 120;
      const SolveSummary sum = make_sqp_solver(o)->solve(nlp, so);
      if (sum.status != Termination::kSuccess)
        throw std::runtime_error("micro_qp_corpus: the SQP did not solve paper-a2 at goal " + std::to_string(s.goal));
      const std::size_t at = sum.message.find("qp iterations ");
      if (at == std::string::npos) throw std::runtime_error("micro_qp_corpus: no QP iteration count in the summary");
      c.sqp_iterations += std::stol(sum.message.substr(at + 14));
      for (RecordedQp& r : out) {
        r.qp.h_values = r.h.data();
        r.qp.a_values = r.a.data();
      }
    }
    return c;
  }();
  return c;
}

// The variants: a name, its change of the default QpOptions, and whether every QP with start multipliers is
// solved as a warm one (QpData::warm: face repairs, and the warm point where the options ask for it).
struct Variant {
  const char* name;
  void (*apply)(sqp::QpOptions&);
  bool as_warm = false;
};
const Variant kVariants[] = {
    {"default", [](sqp::QpOptions&) {}},
    {"jump_start", [](sqp::QpOptions& o) { o.jump_start = true; }},
    {"tau_min_0.995", [](sqp::QpOptions& o) { o.tau_min = 0.995; }},
    {"bound_push_0.1", [](sqp::QpOptions& o) { o.bound_push = 0.1; }},
    {"no_predicted_face", [](sqp::QpOptions& o) { o.predict_active_set = false; }},
    {"face_repairs_4", [](sqp::QpOptions&) {}, true},
    {"warm_point_mu_0.1", [](sqp::QpOptions& o) { o.warm_face_repairs = 0, o.warm_point = true, o.warm_mu = 0.1; },
     true},
    {"warm_point_mu_1e-3", [](sqp::QpOptions& o) { o.warm_face_repairs = 0, o.warm_point = true, o.warm_mu = 1e-3; },
     true},
    {"tol_1e-8", [](sqp::QpOptions& o) { o.tol = 1e-8; }},
    {"tol_1e-6", [](sqp::QpOptions& o) { o.tol = 1e-6; }},
};
constexpr int kVariantCount = sizeof kVariants / sizeof kVariants[0];

void BM_SqpQpCorpus_paper_a2(benchmark::State& st) {
  const Corpus& c = corpus();
  const Variant& v = kVariants[st.range(0)];
  sqp::QpOptions options;  // the SQP's defaults (SqpOptions::qp)
  v.apply(options);
  long qps = 0, iterations = 0, not_optimal = 0;
  for (auto _ : st) {
    qps = iterations = not_optimal = 0;
    for (std::size_t k = 0; k < c.nlps.size(); ++k) {
      const MultipleShootingNlp& nlp = *c.nlps[k];
      if (c.qps[k].empty()) continue;
      const sqp::QpData& q0 = c.qps[k].front().qp;
      sqp::InteriorPointQp solver;
      solver.analyze(q0.n, q0.m, nlp.hessian_sparsity(), nlp.jacobian_sparsity(), q0.var_fixed, q0.row_free,
                     sqp::KktOrdering::kDualFirst, options, sqp::QpLinearSolver::kRiccati, nlp.stage_layout());
      for (const RecordedQp& r : c.qps[k]) {
        double delta_last = r.delta_last;
        sqp::QpData qp = r.qp;
        if (v.as_warm) qp.warm = qp.y0.size() == qp.m && qp.y0.lpNorm<Eigen::Infinity>() > 0;
        const sqp::QpResult res = solver.solve(qp, &delta_last, std::chrono::steady_clock::now() +
                                                                     std::chrono::seconds(60), r.alternate_start);
        ++qps;
        iterations += res.iterations;
        not_optimal += res.status != sqp::QpStatus::kOptimal;
      }
    }
  }
  st.counters["qps"] = static_cast<double>(qps);
  st.counters["ip_iterations"] = static_cast<double>(iterations);
  st.counters["not_optimal"] = static_cast<double>(not_optimal);
  st.counters["recorded_iterations"] = static_cast<double>(c.sqp_iterations);
  st.SetLabel(v.name);
}
BENCHMARK(BM_SqpQpCorpus_paper_a2)->DenseRange(0, kVariantCount - 1)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
