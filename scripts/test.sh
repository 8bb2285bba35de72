#!/usr/bin/env bash
# The whole test suite, as CI runs it: a C++17 g++ build (with the consumer projects and the
# renderer's tests), the library's tests again as users build them (g++ -O3 -march=native,
# where an optimiser's wrong code or the code's own undefined behaviour shows), a C++20 clang
# build (the library's and the minimal example's tests; the renderer is built, its Debug tests
# ran in the first), then ASan+UBSan and TSan builds (the five longest statistical renders
# left to the first stage: docs/robustness.md), the fuzzers for a fixed number of inputs,
# every public header alone with both compilers and standards, every function within 80 lines,
# and the formatting check.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
jobs=$(nproc)
for preset in dev optimized cxx20 asan tsan fuzz; do
  echo "== $preset" >&2
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" -j "$jobs"
  ctest --preset "$preset"
done
echo "== headers" >&2
scripts/check-headers.sh
echo "== function lengths" >&2
scripts/check-function-length.py
echo "== clang-format" >&2
git ls-files '*.hpp' '*.cpp' | xargs clang-format --dry-run -Werror
echo "all test builds passed" >&2
