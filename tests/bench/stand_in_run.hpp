// A stand-in for a suite's run function in the bench tests, written once: the record of a run whose one NLP
// the test describes (its figures, its verdict), so that a suite, a resume or a merge can run without solving.
#pragma once

#include "bench/lib/run_record.hpp"
#include "bench/lib/suite_matrix.hpp"

namespace tb::suite::stand_in_run {

/// NLP "(26)" (Approach 2's one NLP), solved by the solver's word and by the verified rule; no figures.
inline NlpRecord solved_nlp() {
  NlpRecord n;
  n.nlp = "(26)";
  n.status = "success";
  n.solver_says_success = n.success = true;
  return n;
}

/// The record of `run` (Approach 2, the run's goal or 13 m) with `nlp` as its one NLP: nlp_solved as `nlp`
/// is, plan_consistent. Totals are left to the caller (sum_over_nlps).
inline RunRecord record_of(const RunSpec& run, const NlpRecord& nlp) {
  RunRecord r;
  r.scenario = run.scenario;
  r.backend = run.backend;
  r.integrator = run.integrator;
  r.tol = run.tol.tol;
  r.approach = 2;
  r.goal = run.goal.value_or(13.0);
  r.status = "success";
  r.nlps = {nlp};
  r.nlp_solved = nlp.success;
  r.plan_consistent = true;
  return r;
}

}  // namespace tb::suite::stand_in_run
