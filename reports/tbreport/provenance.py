"""Where the runs ran: the header's notes on parallel runs (suite --jobs), pinning (--pin), merged shards
(throwbench merge: one line per shard, nodes that differ, runs missing under --allow-missing)."""


def _cpus(placement):
    pins = [str(c.get("cpu")) for c in placement.get("pinned_cpus", [])]
    governors = sorted({c.get("governor") for c in placement.get("pinned_cpus", []) if c.get("governor")})
    text = ("pinned to CPU " + ",".join(pins)) if pins else "not pinned"
    if governors:
        text += " (governor " + ", ".join(governors) + ")"
    return text


def notes(meta, all_rows, table):
    """Markdown paragraphs for the report's header; empty for a plain single-machine --jobs 1 folder."""
    out = []
    merge = meta.get("merge")
    manifests = merge.get("manifests", []) if merge else [meta]
    jobs = max([int(m.get("placement", {}).get("jobs", 1)) for m in manifests] + [1])
    if jobs > 1:
        out.append(f"**Runs ran {jobs} at once** (`suite --jobs {jobs}`), each pinned to its own core: concurrent "
                   "runs share the memory bandwidth and the caches, so their times are not those of a machine "
                   "running one run at a time. Keep `--jobs 1` (the default) for timing studies.\n")
    elif not merge and meta.get("placement", {}).get("pinned_cpus"):
        out.append(f"Runs {_cpus(meta['placement'])} (`--pin`).\n")
    if merge:
        rows = []
        for m in manifests:
            p = m.get("placement", {})
            sh = m.get("shard", {})
            slurm = p.get("slurm", {})
            job = slurm.get("SLURM_ARRAY_JOB_ID", slurm.get("SLURM_JOB_ID", "—"))
            rows.append([f"{sh.get('index', 0)}/{sh.get('count', 1)}", p.get("host", m.get("host", "—")),
                         m.get("cpu", "—"), _cpus(p), job, m.get("date", "—"), m.get("end", "not finished"),
                         len(m.get("run_ids", [])), len(m.get("resumed", []))])
        out.append(f"**Merged from {len(manifests)} shards** (`throwbench merge`; each shard's own `meta.json` is "
                   "kept under `merge.manifests`; `objective_gap`, the best known objectives and every count "
                   "across runs are computed over the merged rows):\n")
        out.append(table(["shard", "host", "CPU", "pinning", "Slurm job", "start", "end", "runs", "resumed"], rows))
        hosts = sorted({r.raw.get("host", "") for r in all_rows if r.raw.get("host")})
        cpus = sorted({m.get("cpu", "") for m in manifests})
        if len(hosts) > 1 or len(cpus) > 1:
            out.append(f"**The runs ran on {len(hosts)} hosts ({', '.join(hosts)}) with CPUs {', '.join(cpus)}**: "
                       "times of different nodes are not comparable; `runs.csv`'s `host` says where each run ran "
                       "(compare within a node class, or run the timed matrix on one).\n")
        missing = merge.get("missing_run_ids", [])
        if missing:
            out.append(f"**{len(missing)} runs of the matrix are missing** (merged with `--allow-missing`: a shard "
                       "that did not run or did not finish): " + ", ".join(f"`{m}`" for m in missing) + ".\n")
    return out
