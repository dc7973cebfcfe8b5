#include "bench/lib/suite_merge.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include "bench/lib/csv.hpp"
#include "bench/lib/folder_lock.hpp"
#include "bench/lib/suite_csv.hpp"
#include "bench/lib/suite_meta.hpp"
#include "bench/lib/suite_runner.hpp"

namespace tb::suite {
namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

struct Folder {
  std::string path;
  Json meta;
  CsvTable runs, history;
  std::vector<std::string> complete;  ///< run ids with their overall row, in the file's order
};

std::string joined_ids(const std::vector<std::string>& ids) {
  std::string s;
  for (const std::string& id : ids) s += (s.empty() ? "" : ", ") + id;
  return s;
}

Folder read_folder(const std::string& path) {
  Folder f;
  f.path = path;
  const fs::path dir(path);
  if (!fs::is_directory(dir)) throw std::invalid_argument("merge: " + path + ": no such folder");
  std::ifstream in(dir / "meta.json");
  if (!in) throw std::invalid_argument("merge: " + path + ": no meta.json (not a folder written by throwbench suite)");
  try {
    in >> f.meta;
  } catch (const std::exception&) {
    throw std::invalid_argument("merge: " + path + "/meta.json: not readable JSON");
  }
  if (!f.meta.is_object() || !f.meta.contains("matrix"))
    throw std::invalid_argument("merge: " + path + "/meta.json: no matrix (not a folder written by throwbench suite)");
  if (f.meta.contains("merge"))
    throw std::invalid_argument("merge: " + path + " is itself a merged folder: merge the shards' folders");
  f.runs = read_csv((dir / "runs.csv").string());
  // A shard that ran no run yet (killed before its first row) has no runs.csv: its runs are missing.
  if (!f.runs.header.empty() && f.runs.header != runs_columns())
    throw std::invalid_argument("merge: " + path + "/runs.csv has other columns than this version writes");
  f.history = read_csv((dir / "history.csv").string());
  if (!f.history.header.empty() && f.history.header != suite_history_columns())
    throw std::invalid_argument("merge: " + path + "/history.csv has other columns than this version writes");
  f.complete = completed_run_ids(f.runs);
  return f;
}

std::string text_of(const Json& j) { return j.is_string() ? j.get<std::string>() : j.dump(); }

// Two folders must be of one experiment: the same matrix (name and text), commit and settings, and the
// same expansion into runs. The first difference is named.
void check_same_experiment(const Folder& a, const Folder& b) {
  const Json &ma = a.meta["matrix"], &mb = b.meta["matrix"];
  if (ma.value("name", "") != mb.value("name", ""))
    throw std::invalid_argument("merge: " + b.path + " ran matrix '" + mb.value("name", "") + "', " + a.path +
                                " matrix '" + ma.value("name", "") + "': not shards of one suite");
  if (ma.value("text", "") != mb.value("text", ""))
    throw std::invalid_argument("merge: " + b.path + " and " + a.path + " ran different texts of matrix '" +
                                ma.value("name", "") + "' (its file changed between them)");
  const std::string ca = a.meta.contains("git") ? text_of(a.meta["git"].value("commit", Json(""))) : "",
                    cb = b.meta.contains("git") ? text_of(b.meta["git"].value("commit", Json(""))) : "";
  if (ca != cb)
    throw std::invalid_argument("merge: " + b.path + " was built from commit " + (cb.empty() ? "unknown" : cb) + ", " +
                                a.path + " from commit " + (ca.empty() ? "unknown" : ca) + ": not comparable");
  Json sa = a.meta.value("run_settings", Json::object()), sb = b.meta.value("run_settings", Json::object());
  sa.erase("shard");
  sb.erase("shard");
  for (const auto& [key, value] : sa.items())
    if (sb.contains(key) && sb[key] != value)
      throw std::invalid_argument("merge: " + b.path + " ran with " + key + " = " + sb[key].dump() + ", " + a.path +
                                  " with " + value.dump());
  if (a.meta.contains("matrix_run_ids") && b.meta.contains("matrix_run_ids") &&
      a.meta["matrix_run_ids"] != b.meta["matrix_run_ids"])
    throw std::invalid_argument("merge: " + b.path + " expands the matrix into other runs than " + a.path +
                                " (another --repeat or discretization flag?)");
}

}  // namespace

