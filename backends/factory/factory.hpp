// Backends chosen by name (Ceres-style Create(type)): the one place that knows every backend.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "backends/nlp/solver.hpp"

namespace tb {

/// Creates "ipopt", "slsqp" or "sqp" with default options; throws std::invalid_argument naming the
/// unknown backend and the known ones.
std::unique_ptr<Solver> create_solver(const std::string& name);
/// The names create_solver() knows.
std::vector<std::string> solver_names();

}  // namespace tb
