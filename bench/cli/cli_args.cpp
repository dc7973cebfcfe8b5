#include "bench/cli/cli_args.hpp"

#include <iostream>

namespace tb::cli {

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::optional<int> parse_args(CLI::App& app, const std::vector<std::string>& args, const std::string& command) {
  try {
    std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 consumes from the back
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help() << std::flush;
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << command << ": " << one_line(e.what()) << " (see --help)\n";
    return 2;
  }
  return std::nullopt;
}

}  // namespace tb::cli
