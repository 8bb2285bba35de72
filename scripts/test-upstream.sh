#!/usr/bin/env bash
# The library's tests against upstream Catch2 v3 and nanoflann 1.5 or later, installed under
# PREFIX (for example with `cmake --install` from their repositories), where Debian 12 has
# Catch2 v2 and nanoflann 1.4: with g++ at -Og and at -O3 -march=native, and with clang++ as
# C++20. Refuses to run, rather than pass, when CMake finds Debian's packages instead.
#
#   scripts/test-upstream.sh PREFIX
set -euo pipefail
if [[ $# -ne 1 || ! -d "$1" ]]; then
  echo "usage: scripts/test-upstream.sh PREFIX (where Catch2 v3 and nanoflann are installed)" >&2
  exit 2
fi
prefix=$(cd "$1" && pwd)
cd "$(dirname "$0")/.."
jobs=$(nproc)
for build in "g++ 17 Debug -Og" "g++ 17 Release -march=native" "clang++ 20 Release -march=native"; do
  read -r compiler standard type flags <<<"$build"
  dir="build/upstream-$compiler-$type"
  echo "== $compiler C++$standard $type $flags" >&2
  cmake -S . -B "$dir" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CXX_COMPILER="$compiler" \
    -DCMAKE_CXX_STANDARD="$standard" -DCMAKE_BUILD_TYPE="$type" -DCMAKE_CXX_FLAGS="$flags" \
    -DCMAKE_CXX_FLAGS_DEBUG="-g" -DRLPG_BUILD_EXAMPLES=OFF >/dev/null
  grep -q "^Catch2_DIR:PATH=$prefix/" "$dir/CMakeCache.txt" ||
    { echo "Catch2 was not found under $prefix" >&2; exit 1; }
  grep -q "^nanoflann_DIR:PATH=$prefix/" "$dir/CMakeCache.txt" ||
    { echo "nanoflann was not found under $prefix" >&2; exit 1; }
  cmake --build "$dir" -j "$jobs" --target rlpg-tests
  "$dir/tests/rlpg-tests"
done
echo "all upstream builds passed" >&2
