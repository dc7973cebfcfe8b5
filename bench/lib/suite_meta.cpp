#include "bench/lib/suite_meta.hpp"

#include <dlfcn.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <CLI/Version.hpp>
#include <Eigen/Core>
#include <array>
#include <chrono>
#include <coin/IpoptConfig.h>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <nlopt.h>
#include <sstream>
#include <string>
#include <sundials/sundials_config.h>
#include <suitesparse/SuiteSparse_config.h>
#include <thread>
#include <toml++/toml.h>

#include "backends/factory/factory.hpp"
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

std::string blas_library() {
  void* sym = ::dlsym(RTLD_DEFAULT, "dgemm_");
  Dl_info info{};
  if (!sym || ::dladdr(sym, &info) == 0 || !info.dli_fname) return "unknown (no dgemm_ in this process)";
  std::error_code ec;
  const std::filesystem::path real = std::filesystem::canonical(info.dli_fname, ec);
  const std::string path = ec ? std::string(info.dli_fname) : real.string();
  std::string kind = "unknown BLAS";
  if (path.find("openblas") != std::string::npos) kind = "OpenBLAS";
  else if (path.find("blis") != std::string::npos) kind = "BLIS";
  else if (path.find("atlas") != std::string::npos) kind = "ATLAS";
  else if (path.find("mkl") != std::string::npos) kind = "Intel MKL";
  else if (path.find("/blas/") != std::string::npos) kind = "reference BLAS (netlib)";
  return kind + ", " + path;
}

Json backend_settings(const Matrix& matrix) {
  const std::vector<RunSpec> runs = expand_runs(matrix, 1);
  Json out = Json::object();
  int nl_major = 0, nl_minor = 0, nl_bugfix = 0;
  nlopt_version(&nl_major, &nl_minor, &nl_bugfix);
  for (const std::string& b : matrix.backends) {
    const std::unique_ptr<Solver> solver = create_solver(b);
    const auto given = matrix.options.find(b);
    const BackendOptions options = given == matrix.options.end() ? BackendOptions{} : given->second;
    // Every setting that differs from the solver's default, over the tolerances and Hessian modes its runs use.
    std::vector<std::string> hessians;
    std::map<std::string, Json> differing;  // name -> {value(s), default, set_by}
    std::vector<std::string> order;
    std::set<std::pair<double, std::string>> seen;
    for (const RunSpec& r : runs) {
      if (r.backend != b) continue;
      if (std::find(hessians.begin(), hessians.end(), r.hessian) == hessians.end()) hessians.push_back(r.hessian);
      if (!seen.insert({r.tol.tol, r.hessian}).second) continue;
      SolverOptions so;
      so.tol = r.tol.tol;
      so.max_iter = matrix.max_iter;
      so.hessian = parse_hessian_mode(r.hessian);
      so.backend = options;
      for (const OptionSetting& s : solver->non_default_settings(so)) {
        auto [it, fresh] = differing.emplace(s.name, Json{{"option", s.name}, {"value", s.value},
                                                          {"default", s.default_value}, {"set_by", s.set_by}});
        if (fresh) order.push_back(s.name);
        else if (it->second["value"].get<std::string>().find(s.value) == std::string::npos)
          it->second["value"] = it->second["value"].get<std::string>() + " | " + s.value;
      }
    }
    Json list = Json::array();
    for (const std::string& name : order) list.push_back(differing[name]);
    const std::string version = b == "ipopt"   ? std::string("Ipopt ") + IPOPT_VERSION
                                : b == "slsqp" ? "NLopt " + stringify(nl_major, nl_minor, nl_bugfix) + " SLSQP"
                                               : std::string("throwbench's sparse SQP (backends/sqp)");
    out[b] = {{"solver", version},
              {"linear_solver", solver->linear_solver(options)},
              // Only Ipopt's MUMPS and Ipopt itself call BLAS; the SQP's LDL and NLopt's SLSQP have their own kernels.
              {"blas", b == "ipopt" ? blas_library() : std::string("none (its own kernels)")},
              {"hessian", hessians},
              {"options", options_text(options)},
              {"non_default", list}};
  }
  return out;
}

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
#if defined(THROWBENCH_ISA_NAME)
  m["build"] = m["build"].get<std::string>() + ", instruction set " + THROWBENCH_ISA_NAME;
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
  Json opts = Json::object();
  for (const auto& [backend, options] : matrix.options) opts[backend] = options;
  mat["options"] = opts;
  m["matrix"] = mat;
  m["backends"] = backend_settings(matrix);
  return m;
}

}  // namespace tb::suite
