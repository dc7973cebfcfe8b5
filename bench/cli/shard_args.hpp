// `suite --shard K/N|slurm`, `--jobs J`, `--pin CPUS`: parsed and checked (bench/cli/shard_args.cpp).
#pragma once

#include <string>
#include <vector>

namespace tb::cli {

struct Shard {
  int index = 0, count = 1;
};

/// "K/N" with 0 <= K < N, or "slurm": K = $SLURM_ARRAY_TASK_ID - $SLURM_ARRAY_TASK_MIN (0 when unset),
/// N = $SLURM_ARRAY_TASK_COUNT. Throws std::invalid_argument("<where>: ...") naming what is wrong.
Shard parse_shard(const std::string& text, const std::string& where);

/// "shard-K-of-N": the shard's folder under --out.
std::string shard_folder_name(const Shard& s);

/// The CPUs of `jobs` jobs: --pin's list (exactly one CPU per job), else for jobs > 1 the first `jobs`
/// CPUs this process may use, else none (not pinned). Throws std::invalid_argument naming --pin or --jobs.
std::vector<int> job_cpus(const std::string& pin, int jobs);

}  // namespace tb::cli
