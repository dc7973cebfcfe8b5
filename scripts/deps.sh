#!/usr/bin/env bash
# Installs throwbench's dependencies from Debian 12's packages, idempotently:
# `apt-get update` and `apt-get install` run only when something is missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git  # Ninja: the presets' generator
  libeigen3-dev            # Eigen 3.4 (and its AutoDiff module)
  coinor-libipopt-dev      # Ipopt (with MUMPS)
  libnlopt-dev             # NLopt (SLSQP)
  libsundials-dev          # SUNDIALS / CVODES
  libsuitesparse-dev       # SuiteSparse (CHOLMOD, LDL, UMFPACK, KLU)
  libbenchmark-dev         # Google Benchmark
  libgtest-dev             # GoogleTest
  libmujoco-dev libqhull-dev  # MuJoCo (independent reference in tests); its CMake config needs qhull's headers
  libcli11-dev             # command line
  libtomlplusplus-dev      # robot, scenario and matrix files
  nlohmann-json3-dev       # JSON output
  python3 python3-matplotlib python3-numpy python3-pil  # reports/ (Debian's /usr/bin/python3; PIL: the GIFs)
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "deps: installing ${missing[*]}"
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
