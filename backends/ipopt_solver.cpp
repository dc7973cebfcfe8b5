// Placeholder until the ipopt backend lands.
#include <stdexcept>

#include "backends/factory.hpp"

namespace tb {
std::unique_ptr<Solver> make_ipopt_solver() { throw std::logic_error("backend 'ipopt' is not built yet"); }
}  // namespace tb
