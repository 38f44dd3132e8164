#!/usr/bin/env bash
# Installs the Debian packages boostdesign needs (only the missing ones), then configures and
# builds it. Usage: scripts/setup.sh [build-dir]   (default: build). Idempotent.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${1:-"$here/build"}

packages=(
  build-essential cmake pkg-config
  libeigen3-dev coinor-libipopt-dev libnlopt-dev libnlopt-cxx-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libbenchmark-dev
  gcc-arm-none-eabi libnewlib-arm-none-eabi cppcheck
  python3 python3-matplotlib parallel ngspice
  clang libclang-rt-14-dev libfuzzer-14-dev
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo_cmd apt-get update -qq
  $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DBOOSTDESIGN_WERROR=ON
cmake --build "$build_dir" -j"$(nproc)"
