#include "bench/lib/cpu_pin.hpp"

#include <sched.h>

#include <algorithm>
#include <fstream>
#include <set>
#include <stdexcept>

namespace tb {

namespace {

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  return s.substr(i);
}

int parse_index(const std::string& t, const std::string& where, const std::string& whole) {
  if (t.empty() || t.size() > 5 || t.find_first_not_of("0123456789") != std::string::npos)
    throw std::invalid_argument(where + ": '" + whole + "' is not a CPU list (e.g. 3, 0,2 or 0-3)");
  return std::stoi(t);
}

std::string first_line(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) return "";
  return trim(line);
}

}  // namespace

std::vector<int> allowed_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (::sched_getaffinity(0, sizeof set, &set) != 0) return cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  return cpus;
}

std::string cpu_list_text(const std::vector<int>& cpus) {
  std::string s;
  for (size_t i = 0; i < cpus.size();) {
    size_t j = i;
    while (j + 1 < cpus.size() && cpus[j + 1] == cpus[j] + 1) ++j;
    if (!s.empty()) s += ",";
    s += std::to_string(cpus[i]);
    if (j > i) s += "-" + std::to_string(cpus[j]);
    i = j + 1;
  }
  return s;
}

std::vector<int> parse_cpu_list(const std::string& text, const std::string& where) {
  std::vector<int> cpus;
  std::set<int> seen;
  size_t start = 0;
  if (text.empty()) throw std::invalid_argument(where + ": empty CPU list (e.g. 3, 0,2 or 0-3)");
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    const size_t dash = item.find('-');
    int lo = 0, hi = 0;
    if (dash == std::string::npos) {
      lo = hi = parse_index(item, where, text);
    } else {
      lo = parse_index(item.substr(0, dash), where, text);
      hi = parse_index(item.substr(dash + 1), where, text);
      if (hi < lo) throw std::invalid_argument(where + ": '" + item + "' is a descending range");
    }
    for (int c = lo; c <= hi; ++c) {
      if (!seen.insert(c).second) throw std::invalid_argument(where + ": CPU " + std::to_string(c) + " is listed twice");
      cpus.push_back(c);
    }
    start = comma + 1;
  }
  const std::vector<int> allowed = allowed_cpus();
  for (const int c : cpus)
    if (!std::binary_search(allowed.begin(), allowed.end(), c))
      throw std::invalid_argument(where + ": CPU " + std::to_string(c) + " is not available to this process (allowed: " +
                                  cpu_list_text(allowed) + ")");
  return cpus;
}

bool pin_to_cpu(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return ::sched_setaffinity(0, sizeof set, &set) == 0;
}

nlohmann::json cpu_description(int cpu) {
  nlohmann::json d = {{"cpu", cpu}};
  // /proc/cpuinfo: the block whose "processor" is this CPU.
  std::ifstream in("/proc/cpuinfo");
  bool mine = false;
  for (std::string line; std::getline(in, line);) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = trim(line.substr(0, colon)), value = trim(line.substr(colon + 1));
    if (key == "processor") mine = value == std::to_string(cpu);
    else if (mine && key == "model name") d["model"] = value;
    else if (mine && key == "cpu MHz") d["mhz_at_start"] = value;
  }
  const std::string sys = "/sys/devices/system/cpu/cpu" + std::to_string(cpu) + "/cpufreq/";
  if (const std::string g = first_line(sys + "scaling_governor"); !g.empty()) d["governor"] = g;
  if (const std::string f = first_line(sys + "cpuinfo_max_freq"); !f.empty()) d["max_khz"] = f;
  if (const std::string dr = first_line(sys + "scaling_driver"); !dr.empty()) d["driver"] = dr;
  return d;
}

}  // namespace tb
