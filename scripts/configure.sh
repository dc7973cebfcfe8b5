#!/usr/bin/env bash
# configure.sh <preset>: cmake --preset <preset>, after removing a build folder that an older checkout
# configured with another generator (the presets use Ninja; CMake refuses to switch a folder's generator).
set -euo pipefail
cd "$(dirname "$0")/.."
preset=$1
dir=build/$preset
cache=$dir/CMakeCache.txt
if [ -f "$cache" ] && ! grep -q '^CMAKE_GENERATOR:INTERNAL=Ninja$' "$cache"; then
  echo "configure: $dir was made with another generator; configuring it afresh"
  rm -rf "$dir"
fi
cmake --preset "$preset" >/dev/null
