#include "bench/lib/isolation.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "bench/lib/csv.hpp"
#include "problem/common/clock.hpp"

namespace tb {
namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};
volatile std::sig_atomic_t g_interrupt = 0;
int g_guards = 0;
struct sigaction g_previous[3];

extern "C" void record_interrupt(int sig) {
  if (g_interrupt == 0) g_interrupt = sig;
}

// Ends the child's whole process group (its own children too) and reaps the child.
void kill_group(pid_t pid, int* status, struct rusage* ru) {
  ::kill(-pid, SIGKILL);
  ::kill(pid, SIGKILL);  // in case it had not yet made its group
  while (wait4(pid, status, 0, ru) < 0 && errno == EINTR) {
  }
}

// The child's side: never returns into the caller's stack (no destructors, no atexit handlers of the parent).
[[noreturn]] void run_child(const std::function<Json()>& fn, const std::string& result_path,
                            const std::string& log_path, pid_t parent) {
  // A group of its own, so that the caller ends it whole; death with the caller, even by SIGKILL; the
  // caller's interrupt handlers are not the child's.
  ::setpgid(0, 0);
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (::getppid() != parent) _exit(5);  // the caller died before the line above
  for (int sig : kStopSignals) std::signal(sig, SIG_DFL);
  if (!log_path.empty()) {
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
      ::close(fd);
    }
  }
  int code = 0;
  Json out;
  try {
    out = fn();
  } catch (const std::exception& e) {
    out = Json{{"error", e.what()}};
    code = 3;
  } catch (...) {
    out = Json{{"error", "unknown exception"}};
    code = 3;
  }
  try {
    write_text_atomic(result_path, out.dump(-1, ' ', false, Json::error_handler_t::replace));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());  // into the log: why there is no result
    code = 4;
  }
  std::fflush(stdout);
  std::fflush(stderr);
  _exit(code);
}

// What the child left: its result file, or why there is none.
void read_child_result(const std::string& result_path, int status, ChildResult& res) {
  if (WIFSIGNALED(status)) {
    res.kind = ChildResult::Kind::kCrash;
    res.message = std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" +
                  strsignal(WTERMSIG(status)) + ")";
    return;
  }
  std::ifstream in(result_path);
  if (!in) {
    res.kind = ChildResult::Kind::kCrash;
    res.message = "exited with code " + std::to_string(WEXITSTATUS(status)) + " without a result" +
                  (WEXITSTATUS(status) == 4 ? std::string(" (it could not write it: see its log)") : std::string());
    return;
  }
  try {
    in >> res.value;
  } catch (const std::exception& e) {
    res.kind = ChildResult::Kind::kCrash;
    res.message = std::string("unreadable result: ") + e.what();
    return;
  }
  if (res.value.is_object() && res.value.contains("error")) {
    res.kind = ChildResult::Kind::kError;
    res.message = res.value["error"].is_string() ? res.value["error"].get<std::string>() : std::string();
    return;
  }
  res.kind = ChildResult::Kind::kOk;
}

}  // namespace

std::string child_status(ChildResult::Kind kind) {
  switch (kind) {
    case ChildResult::Kind::kOk: return "";
    case ChildResult::Kind::kTimeout: return "timeout";
    case ChildResult::Kind::kCrash: return "crash";
    case ChildResult::Kind::kError: return "error";
    case ChildResult::Kind::kInterrupted: return "interrupted";
  }
  return "error";
}

InterruptGuard::InterruptGuard() {
  if (g_guards++ > 0) return;
  g_interrupt = 0;
  struct sigaction sa {};
  sa.sa_handler = record_interrupt;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a wait in progress returns EINTR
  for (int i = 0; i < 3; ++i) ::sigaction(kStopSignals[i], &sa, &g_previous[i]);
}

InterruptGuard::~InterruptGuard() {
  if (--g_guards > 0) return;
  for (int i = 0; i < 3; ++i) ::sigaction(kStopSignals[i], &g_previous[i], nullptr);
  g_interrupt = 0;
}

int interrupt_signal() { return g_interrupt; }

namespace {
double monotonic_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

IsolatedChild::IsolatedChild(const std::function<Json()>& fn, double timeout_s, std::string result_path,
                             std::string log_path, int cpu)
    : timeout_s_(timeout_s), result_path_(std::move(result_path)) {
  std::error_code ec;
  fs::remove(result_path_, ec);
  std::fflush(stdout);
  std::fflush(stderr);
  started_ = monotonic_s();
  const pid_t parent = ::getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    if (cpu >= 0) {  // before anything of the run: its whole process on its own core
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cpu, &set);
      ::sched_setaffinity(0, sizeof set, &set);
    }
    run_child(fn, result_path_, log_path, parent);
  }
  ::setpgid(pid, pid);  // also here, so that the group exists whichever of the two runs first
  pid_ = pid;
}

IsolatedChild::~IsolatedChild() {
  if (pid_ <= 0) return;
  int status = 0;
  struct rusage ru {};
  kill_group(pid_, &status, &ru);
}

bool IsolatedChild::poll(ChildResult& res) {
  if (pid_ <= 0) return false;
  int status = 0;
  struct rusage ru {};
  bool timed_out = false, interrupted = false;
  const pid_t r = wait4(pid_, &status, WNOHANG, &ru);
  if (r < 0 && errno != EINTR) throw std::runtime_error(std::string("wait4 failed: ") + std::strerror(errno));
  if (r != pid_) {
    if (g_interrupt != 0) {
      kill_group(pid_, &status, &ru);
      interrupted = true;
    } else if (monotonic_s() - started_ >= timeout_s_) {
      kill_group(pid_, &status, &ru);
      timed_out = true;
    } else {
      return false;
    }
  }
  pid_ = -1;
  res = ChildResult{};
  res.wall_s = monotonic_s() - started_;
  res.cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
              1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  if (interrupted) {
    res.kind = ChildResult::Kind::kInterrupted;
    res.message = std::string("interrupted by SIG") + sigabbrev_np(g_interrupt);
    return true;
  }
  if (timed_out) {
    res.kind = ChildResult::Kind::kTimeout;
    res.message = "killed after " + format_number(timeout_s_) + " s";
    return true;
  }
  read_child_result(result_path_, status, res);
  return true;
}

double IsolatedChild::elapsed_s() const { return monotonic_s() - started_; }

ChildResult run_isolated(const std::function<Json()>& fn, double timeout_s, const std::string& result_path,
                         const std::string& log_path, const std::function<void(double)>& while_waiting) {
  IsolatedChild child(fn, timeout_s, result_path, log_path);
  ChildResult res;
  auto nap = std::chrono::microseconds(500);
  while (!child.poll(res)) {
    if (while_waiting) while_waiting(child.elapsed_s());
    std::this_thread::sleep_for(nap);
    nap = std::min(nap * 2, std::chrono::microseconds(20000));
  }
  return res;
}

}  // namespace tb
