// Process isolation of one solve: a forked child under a hard wall-clock kill, so that a hanging or
// crashing solver cannot hang or crash the suite or max-range that runs it.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace tb {

/// How a child process ended.
struct ChildResult {
  enum class Kind { kOk, kTimeout, kCrash, kError };
  Kind kind = Kind::kError;
  nlohmann::json value;  ///< what the function returned (kOk)
  std::string message;   ///< exception text (kError) or signal (kCrash)
  double wall_s = 0;     ///< child's lifetime [s]
  double cpu_s = 0;      ///< child's user + system CPU time [s]
};

/// The status a run that returned nothing gets in the result files: "timeout", "crash", "error"
/// ("" for kOk).
std::string child_status(ChildResult::Kind kind);

/// Runs fn() in a forked child and waits at most timeout_s wall-clock seconds, then kills it (SIGKILL),
/// so a hanging solver cannot hang the caller. The child writes fn's JSON to result_path (then renamed
/// into place), and its stdout/stderr to log_path when given. Exceptions in fn become kError.
ChildResult run_isolated(const std::function<nlohmann::json()>& fn, double timeout_s, const std::string& result_path,
                         const std::string& log_path = "");

}  // namespace tb
