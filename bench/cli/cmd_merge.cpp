// `throwbench merge --out DIR FOLDER...`: the shards of a suite (suite --shard K/N, a Slurm job array's
// tasks) joined into one results folder (bench/lib/suite_merge.hpp), which reports/render.sh renders as it
// renders a single machine's.
#include <CLI/CLI.hpp>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/cli/cli_args.hpp"
#include "bench/cli/commands.hpp"
#include "bench/lib/csv.hpp"
#include "bench/lib/suite_merge.hpp"
#include "bench/lib/suite_summary.hpp"

namespace tb::cli {

int run_merge(const std::vector<std::string>& args) {
  CLI::App app{"throwbench merge: join the folders of a sharded suite into one results folder", "throwbench merge"};
  suite::MergeOptions opt;
  bool quiet = false;
  app.add_option("--out", opt.out_dir, "the merged folder (created; a previous merge there is replaced)")
      ->type_name("DIR")
      ->required();
  app.add_flag("--allow-missing", opt.allow_missing,
               "merge what there is when runs of the matrix have no row (the report says which are missing)");
  app.add_flag("--quiet", quiet, "no backend comparison on stdout");
  app.add_option("FOLDER", opt.folders, "the shards' folders (suite --shard K/N: DIR/shard-K-of-N)")->required();
  app.footer(
      "\nWrites DIR/runs.csv, history.csv, meta.json (every folder's own meta.json under merge.manifests),\n"
      "COLUMNS.md and runs/<run_id>/. Refused, naming what differs: folders of different matrices, commits or\n"
      "settings; a run in two folders (the ids listed); runs of the matrix without a row (the ids listed;\n"
      "--allow-missing merges the rest and records them). objective_gap is recomputed over the merged rows.\n"
      "Exit status 0, 2 when refused.");
  if (const std::optional<int> rc = parse_args(app, args, "throwbench merge")) return *rc;
  opt.command_line = "throwbench merge";
  for (const std::string& a : args) opt.command_line += " " + a;
  try {
    const suite::MergeTotals t = suite::merge_folders(opt);
    if (!quiet) std::cout << suite::summary_table(read_csv(opt.out_dir + "/runs.csv"));
    std::cout << "merge: " << t.runs << " runs (" << t.rows << " rows) from " << t.folders << " folders into "
              << opt.out_dir << "; hosts:";
    for (const std::string& h : t.hosts) std::cout << " " << h;
    std::cout << "\n";
    if (!t.missing.empty()) {
      std::cout << "merge: " << t.missing.size() << " runs of the matrix missing (--allow-missing):";
      for (const std::string& id : t.missing) std::cout << " " << id;
      std::cout << "\n";
    }
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "throwbench " << one_line(e.what()) << "\n";
    return 2;
  }
}

}  // namespace tb::cli
