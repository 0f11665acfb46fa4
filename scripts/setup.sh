#!/usr/bin/env bash
# Installs what is missing (Debian 12 packages only) and builds ldem in Release into build/.
# Usage: bash scripts/setup.sh
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(cmake ninja-build g++ pkg-config clang-format
          libeigen3-dev libsuitesparse-dev libhdf5-dev catch2 libcli11-dev libtoml11-dev
          libfmt-dev nlohmann-json3-dev
          python3 python3-numpy python3-matplotlib python3-h5py python3-scipy python3-pil)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "[setup] installing: ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DLDEM_WERROR=ON ${LDEM_CMAKE_ARGS:-} >/dev/null
cmake --build build -j "$(nproc)"
echo "[setup] built build/app/ldem"
