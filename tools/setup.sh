#!/usr/bin/env bash
# Install what settle needs (Debian 12 packages) and build it into build/.
# Skips apt entirely when every package is already installed, so repeated runs stay fast.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake git pkg-config
  libsundials-dev libeigen3-dev libhdf5-dev libtomlplusplus-dev libcli11-dev libfmt-dev
  libceres-dev libnlopt-cxx-dev liburdfdom-dev liborocos-kdl-dev libopenmpi-dev openmpi-bin
  libgtest-dev libgmock-dev libbenchmark-dev libboost-dev clang libclang-rt-14-dev
  nlohmann-json3-dev pybind11-dev python3-dev
  python3 python3-h5py python3-numpy python3-matplotlib python3-jsonschema
  python3-siconos
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > build.log 2>&1 || { cat build.log; exit 1; }
cmake --build build -j2 >> build.log 2>&1 || { tail -50 build.log; exit 1; }
echo "setup: built build/settle"
