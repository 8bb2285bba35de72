#!/usr/bin/env bash
# The main job: build the example renderer (Release, -O3 -march=native) and render the built-in
# door scene with light sampling alone and with rlpg guiding, for the same time each, against
# the committed reference; prints speed and error and writes the images to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
cmake --preset release >/dev/null
cmake --build --preset release --target rlpg-render -j "$(nproc)"
exec build/release/examples/rlpg-render --scene door --compare nee,nee-guided \
  --time "${RLPG_DEMO_SECONDS:-20}" --reference examples/references/door.exr --out out/door "$@"
