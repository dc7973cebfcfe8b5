// Placeholder until the sqp backend lands.
#include <stdexcept>

#include "backends/factory.hpp"

namespace tb {
std::unique_ptr<Solver> make_sqp_solver() { throw std::logic_error("backend 'sqp' is not built yet"); }
}  // namespace tb
