// Placeholder until the slsqp backend lands.
#include <stdexcept>

#include "backends/factory.hpp"

namespace tb {
std::unique_ptr<Solver> make_slsqp_solver() { throw std::logic_error("backend 'slsqp' is not built yet"); }
}  // namespace tb
