#!/usr/bin/python3
"""The cluster test's check (tests/cluster/slurm_cluster_test.sh): a merged folder of N shards against a
single machine's folder of the same matrix. Exits 1 naming every difference.
  compare_runs.py SINGLE MERGED N"""
import csv
import json
import os
import sys

# What no clock changes: the run's statuses, verdicts, iterations and objectives (objective_gap is
# recomputed by the merge over every shard's rows, so it must agree too).
SAME = ["status", "success", "nlp_solved", "plan_consistent", "executable", "plan_check", "iterations",
        "objective", "objective_gap", "n", "m", "nnz_jac", "nnz_hess"]


def rows(folder):
    with open(os.path.join(folder, "runs.csv"), newline="") as f:
        return list(csv.DictReader(f))


def main():
    single, merged, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    errors = []
    a, b = rows(single), rows(merged)
    with open(os.path.join(single, "meta.json")) as f:
        expansion = json.load(f)["matrix_run_ids"]
    with open(os.path.join(merged, "meta.json")) as f:
        meta = json.load(f)
    ids_a = [r["run_id"] for r in a if r["nlp"] == "all"]
    ids_b = [r["run_id"] for r in b if r["nlp"] == "all"]
    if sorted(ids_a) != sorted(expansion):
        errors.append("the single machine's runs are not its expansion")
    if len(ids_b) != len(set(ids_b)):
        errors.append("duplicated run ids in the merged folder: " +
                      ", ".join(sorted({i for i in ids_b if ids_b.count(i) > 1})))
    if set(ids_b) != set(expansion):
        errors.append(f"merged run ids differ from the expansion: missing {sorted(set(expansion) - set(ids_b))}, "
                      f"extra {sorted(set(ids_b) - set(expansion))}")
    key = lambda r: (r["run_id"], r["nlp"])  # noqa: E731
    ka, kb = {key(r): r for r in a}, {key(r): r for r in b}
    if len(kb) != len(b):
        errors.append("duplicated rows in the merged runs.csv")
    if set(ka) != set(kb):
        errors.append(f"rows differ: only single {sorted(set(ka) - set(kb))}, only merged {sorted(set(kb) - set(ka))}")
    for k in sorted(set(ka) & set(kb)):
        for c in SAME:
            if ka[k][c] != kb[k][c]:
                errors.append(f"{k[0]} {k[1]}: {c} single {ka[k][c]!r}, merged {kb[k][c]!r}")
    shards = sorted(m.get("shard", {}).get("index", -1) for m in meta.get("merge", {}).get("manifests", []))
    if shards != list(range(n)):
        errors.append(f"merged meta.json's manifests are of shards {shards}, not 0..{n - 1}")
    if any("SLURM_ARRAY_JOB_ID" not in m.get("placement", {}).get("slurm", {}) for m in meta["merge"]["manifests"]):
        errors.append("a shard's manifest records no Slurm array job")
    with open(os.path.join(merged, "report.md")) as f:
        if f"Merged from {n} shards" not in f.read():
            errors.append("report.md does not show the merged shards")
    for e in errors:
        print("compare_runs:", e, file=sys.stderr)
    if not errors:
        print(f"compare_runs: {len(ids_b)} runs, {len(b)} rows equal to the single machine's (times aside)")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
