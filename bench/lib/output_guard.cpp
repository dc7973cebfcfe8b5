#include "bench/lib/output_guard.hpp"

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace tb {
namespace fs = std::filesystem;

namespace {

// An ignored entry: a file whatever it holds, a folder only when empty.
bool ignorable(const fs::path& p) {
  std::error_code ec;
  return !fs::is_directory(p, ec) || fs::is_empty(p, ec);
}

}  // namespace

void refuse_earlier_results(const std::string& path, const std::string& option, const std::string& advice,
                            const std::vector<std::string>& ignored) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) return;
  std::string entry;
  if (fs::is_directory(st)) {
    // The first entry in name order, so that the message does not depend on the directory's order.
    std::vector<std::string> held;
    for (fs::directory_iterator it(path, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      const bool skip = std::find(ignored.begin(), ignored.end(), name) != ignored.end() && ignorable(it->path());
      if (!skip) held.push_back(name);
    }
    if (ec) throw std::invalid_argument(option + ": " + path + ": cannot read the folder: " + ec.message());
    if (held.empty()) return;
    std::sort(held.begin(), held.end());
    entry = held.front() + (held.size() > 1 ? " and " + std::to_string(held.size() - 1) + " more" : "");
  } else {
    if (fs::file_size(path, ec) == 0 && !ec) return;
    entry = "earlier results";
  }
  throw std::invalid_argument(option + ": " + path + " already holds " + entry + " (" + advice + ")");
}

void require_kind(const std::string& path, bool want_folder, const std::string& option) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st) || fs::is_directory(st) == want_folder) return;
  throw std::invalid_argument(option + ": " + path + (want_folder ? " is a file, not a folder" : " is a folder, not a file"));
}

void remove_entries(const std::string& dir, const std::vector<std::string>& names) {
  for (const std::string& n : names) {
    const fs::path p = fs::path(dir) / n;
    std::error_code ec;
    fs::remove_all(p, ec);
    if (ec) throw std::runtime_error(p.string() + ": cannot remove: " + ec.message());
  }
}

}  // namespace tb
