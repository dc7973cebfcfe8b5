// Placeholder until this command lands.
#include <cstdio>

#include "bench/cli/commands.hpp"

namespace tb::cli {
int run_max_range(const std::vector<std::string>&) {
  std::fprintf(stderr, "throwbench: this command is not available yet\n");
  return 2;
}
}  // namespace tb::cli
