// Pinning runs to CPUs (`suite --pin`, `--jobs`): the CPU list syntax, the CPUs this process may use, and
// what is readable about a CPU (model, frequency governor) for meta.json.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace tb {

/// Parses a CPU list as taskset and Slurm write it: "3", "0,2", "0-3", "0-1,4". Throws
/// std::invalid_argument("<where>: ...") for anything else, a repeated CPU, or a CPU this process may not
/// run on (not in allowed_cpus(), named with the allowed list).
std::vector<int> parse_cpu_list(const std::string& text, const std::string& where);

/// The CPUs this process may run on (sched_getaffinity), ascending.
std::vector<int> allowed_cpus();

/// "0-3,6": the list as parse_cpu_list reads it.
std::string cpu_list_text(const std::vector<int>& cpus);

/// Pins the calling process (and what it forks later) to one CPU; false when the kernel refuses.
bool pin_to_cpu(int cpu);

/// {"cpu": N, "model", "mhz_at_start", "governor", "max_khz", "driver"}: the fields that are readable (/proc/cpuinfo,
/// /sys/devices/system/cpu/cpuN/cpufreq/); a field that is not is left out.
nlohmann::json cpu_description(int cpu);

}  // namespace tb
