// `throwbench merge --out DIR FOLDER...`: the folders of a sharded suite (suite --shard K/N, e.g. the
// tasks of a Slurm job array) joined into one results folder that reads as a single machine's: one
// runs.csv, history.csv, meta.json (every folder's own kept whole under merge.manifests) and runs/<run_id>/.
#pragma once

#include <string>
#include <vector>

namespace tb::suite {

struct MergeOptions {
  std::string out_dir;
  std::vector<std::string> folders;
  bool allow_missing = false;  ///< merge what there is when runs of the matrix have no row (said in meta.json)
  std::string command_line;    ///< recorded in meta.json
};

struct MergeTotals {
  int folders = 0, runs = 0, rows = 0;
  std::vector<std::string> missing;  ///< run ids of the matrix that no folder has (only with allow_missing)
  std::vector<std::string> hosts;    ///< the distinct hosts the runs ran on (runs.csv's host), sorted
};

/// Merges. Refused with std::invalid_argument, one line naming the folders and what differs, when: a folder
/// is not a suite folder of this version (no meta.json, or runs.csv of other columns); two folders ran
/// different matrices (name or text), were built from different commits, ran with other settings
/// (meta.json's run_settings) or expand the matrix into other runs; a run has its overall row in two folders
/// (the duplicated ids listed); a row is of a run outside the matrix; runs of the matrix have no row and
/// !allow_missing (the missing ids listed); --out is one of the folders, or holds a suite's results (a
/// previous merge's are replaced). Rows of a run cut off mid-write (no overall row) are left out as
/// --resume would. objective_gap is recomputed over the merged rows (fill_objective_gap), never copied.
MergeTotals merge_folders(const MergeOptions& options);

}  // namespace tb::suite
