#!/usr/bin/env bash
# Renders a results folder of `throwbench suite` (runs.csv, history.csv, meta.json, runs/*/) into
# DIR/report.md with PNG figures in DIR/figures/ and CSV exports (performance profile, backend summary).
# Uses Debian's python (/usr/bin/python3 with python3-matplotlib and python3-numpy).
#   reports/render.sh DIR [--shift SECONDS]
set -euo pipefail
if [ $# -lt 1 ] || [ "$1" = "-h" ] || [ "$1" = "--help" ]; then
  echo "usage: reports/render.sh DIR [--shift SECONDS]   (DIR: a folder written by throwbench suite)" >&2
  exit 2
fi
PY=/usr/bin/python3
if ! "$PY" -c "import matplotlib, numpy" 2>/dev/null; then
  echo "render.sh: $PY lacks matplotlib/numpy (install python3-matplotlib python3-numpy: scripts/deps.sh)" >&2
  exit 2
fi
export MPLBACKEND=Agg
exec "$PY" "$(dirname "$0")/render.py" "$@"
