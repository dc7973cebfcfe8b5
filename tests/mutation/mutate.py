#!/usr/bin/python3
"""Mutation check: how many small deliberate bugs the default (non-heavy) tests catch.

Copies the working tree (tracked and untracked, not ignored, files) to a scratch folder, builds it at -O1
without the heavy tests, checks that the unmutated tree passes `ctest -LE heavy`, then applies each mutant of
tests/mutation/mutants.toml alone (one exact text replacement), rebuilds and runs the tests again. A mutant is
`killed` when a test fails, `survived` when all pass. Prints one line per mutant as it finishes and a table at
the end; writes mutation.csv into the scratch folder. Run on demand, not by CI (about a minute per mutant with
ccache, several without). Exit status: 0 all killed, 1 some survived, 2 error (a mutant that does not apply or
does not build, or an unmutated tree that fails).

usage: tests/mutation/mutate.py [--mutants FILE] [--only NAME]... [--work DIR] [--jobs N] [--all-tests]
"""
import argparse
import csv
import os
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BUILD_TIMEOUT_S = 3600
TEST_TIMEOUT_S = 1800


def die(msg):
    print(f"mutate.py: {msg}", file=sys.stderr)
    sys.exit(2)


def load_mutants(path, only):
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        die(f"{path}: {e}")
    mutants = data.get("mutant", [])
    for i, m in enumerate(mutants):
        for key in ("name", "file", "from", "to"):
            if not isinstance(m.get(key), str):
                die(f"{path}: mutant[{i}].{key}: missing or not a string")
    if only:
        unknown = sorted(set(only) - {m["name"] for m in mutants})
        if unknown:
            die(f"--only: no mutant named {', '.join(unknown)} in {path}")
        mutants = [m for m in mutants if m["name"] in only]
    return mutants


def copy_tree(dest):
    files = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-co", "--exclude-standard", "-z"],
                           check=True, capture_output=True).stdout.decode().split("\0")
    for f in filter(None, files):
        src = ROOT / f
        if not src.is_file():
            continue  # deleted in the working tree
        (dest / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(src, dest / f, follow_symlinks=False)


def run(cmd, log, timeout):
    """Runs cmd with output to log; returns (ok, seconds)."""
    t0 = time.monotonic()
    with open(log, "w") as out:
        try:
            ok = subprocess.run(cmd, stdout=out, stderr=subprocess.STDOUT, timeout=timeout).returncode == 0
        except subprocess.TimeoutExpired:
            out.write(f"\nmutate.py: timed out after {timeout} s\n")
            ok = False
    return ok, time.monotonic() - t0


def failed_tests(build):
    f = build / "Testing" / "Temporary" / "LastTestsFailed.log"
    if not f.exists():
        return []
    return [line.split(":", 1)[1].strip() for line in f.read_text().splitlines() if ":" in line]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mutants", type=Path, default=ROOT / "tests" / "mutation" / "mutants.toml")
    ap.add_argument("--only", action="append", default=[], help="run only the mutant of this name (repeatable)")
    ap.add_argument("--work", type=Path, help="scratch folder (default: a new one under $TMPDIR)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--all-tests", action="store_true",
                    help="run every test on each mutant (default: stop at the first failure)")
    args = ap.parse_args()
    mutants = load_mutants(args.mutants, args.only)
    if not mutants:
        die(f"{args.mutants}: no mutants")

    import tempfile
    work = args.work or Path(tempfile.mkdtemp(prefix=f"throwbench-mutation-{os.getpid()}-"))
    src, build = work / "src", work / "build"
    if src.exists():
        shutil.rmtree(src)
    src.mkdir(parents=True)
    copy_tree(src)
    for m in mutants:
        n = (src / m["file"]).read_text().count(m["from"]) if (src / m["file"]).exists() else 0
        if n != 1:
            die(f"{args.mutants}: mutant '{m['name']}': `from` occurs {n} times in {m['file']} (must be once)")

    # -O1 and unity builds: most mutants are in headers that every test includes, so each one rebuilds most of
    # the tree; compiling fast matters more than running fast here.
    cfg = ["cmake", "-S", str(src), "-B", str(build), "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
           "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNDEBUG", "-DTHROWBENCH_HEAVY_TESTS=OFF", "-DTHROWBENCH_UNITY_BUILD=ON"]
    if shutil.which("ccache"):
        cfg.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
    bld = ["cmake", "--build", str(build), "-j", str(args.jobs), "--target", "tests_light", "throwbench"]
    tst = ["ctest", "--test-dir", str(build), "-LE", "heavy", "-j", str(args.jobs), "--timeout", "600"]
    if not args.all_tests:
        tst.append("--stop-on-failure")
    logs = work / "logs"
    logs.mkdir(exist_ok=True)
    print(f"mutate.py: {len(mutants)} mutants, scratch folder {work}", flush=True)
    if not run(cfg, logs / "configure.log", BUILD_TIMEOUT_S)[0]:
        die(f"configure failed, see {logs / 'configure.log'}")
    ok, tb = run(bld, logs / "build-base.log", BUILD_TIMEOUT_S)
    if not ok:
        die(f"the unmutated tree does not build, see {logs / 'build-base.log'}")
    ok, tt = run(tst, logs / "test-base.log", TEST_TIMEOUT_S)
    if not ok:
        die(f"the unmutated tree fails its tests ({', '.join(failed_tests(build)[:3])}), see {logs / 'test-base.log'}")
    print(f"mutate.py: unmutated tree builds in {tb:.0f} s and passes in {tt:.0f} s", flush=True)

    rows, t_start, error = [], time.monotonic(), False
    for i, m in enumerate(mutants, 1):
        path = src / m["file"]
        original = path.read_text()
        path.write_text(original.replace(m["from"], m["to"], 1))
        slug = "".join(c if c.isalnum() else "-" for c in m["name"])
        built, b_s = run(bld, logs / f"build-{slug}.log", BUILD_TIMEOUT_S)
        if built:
            passed, t_s = run(tst, logs / f"test-{slug}.log", TEST_TIMEOUT_S)
            killers = failed_tests(build) if not passed else []
            status = "killed" if not passed else "survived"
        else:
            t_s, killers, status, error = 0.0, [], "does not build", True
        path.write_text(original)
        rows.append({"mutant": m["name"], "file": m["file"], "status": status, "killed_by": " ".join(killers),
                     "build_s": f"{b_s:.0f}", "test_s": f"{t_s:.0f}"})
        elapsed = time.monotonic() - t_start
        eta = elapsed / i * (len(mutants) - i)
        first = f" by {killers[0]}" + (f" (+{len(killers) - 1})" if len(killers) > 1 else "") if killers else ""
        print(f"[{i}/{len(mutants)}] {m['name']}: {status}{first}   elapsed {elapsed:.0f} s, ETA {eta:.0f} s",
              flush=True)

    with open(work / "mutation.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    killed = sum(r["status"] == "killed" for r in rows)
    print(f"\n| mutant | file | status | first test that fails |\n|---|---|---|---|")
    for r in rows:
        print(f"| {r['mutant']} | `{r['file']}` | {r['status']} | {r['killed_by'].split(' ')[0]} |")
    print(f"\nmutate.py: {killed} of {len(rows)} killed; table in {work / 'mutation.csv'}")
    if error:
        return 2
    return 0 if killed == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
