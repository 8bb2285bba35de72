#!/usr/bin/env bash
# Installs the Debian packages rlpg's build, tests, examples and benchmarks use, if any is
# missing. Needs root (or sudo) the first time; a no-op once they are there.
set -euo pipefail
packages=(cmake g++ clang libclang-rt-14-dev clang-format libglm-dev libnanoflann-dev catch2
          libbenchmark-dev libtinyexr-dev libstb-dev libtinyxml2-dev libtinyobjloader-dev zlib1g-dev
          python3 python3-matplotlib python3-pil)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "installing: ${missing[*]}" >&2
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
