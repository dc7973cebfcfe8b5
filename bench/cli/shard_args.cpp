#include "bench/cli/shard_args.hpp"

#include <cstdlib>
#include <stdexcept>

#include "bench/lib/cpu_pin.hpp"

namespace tb::cli {

namespace {

// A whole number in [0, 1e6], or -1.
int whole(const std::string& t) {
  if (t.empty() || t.size() > 7 || t.find_first_not_of("0123456789") != std::string::npos) return -1;
  const long v = std::stol(t);
  return v <= 1000000 ? static_cast<int>(v) : -1;
}

std::string env(const char* key) {
  const char* v = std::getenv(key);
  return v ? v : "";
}

}  // namespace

Shard parse_shard(const std::string& text, const std::string& where) {
  Shard s;
  if (text == "slurm") {
    const std::string id = env("SLURM_ARRAY_TASK_ID"), count = env("SLURM_ARRAY_TASK_COUNT"),
                      min = env("SLURM_ARRAY_TASK_MIN");
    if (id.empty() || count.empty())
      throw std::invalid_argument(where + ": slurm: SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT are not set "
                                  "(not inside a Slurm job array; give K/N)");
    const int k = whole(id), n = whole(count), lo = min.empty() ? 0 : whole(min);
    if (k < 0 || n < 1 || lo < 0 || k < lo || k - lo >= n)
      throw std::invalid_argument(where + ": slurm: SLURM_ARRAY_TASK_ID=" + id + ", SLURM_ARRAY_TASK_MIN=" +
                                  (min.empty() ? "(unset)" : min) + ", SLURM_ARRAY_TASK_COUNT=" + count +
                                  " is no shard (the array must be --array=0-(N-1), step 1)");
    s.index = k - lo;
    s.count = n;
    return s;
  }
  const auto slash = text.find('/');
  const int k = slash == std::string::npos ? -1 : whole(text.substr(0, slash));
  const int n = slash == std::string::npos ? -1 : whole(text.substr(slash + 1));
  if (k < 0 || n < 1)
    throw std::invalid_argument(where + ": '" + text + "' is not K/N (e.g. 0/3) or slurm");
  if (k >= n) throw std::invalid_argument(where + ": " + text + ": K must be below N (shards are 0 .. N-1)");
  s.index = k;
  s.count = n;
  return s;
}

std::string shard_folder_name(const Shard& s) {
  return "shard-" + std::to_string(s.index) + "-of-" + std::to_string(s.count);
}

std::vector<int> job_cpus(const std::string& pin, int jobs) {
  if (!pin.empty()) {
    const std::vector<int> cpus = parse_cpu_list(pin, "--pin");
    if (static_cast<int>(cpus.size()) != jobs)
      throw std::invalid_argument("--pin: " + pin + " names " + std::to_string(cpus.size()) + " CPUs for --jobs " +
                                  std::to_string(jobs) + " (one CPU per job)");
    return cpus;
  }
  if (jobs <= 1) return {};
  const std::vector<int> allowed = allowed_cpus();
  if (static_cast<int>(allowed.size()) < jobs)
    throw std::invalid_argument("--jobs: " + std::to_string(jobs) + " jobs, but this process may use " +
                                std::to_string(allowed.size()) + " CPUs (" + cpu_list_text(allowed) +
                                "): runs would share cores");
  return {allowed.begin(), allowed.begin() + jobs};
}

}  // namespace tb::cli
