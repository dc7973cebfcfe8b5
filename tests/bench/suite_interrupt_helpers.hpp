// Helpers of the suite's interruption tests (test_suite_interrupt.cpp, test_suite_moments_heavy.cpp): fresh
// folders, waiting for files, whether a process or a process group is gone (/proc), and a three-run matrix
// of fake runs.
#pragma once

#include <sys/types.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_matrix.hpp"
#include "bench/lib/suite_runner.hpp"
#include "tests/bench/stand_in_run.hpp"

namespace tb::suite::interrupt_helpers {
namespace fs = std::filesystem;

inline fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("tb_test_interrupt_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

inline std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Waits (at most 20 s) until the file exists and is not empty.
inline bool wait_for_file(const fs::path& p) {
  for (int i = 0; i < 4000; ++i) {
    std::error_code ec;
    if (fs::exists(p, ec) && fs::file_size(p, ec) > 0) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

inline bool wait_for_path(const fs::path& p) {
  for (int i = 0; i < 4000; ++i) {
    std::error_code ec;
    if (fs::exists(p, ec)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

// A process is gone when it has no /proc entry or is a zombie nobody has reaped yet.
inline bool process_gone(pid_t pid) {
  for (int i = 0; i < 400; ++i) {
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    if (!stat) return true;
    std::string line;
    std::getline(stat, line);
    const size_t close = line.rfind(')');
    if (close != std::string::npos && close + 2 < line.size() && line[close + 2] == 'Z') return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

// No process left in the group `pgid` (the run's child leads its own group).
inline bool group_gone(pid_t pgid) {
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(e.path() / "stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    const size_t close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 2));
    std::string state;
    long ppid = 0, pgrp = 0;
    rest >> state >> ppid >> pgrp;
    if (pgrp == pgid && state != "Z") return false;
  }
  return true;
}

inline RunRecord quick_record(const RunSpec& run) {
  return stand_in_run::record_of(run, stand_in_run::solved_nlp());
}

inline ScenarioInfo fake_describe(const RunSpec&) { return ScenarioInfo{2, 13.0}; }

// Three runs: ipopt, sqp, slsqp on paper-a2.
inline Matrix three_runs() {
  return parse_matrix("scenarios = [\"paper-a2\"]\nbackends = [\"ipopt\", \"sqp\", \"slsqp\"]\ntimeout_s = 60\n",
                      "three.toml");
}

inline SuiteOptions quiet(const fs::path& out, bool resume = false) {
  SuiteOptions o;
  o.out_dir = out.string();
  o.progress = false;
  o.resume = resume;
  return o;
}

inline std::vector<std::string> overall_ids(const fs::path& out) {
  const CsvTable t = read_csv((out / "runs.csv").string());
  std::vector<std::string> ids;
  for (const auto& r : t.rows)
    if (r[t.column("nlp")] == "all") ids.push_back(r[t.column("run_id")]);
  return ids;
}

}  // namespace tb::suite::interrupt_helpers
