// Makers of the individual backends, used by create_solver() (backends/factory.cpp).
#pragma once

#include <memory>

#include "backends/solver.hpp"

namespace tb {

std::unique_ptr<Solver> make_ipopt_solver();   // backends/ipopt_solver.cpp
std::unique_ptr<Solver> make_slsqp_solver();   // backends/slsqp_solver.cpp
std::unique_ptr<Solver> make_sqp_solver();     // backends/sqp_solver.cpp

}  // namespace tb
