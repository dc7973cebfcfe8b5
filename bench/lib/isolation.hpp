// Process isolation of one solve: a forked child under a hard wall-clock kill, so that a hanging or
// crashing solver cannot hang or crash the suite or max-range that runs it.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace tb {

/// How a child process ended.
struct ChildResult {
  /// kInterrupted: the caller got SIGINT, SIGTERM or SIGHUP under an InterruptGuard and ended the child.
  enum class Kind { kOk, kTimeout, kCrash, kError, kInterrupted };
  Kind kind = Kind::kError;
  nlohmann::json value;  ///< what the function returned (kOk)
  std::string message;   ///< exception text (kError) or signal (kCrash)
  double wall_s = 0;     ///< child's lifetime [s]
  double cpu_s = 0;      ///< child's user + system CPU time [s]
};

/// The hard kill of a run whose solvers have `limit_s` (the suite's timeout_s, max-range's --timeout):
/// 1.25 limit_s + grace_s (10 s), so that a solver that stops at its own limit is validated and recorded (a
/// `time_limit` row with its point and history) before the kill could make it a bare `timeout` row.
inline constexpr double kKillGrace = 10.0;
inline double hard_kill_s(double limit_s, double grace_s = kKillGrace) { return 1.25 * limit_s + grace_s; }

/// The status a run that returned nothing gets in the result files: "timeout", "crash", "error",
/// "interrupted" ("" for kOk).
std::string child_status(ChildResult::Kind kind);

/// While one is alive, SIGINT, SIGTERM and SIGHUP do not end the process: the first one is recorded
/// (interrupt_signal()), run_isolated then ends its child's process group and returns kInterrupted, and the
/// caller stops at its next check. The previous handlers come back with the guard's end.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};
/// The signal an InterruptGuard recorded, 0 for none.
int interrupt_signal();

/// Runs fn() in a forked child and waits at most timeout_s wall-clock seconds, then kills it (SIGKILL),
/// so a hanging solver cannot hang the caller. The child writes fn's JSON to result_path (then renamed
/// into place), and its stdout/stderr to log_path when given. Exceptions in fn become kError.
/// The child leads a process group of its own, which every kill ends whole; it dies with the caller
/// even when the caller is killed by SIGKILL (PR_SET_PDEATHSIG, and a check of its parent at its start).
/// `while_waiting`, when given, is called in the caller with the child's elapsed wall seconds at every check
/// (about every 20 ms: it must be quick), e.g. for a status line.
ChildResult run_isolated(const std::function<nlohmann::json()>& fn, double timeout_s, const std::string& result_path,
                         const std::string& log_path = "",
                         const std::function<void(double elapsed_s)>& while_waiting = {});

/// One child of run_isolated's kind, started and then polled, so that a caller can run several at once
/// (`suite --jobs`). `cpu` >= 0 pins the child (and what it forks) to that CPU before fn runs.
class IsolatedChild {
 public:
  IsolatedChild(const std::function<nlohmann::json()>& fn, double timeout_s, std::string result_path,
                std::string log_path = "", int cpu = -1);
  ~IsolatedChild();  ///< a child still running is killed with its group and reaped
  IsolatedChild(const IsolatedChild&) = delete;
  IsolatedChild& operator=(const IsolatedChild&) = delete;
  /// Does not block: the result once the child has ended, or has been killed at its timeout or because an
  /// InterruptGuard recorded a signal (kInterrupted); false while it runs.
  bool poll(ChildResult& out);
  /// Wall seconds since the child was started.
  double elapsed_s() const;

 private:
  int pid_ = -1;
  double started_ = 0, timeout_s_ = 0;
  std::string result_path_;
};

}  // namespace tb
