#include "bench/lib/suite_meta.hpp"

#include <sys/utsname.h>
#include <unistd.h>

#include <CLI/Version.hpp>
#include <Eigen/Core>
#include <array>
#include <chrono>
#include <coin/IpoptConfig.h>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <nlopt.h>
#include <sstream>
#include <string>
#include <sundials/sundials_config.h>
#include <suitesparse/SuiteSparse_config.h>
#include <thread>
#include <toml++/toml.h>

#include "problem/model/robot.hpp"

namespace tb::suite {
using Json = nlohmann::json;

namespace {

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  size_t i = 0;
  while (i < s.size() && s[i] == ' ') ++i;
  return s.substr(i);
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return trim(line.substr(colon + 1));
    }
  return "";
}

std::string os_pretty_name() {
  std::ifstream in("/etc/os-release");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("PRETTY_NAME=", 0) == 0) {
      std::string v = line.substr(12);
      if (v.size() >= 2 && v.front() == '"') v = v.substr(1, v.size() - 2);
      return v;
    }
  return "";
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string stringify(int a, int b, int c) {
  return std::to_string(a) + "." + std::to_string(b) + "." + std::to_string(c);
}

}  // namespace

std::string utc_date() { return utc_now(); }

std::string command_output(const std::string& command, bool all_lines) {
  std::FILE* p = ::popen((command + " 2>/dev/null").c_str(), "r");
  if (!p) return "";
  std::array<char, 512> buf{};
  std::string out;
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), p)) out += buf.data();
  ::pclose(p);  // dpkg-query fails for a package that is not installed but still prints the others
  return all_lines ? out : trim(out.substr(0, out.find('\n')));
}

Json collect_meta(const Matrix& matrix, const std::string& command_line) {
  Json m;
  m["date"] = utc_now();
  m["command"] = command_line;
  char host[256] = {0};
  ::gethostname(host, sizeof host - 1);
  m["host"] = host;
  m["cpu"] = cpu_model();
  m["cores"] = std::thread::hardware_concurrency();
  // Other work on the machine inflates wall times: the 1, 5, 15 minute load averages when the suite started.
  {
    std::ifstream in("/proc/loadavg");
    double l1 = 0, l5 = 0, l15 = 0;
    if (in >> l1 >> l5 >> l15) m["load_average"] = {l1, l5, l15};
  }
  struct utsname u {};
  ::uname(&u);
  m["os"] = {{"name", os_pretty_name()}, {"kernel", std::string(u.sysname) + " " + u.release}, {"machine", u.machine}};
#if defined(__clang__)
  m["compiler"] = std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  m["compiler"] = std::string("gcc ") + __VERSION__;
#endif
#ifdef NDEBUG
  m["build"] = "optimized (NDEBUG)";
#else
  m["build"] = "assertions on";
#endif
#if defined(__SANITIZE_ADDRESS__)
  m["build"] = m["build"].get<std::string>() + ", AddressSanitizer";
#endif
#if defined(THROWBENCH_NATIVE)
  m["build"] = m["build"].get<std::string>() + ", -march=native (THROWBENCH_NATIVE)";
#endif
  int nl_major = 0, nl_minor = 0, nl_bugfix = 0;
  nlopt_version(&nl_major, &nl_minor, &nl_bugfix);
  m["libraries"] = {
      {"eigen", stringify(EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION)},
      {"ipopt", IPOPT_VERSION},
      {"nlopt", stringify(nl_major, nl_minor, nl_bugfix)},
      {"sundials", SUNDIALS_VERSION},
      {"suitesparse", stringify(SUITESPARSE_MAIN_VERSION, SUITESPARSE_SUB_VERSION, SUITESPARSE_SUBSUB_VERSION)},
      {"tomlplusplus", stringify(TOML_LIB_MAJOR, TOML_LIB_MINOR, TOML_LIB_PATCH)},
      {"nlohmann_json", stringify(NLOHMANN_JSON_VERSION_MAJOR, NLOHMANN_JSON_VERSION_MINOR, NLOHMANN_JSON_VERSION_PATCH)},
      {"cli11", CLI11_VERSION},
  };
  // One dpkg-query for the installed versions of the solver stack (absent on non-Debian systems).
  Json pkgs = Json::object();
  std::istringstream lines(command_output(
      "dpkg-query -W -f='${Package} ${Version}\\n' coinor-libipopt1v5 libmumps-seq-5.5 libnlopt0 libsundials-cvodes6 "
      "libsuitesparseconfig5 libcholmod3 libeigen3-dev libopenblas0-pthread libblas3",
      true));
  for (std::string line; std::getline(lines, line);) {
    const auto sp = line.find(' ');
    if (sp != std::string::npos && sp + 1 < line.size()) pkgs[line.substr(0, sp)] = line.substr(sp + 1);
  }
  m["debian_packages"] = pkgs;
  const std::string src = source_dir();
  m["git"] = {{"commit", command_output("git -C '" + src + "' rev-parse HEAD")},
              {"dirty", !command_output("git -C '" + src + "' status --porcelain --untracked-files=no").empty()}};
  Json mat;
  mat["name"] = matrix.name;
  mat["description"] = matrix.description;
  mat["file"] = matrix.source;
  mat["text"] = matrix.text;
  mat["scenarios"] = matrix.scenarios;
  mat["backends"] = matrix.backends;
  mat["integrators"] = matrix.integrators;
  mat["hessian"] = matrix.hessian;
  Json tols = Json::array();
  for (const TolTier& t : matrix.tols) tols.push_back({{"name", t.name}, {"tol", t.tol}});
  mat["tol"] = tols;
  Json ws = Json::array();
  for (bool w : matrix.warm_start) ws.push_back(w ? "warm" : "cold");
  mat["warm_start"] = ws;
  mat["goals"] = matrix.goals;
  Json vars = Json::array();
  for (const Variant& v : matrix.variants) vars.push_back(v.label());
  mat["variants"] = vars;
  mat["repeat"] = matrix.repeat;
  mat["timeout_s"] = matrix.timeout_s;
  mat["max_iter"] = matrix.max_iter;
  mat["warm_goal_offset"] = matrix.warm_goal_offset;
  m["matrix"] = mat;
  return m;
}

}  // namespace tb::suite
