// The ipopt backend: Ipopt's interior point through a TNLP adapter over the NLP contract.
#pragma once

#include <memory>

#include "backends/nlp/solver.hpp"

namespace tb {

/// The ipopt backend (exact or limited-memory Hessian, primal-dual warm start, MUMPS).
std::unique_ptr<Solver> make_ipopt_solver();

}  // namespace tb
