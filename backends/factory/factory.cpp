#include "backends/factory/factory.hpp"

#include <stdexcept>

#include "backends/ipopt/ipopt_solver.hpp"
#include "backends/slsqp/slsqp_solver.hpp"
#include "backends/sqp/sqp_solver.hpp"

namespace tb {

std::vector<std::string> solver_names() { return {"ipopt", "slsqp", "sqp"}; }

std::unique_ptr<Solver> create_solver(const std::string& name) {
  if (name == "ipopt") return make_ipopt_solver();
  if (name == "slsqp") return make_slsqp_solver();
  if (name == "sqp") return make_sqp_solver();
  std::string known;
  for (const std::string& n : solver_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("--backend: unknown backend '" + name + "' (known: " + known + ")");
}

}  // namespace tb
