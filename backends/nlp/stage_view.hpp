// The stage-wise view of an NLP that comes from an optimal-control transcription: index sets over the
// flat contract of backends/nlp/nlp.hpp (the same w, c, Jacobian and Hessian values: no second
// evaluation). A backend that knows it may exploit the stage structure (a Riccati recursion over the
// stages, backends/sqp/sqp_riccati.hpp); one that does not sees no difference.
//
// Stage k = 0..N owns the state x_k and the input u_k (u_N is usually empty). The rows are
//   - the dynamics rows of stage k < N: one row per component of x_{k+1}, the defect
//     x_{k+1} - Phi_k(x_k, u_k): entries in (x_k, u_k) and exactly one more, in column
//     x_{k+1}[r] for row dyn + r (a diagonal coupling; its value need not be 1, e.g. after row scaling);
//   - the path rows of stage k: entries in (x_k, u_k) only;
//   - the extra rows: any entries (stage-coupling events such as the release's ballistic row).
// The Hessian of the Lagrangian has entries only inside one stage's (x_k, u_k) block. Variables outside
// every stage are not part of the view: a layout covers every variable.
#pragma once

#include <string>
#include <vector>

#include "backends/nlp/nlp.hpp"

namespace tb {

struct StageLayout {
  struct Stage {
    int x = 0, nx = 0;      ///< x_k = w[x, x + nx)
    int u = 0, nu = 0;      ///< u_k = w[u, u + nu)
    int dyn = 0, ndyn = 0;  ///< dynamics rows [dyn, dyn + ndyn), ndyn = the next stage's nx (0 for the last)
    std::vector<int> path;  ///< path rows of the stage (ascending)
  };
  std::vector<Stage> stages;
  std::vector<int> extra_rows;  ///< rows outside the stage structure (ascending)

  int num_stages() const { return static_cast<int>(stages.size()); }
};

/// Empty when `layout` is a valid stage view of an NLP with n variables, m rows and these patterns:
/// every variable in exactly one x_k or u_k, every row exactly once (dynamics, path or extra), the
/// dynamics of the last stage empty and of every other stage as many rows as x_{k+1} has components,
/// every Jacobian and Hessian entry where the header above allows it. Otherwise one line naming the
/// first violation.
std::string check_stage_layout(const StageLayout& layout, int n, int m, const Sparsity& jacobian,
                               const Sparsity& hessian);

}  // namespace tb
