#include "bench/lib/isolation.hpp"

#include <fcntl.h>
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



// The child's side: never returns into the caller's stack (no destructors, no atexit handlers of the parent).
[[noreturn]] void run_child(const std::function<Json()>& fn, const std::string& result_path,
                            const std::string& log_path) {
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
  } catch (...) {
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
    res.message = "exited with code " + std::to_string(WEXITSTATUS(status)) + " without a result";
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
  }
  return "error";
}

ChildResult run_isolated(const std::function<Json()>& fn, double timeout_s, const std::string& result_path,
                         const std::string& log_path) {
  std::error_code ec;
  fs::remove(result_path, ec);
  std::fflush(stdout);
  std::fflush(stderr);
  const Stopwatch t0;
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) run_child(fn, result_path, log_path);

  ChildResult res;
  int status = 0;
  struct rusage ru {};
  bool timed_out = false;
  auto nap = std::chrono::microseconds(500);
  for (;;) {
    const pid_t r = wait4(pid, &status, WNOHANG, &ru);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) throw std::runtime_error(std::string("wait4 failed: ") + std::strerror(errno));
    if (t0.wall_s() >= timeout_s) {
      ::kill(pid, SIGKILL);
      while (wait4(pid, &status, 0, &ru) < 0 && errno == EINTR) {
      }
      timed_out = true;
      break;
    }
    std::this_thread::sleep_for(nap);
    nap = std::min(nap * 2, std::chrono::microseconds(20000));
  }
  res.wall_s = t0.wall_s();
  res.cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
              1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  if (timed_out) {
    res.kind = ChildResult::Kind::kTimeout;
    res.message = "killed after " + format_number(timeout_s) + " s";
    return res;
  }
  read_child_result(result_path, status, res);
  return res;
}

}  // namespace tb
