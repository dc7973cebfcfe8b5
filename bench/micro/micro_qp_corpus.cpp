// throwbench-micro: the QPs of the SQP's cold solves of paper-a2 ((26), RK4, tol 1e-6) at the goals of the goals
// matrix (bench/matrices/goals.toml: 16 goals, 12.0-13.5 m), each set up as the suite sets up a run's first solve
// (prepare_first_solve: the transcription's start point), recorded once (SqpOptions::on_qp) and solved again, each
// from the data, the start multipliers and the delta_last its solve had, by the interior-point QP with one variant
// of the SQP's default QP options (SqpOptions: qp, ordering, qp_linear_solver).
// The SQP's path moves with any change of its QP (docs/decisions.md, "One goal is one draw"); on these fixed
// QPs a variant's interior-point iterations are its own, not a path's. Argument: the variant (kVariants).
// Counters: qps, ip_iterations (summed), not_optimal (QPs the variant does not solve), recorded_iterations
// (the SQP's own over the same QPs: variant 0, the defaults, must take as many, else the benchmark reports an error).
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "backends/sqp/sqp_qp.hpp"
#include "backends/sqp/sqp_solver.hpp"
#include "bench/lib/pipeline.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "problem/ocp/scenario.hpp"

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
  std::vector<FirstSolve> solves;              // per goal: the NLP (patterns, stage layout) the QPs point to
  std::vector<std::vector<RecordedQp>> qps;    // per goal
  long sqp_iterations = 0;  // the SQP's interior-point iterations over the same QPs ("qp iterations N")
};

const Corpus& corpus() {
  static const Corpus c = [] {
    Corpus c;
    const Scenario s = load_scenario("paper-a2");
    for (double goal : suite::load_matrix("goals").goals) {
      RunConfig rc;
      rc.backend = "sqp";
      rc.integrator = "rk4";
      rc.integrator_options = s.integrator_options;
      rc.solver.tol = 1e-6;
      rc.solver.time_limit_s = 120;
      rc.goal = goal;
      FirstSolve& f = c.solves.emplace_back(prepare_first_solve(s, rc));
      const MultipleShootingNlp& nlp = *f.nlp;
      std::vector<RecordedQp>& out = c.qps.emplace_back();
      SqpOptions o;  // the defaults, as create_solver("sqp") makes them, and the observer
      o.on_qp = [&](const sqp::QpData& qp, double delta_last, bool alternate_start) {
        RecordedQp r;
        r.qp = qp;
        r.h.assign(qp.h_values, qp.h_values + qp.h_pattern->nnz());
        r.a.assign(qp.a_values, qp.a_values + qp.a_pattern->nnz());
        r.delta_last = delta_last;
        r.alternate_start = alternate_start;
        out.push_back(std::move(r));
      };
      const SolveSummary sum = make_sqp_solver(o)->solve(*f.nlp, f.options);
      if (sum.status != Termination::kSuccess)
        throw std::runtime_error("micro_qp_corpus: the SQP did not solve paper-a2 at goal " + std::to_string(goal));
      const std::size_t at = sum.message.find("qp iterations ");
      if (at == std::string::npos) throw std::runtime_error("micro_qp_corpus: no QP iteration count in the summary");
      c.sqp_iterations += std::stol(sum.message.substr(at + 14));
      // QpData's pointers are valid during the call only: the patterns are the NLP's (exact Hessian), the values
      // the copies
      for (RecordedQp& r : out) {
        r.qp.h_pattern = &nlp.hessian_sparsity();
        r.qp.a_pattern = &nlp.jacobian_sparsity();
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
  const Corpus* corpus_or_null = nullptr;
  try {
    corpus_or_null = &corpus();
  } catch (const std::exception& e) {  // the recording failed: said in the benchmark's row, the others still run
    st.SkipWithError(e.what());
    return;
  }
  const Corpus& c = *corpus_or_null;
  const Variant& v = kVariants[st.range(0)];
  const SqpOptions defaults;
  sqp::QpOptions options = defaults.qp;
  v.apply(options);
  long qps = 0, iterations = 0, not_optimal = 0;
  for (auto _ : st) {
    qps = iterations = not_optimal = 0;
    for (std::size_t k = 0; k < c.solves.size(); ++k) {
      const MultipleShootingNlp& nlp = *c.solves[k].nlp;
      if (c.qps[k].empty()) continue;
      const sqp::QpData& q0 = c.qps[k].front().qp;
      sqp::InteriorPointQp solver;
      solver.analyze(q0.n, q0.m, nlp.hessian_sparsity(), nlp.jacobian_sparsity(), q0.var_fixed, q0.row_free,
                     defaults.ordering, options, defaults.qp_linear_solver, nlp.stage_layout());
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
  if (st.range(0) == 0 && iterations != c.sqp_iterations)
    st.SkipWithError("the defaults' replay does not take the SQP's own interior-point iterations");
  st.counters["qps"] = static_cast<double>(qps);
  st.counters["ip_iterations"] = static_cast<double>(iterations);
  st.counters["not_optimal"] = static_cast<double>(not_optimal);
  st.counters["recorded_iterations"] = static_cast<double>(c.sqp_iterations);
  st.SetLabel(v.name);
}
BENCHMARK(BM_SqpQpCorpus_paper_a2)->DenseRange(0, kVariantCount - 1)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
