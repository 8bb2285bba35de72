#!/usr/bin/env bash
# The speed-vs-error report: builds the renderer (release preset), then renders every scene
# with every strategy against cached references, runs the sweeps and writes docs/results.md
# with its figures in docs/results/. Renders and references are kept in build/report.
#   scripts/report.sh [--sweeps LABELS]
#                                the full report (about an hour on a 2-core machine); LABELS,
#                                comma-separated, runs only those sweeps
#   scripts/report.sh --quick [--render BIN] [--out DIR]
#                                seconds: tiny films, a few scenes, written to DIR
#                                (default build/report-quick); CI runs this as a test
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
quick=() render="" out="" sweeps=()
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=(--quick) ;;
    --render) render=$2; shift ;;
    --out) out=$2; shift ;;
    --sweeps) sweeps=(--sweeps "$2"); shift ;;
    *) echo "report.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
python=/usr/bin/python3
[ -x "$python" ] || python=python3
if [ -z "$render" ]; then
  "$root/scripts/deps.sh"
  cmake --preset release -S "$root" >/dev/null
  cmake --build "$root/build/release" --target rlpg-render -j "$(nproc)"
  render="$root/build/release/examples/rlpg-render"
fi
if [ ${#quick[@]} -gt 0 ]; then
  out=${out:-$root/build/report-quick}
  exec "$python" "$root/scripts/report.py" --quick --render "$render" --out "$out"
fi
out=${out:-$root/docs}
exec "$python" "$root/scripts/report.py" --render "$render" --out "$out" \
  --build "$(dirname "$(dirname "$render")")" --work "$root/build/report" "${sweeps[@]}"
