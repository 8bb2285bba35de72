#!/usr/bin/env bash
# Every public header compiles on its own, warning-free (conversions and signedness included),
# as C++17 and C++20 with g++ and clang++.
set -euo pipefail
cd "$(dirname "$0")/.."
flags="-fsyntax-only -Wall -Wextra -Wpedantic -Werror -Wshadow -Wconversion -Wsign-conversion"
for header in include/rlpg/*.hpp include/rlpg/detail/*.hpp; do
  for compiler in g++ clang++; do
    for standard in 17 20; do
      echo "$compiler -std=c++$standard ${header#include/}"
    done
  done
done | xargs -P "$(nproc)" -L 1 bash -c '
  echo "#include <$2>" | $0 $1 '"$flags"' -Iinclude -x c++ - ||
  { echo "failed: $0 $1 $2" >&2; exit 255; }'
echo "headers: $(ls include/rlpg/*.hpp include/rlpg/detail/*.hpp | wc -l) headers x 2 compilers x 2 standards compile cleanly"
