#include "backends/nlp/stage_view.hpp"

namespace tb {

std::string check_stage_layout(const StageLayout& layout, int n, int m, const Sparsity& jacobian,
                               const Sparsity& hessian) {
  const int N = layout.num_stages();
  if (N == 0) return n == 0 && m == 0 ? std::string() : "stage layout: no stage";
  // owner of each variable: stage index; kind 0 = x, 1 = u
  std::vector<int> var_stage(n, -1), var_offset(n, -1);
  std::vector<char> var_is_x(n, 0);
  auto claim_vars = [&](int k, int first, int count, bool is_x) -> std::string {
    if (count < 0 || first < 0 || first + count > n)
      return "stage layout: stage " + std::to_string(k) + ": variable range outside [0, n)";
    for (int i = first; i < first + count; ++i) {
      if (var_stage[i] >= 0) return "stage layout: variable " + std::to_string(i) + " in two stages";
      var_stage[i] = k;
      var_offset[i] = i - first;
      var_is_x[i] = is_x;
    }
    return {};
  };
  // kind of each row: 0 dynamics, 1 path, 2 extra; its stage and offset
  std::vector<int> row_kind(m, -1), row_stage(m, -1), row_offset(m, -1);
  auto claim_row = [&](int r, int kind, int k, int off) -> std::string {
    if (r < 0 || r >= m) return "stage layout: row " + std::to_string(r) + " outside [0, m)";
    if (row_kind[r] >= 0) return "stage layout: row " + std::to_string(r) + " listed twice";
    row_kind[r] = kind, row_stage[r] = k, row_offset[r] = off;
    return {};
  };
  for (int k = 0; k < N; ++k) {
    const StageLayout::Stage& s = layout.stages[k];
    std::string e = claim_vars(k, s.x, s.nx, true);
    if (e.empty()) e = claim_vars(k, s.u, s.nu, false);
    if (!e.empty()) return e;
    const int want = k + 1 < N ? layout.stages[k + 1].nx : 0;
    if (s.ndyn != want)
      return "stage layout: stage " + std::to_string(k) + " has " + std::to_string(s.ndyn) +
             " dynamics rows, the next state " + std::to_string(want) + " components";
    for (int r = 0; r < s.ndyn; ++r)
      if (!(e = claim_row(s.dyn + r, 0, k, r)).empty()) return e;
    for (int r : s.path)
      if (!(e = claim_row(r, 1, k, 0)).empty()) return e;
  }
  for (int r : layout.extra_rows)
    if (std::string e = claim_row(r, 2, -1, 0); !e.empty()) return e;
  for (int i = 0; i < n; ++i)
    if (var_stage[i] < 0) return "stage layout: variable " + std::to_string(i) + " in no stage";
  for (int r = 0; r < m; ++r)
    if (row_kind[r] < 0) return "stage layout: row " + std::to_string(r) + " not listed";

  for (int e = 0; e < jacobian.nnz(); ++e) {
    const int r = jacobian.rows[e], c = jacobian.cols[e];
    if (r < 0 || r >= m || c < 0 || c >= n) return "stage layout: Jacobian entry outside the matrix";
    if (row_kind[r] == 2) continue;
    const int k = row_stage[r];
    if (var_stage[c] == k) continue;
    const bool next_x = row_kind[r] == 0 && var_stage[c] == k + 1 && var_is_x[c] && var_offset[c] == row_offset[r];
    if (!next_x)
      return "stage layout: Jacobian entry (" + std::to_string(r) + ", " + std::to_string(c) +
             ") outside the blocks of stage " + std::to_string(k);
  }
  for (int e = 0; e < hessian.nnz(); ++e) {
    const int r = hessian.rows[e], c = hessian.cols[e];
    if (r < 0 || r >= n || c < 0 || c >= n) return "stage layout: Hessian entry outside the matrix";
    if (var_stage[r] != var_stage[c])
      return "stage layout: Hessian entry (" + std::to_string(r) + ", " + std::to_string(c) + ") couples stages " +
             std::to_string(var_stage[r]) + " and " + std::to_string(var_stage[c]);
  }
  return {};
}

}  // namespace tb
