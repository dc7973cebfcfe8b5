// The ipopt backend: Ipopt's interior point through a TNLP adapter over the NLP contract.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "backends/nlp/solver.hpp"

namespace tb {

/// The ipopt backend (exact or limited-memory Hessian, primal-dual warm start, MUMPS).
std::unique_ptr<Solver> make_ipopt_solver();

/// Every ApplicationReturnStatus of Ipopt 3.11 by name (SolveSummary::native_status), each with its unified
/// status: the backend's one mapping (docs/statuses.md). Two overrides: User_Requested_Stop after the
/// wall-clock limit is time_limit, and a throwing evaluation makes any status but success and time_limit
/// numerical_trouble.
const std::vector<std::pair<std::string, Termination>>& ipopt_statuses();

}  // namespace tb