MergeTotals merge_folders(const MergeOptions& options) {
  if (options.out_dir.empty()) throw std::invalid_argument("merge: --out: required (the merged folder)");
  if (options.folders.empty()) throw std::invalid_argument("merge: no folders to merge (give the shards' folders)");
  std::vector<Folder> folders;
  const fs::path out = fs::weakly_canonical(options.out_dir);
  for (const std::string& p : options.folders) {
    if (fs::exists(p) && fs::weakly_canonical(p) == out)
      throw std::invalid_argument("merge: --out " + options.out_dir + " is one of the folders to merge");
    for (const Folder& f : folders)
      if (fs::weakly_canonical(f.path) == fs::weakly_canonical(p))
        throw std::invalid_argument("merge: " + p + " is given twice");
    folders.push_back(read_folder(p));
  }
  for (size_t i = 1; i < folders.size(); ++i) check_same_experiment(folders[0], folders[i]);

  // The matrix's runs in its order (every shard records the whole expansion); folders of a version
  // without it: the runs they have.
  std::vector<std::string> expected;
  if (folders[0].meta.contains("matrix_run_ids"))
    expected = folders[0].meta["matrix_run_ids"].get<std::vector<std::string>>();
  std::map<std::string, size_t> owner;  // run id -> folder
  std::vector<std::string> duplicated;
  for (size_t i = 0; i < folders.size(); ++i)
    for (const std::string& id : folders[i].complete) {
      const auto [it, fresh] = owner.emplace(id, i);
      if (!fresh) duplicated.push_back(id + " (" + folders[it->second].path + " and " + folders[i].path + ")");
    }
  if (!duplicated.empty())
    throw std::invalid_argument("merge: " + std::to_string(duplicated.size()) + " runs are in two folders: " +
                                joined_ids(duplicated));
  if (expected.empty())
    for (const Folder& f : folders) expected.insert(expected.end(), f.complete.begin(), f.complete.end());
  const std::set<std::string> in_matrix(expected.begin(), expected.end());
  std::vector<std::string> foreign, missing;
  for (const auto& [id, i] : owner)
    if (!in_matrix.count(id)) foreign.push_back(id + " (" + folders[i].path + ")");
  if (!foreign.empty())
    throw std::invalid_argument("merge: " + std::to_string(foreign.size()) + " runs are not of the matrix: " + joined_ids(foreign));
  for (const std::string& id : expected)
    if (!owner.count(id)) missing.push_back(id);
  if (!missing.empty() && !options.allow_missing)
    throw std::invalid_argument("merge: " + std::to_string(missing.size()) + " of " + std::to_string(expected.size()) +
                                " runs of the matrix have no row (a shard that did not run or did not finish: re-run "
                                "its array task, or merge with --allow-missing): " + joined_ids(missing));

  // The output: a fresh folder, or a previous merge's (replaced); never a suite's own results.
  fs::create_directories(options.out_dir);
  const FolderLock lock(options.out_dir, "merge: --out");
  const fs::path dir(options.out_dir);
  if (fs::exists(dir / "runs.csv")) {
    Json old;
    try {
      std::ifstream in(dir / "meta.json");
      in >> old;
    } catch (const std::exception&) {
      old = Json();
    }
    if (!old.is_object() || !old.contains("merge"))
      throw std::invalid_argument("merge: --out " + options.out_dir +
                                  " holds the results of a suite (not of a merge); choose another folder");
    std::error_code ec;
    fs::remove_all(dir / "runs", ec);
  }
  fs::create_directories(dir / "runs");

  // Rows in the matrix's order, each run's rows as its folder has them; objective_gap recomputed.
  CsvTable runs{runs_columns(), {}}, history{suite_history_columns(), {}};
  std::map<std::string, std::vector<const std::vector<std::string>*>> rows_of, hist_of;
  for (const Folder& f : folders) {
    const int c = f.runs.column("run_id");
    for (const auto& r : f.runs.rows)
      if (c >= 0 && owner.count(r[c]) && &folders[owner[r[c]]] == &f) rows_of[r[c]].push_back(&r);
    const int h = f.history.column("run_id");
    for (const auto& r : f.history.rows)
      if (h >= 0 && owner.count(r[h]) && &folders[owner[r[h]]] == &f) hist_of[r[h]].push_back(&r);
  }
  MergeTotals totals;
  totals.folders = static_cast<int>(folders.size());
  totals.missing = missing;
  std::set<std::string> hosts;
  const int c_host = runs.column("host");
  Json present = Json::array();
  for (const std::string& id : expected) {
    if (!owner.count(id)) continue;
    ++totals.runs;
    present.push_back(id);
    for (const auto* r : rows_of[id]) {
      runs.rows.push_back(*r);
      if (c_host >= 0 && !(*r)[c_host].empty()) hosts.insert((*r)[c_host]);
    }
    for (const auto* r : hist_of[id]) history.rows.push_back(*r);
    const fs::path from = fs::path(folders[owner[id]].path) / "runs" / id;
    if (fs::exists(from))
      fs::copy(from, dir / "runs" / id, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  }
  totals.rows = static_cast<int>(runs.rows.size());
  totals.hosts.assign(hosts.begin(), hosts.end());
  fill_objective_gap(runs);  // over every shard's rows: the best known objective of each NLP, after the merge

  // meta.json: the first folder's description of the experiment (matrix, commit, libraries, settings), with
  // every folder's own meta.json kept whole; what only a single machine's folder has is left out.
  Json meta = folders[0].meta;
  for (const char* key : {"shard", "placement", "end", "totals", "resumed", "resumed_placement", "run_ids"})
    meta.erase(key);
  Json manifests = Json::array(), paths = Json::array();
  std::set<std::string> cpus;
  for (const Folder& f : folders) {
    manifests.push_back(f.meta);
    paths.push_back(f.path);
    cpus.insert(f.meta.value("cpu", ""));
  }
  meta["command"] = options.command_line;
  meta["date"] = utc_date();
  meta["planned_runs"] = expected.size();
  meta["run_ids"] = present;
  meta["matrix_run_ids"] = expected;
  if (meta.contains("run_settings")) meta["run_settings"].erase("shard");
  if (hosts.size() > 1) meta["host"] = "several: " + joined_ids(totals.hosts);
  if (cpus.size() > 1) meta["cpu"] = "several: " + joined_ids({cpus.begin(), cpus.end()});
  meta["merge"] = {{"date", meta["date"]},
                   {"folders", paths},
                   {"allow_missing", options.allow_missing},
                   {"missing_run_ids", missing},
                   {"hosts", totals.hosts},
                   {"manifests", manifests}};

  write_csv_atomic((dir / "runs.csv").string(), runs);
  write_csv_atomic((dir / "history.csv").string(), history);
  write_text_atomic((dir / "COLUMNS.md").string(), columns_markdown());
  write_text_atomic((dir / "meta.json").string(), meta.dump(2, ' ', false, Json::error_handler_t::replace) + "\n");
  return totals;
}

}  // namespace tb::suite
