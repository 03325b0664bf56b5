#!/usr/bin/env bash
# Installs every build, test and runtime dependency of harmodt from Debian 12 packages.
# Idempotent: skips apt entirely when all packages are already present.
set -euo pipefail
PKGS=(
  build-essential cmake ninja-build pkg-config clang-format
  libtorch-dev libopenblas0-openmp libblas-dev libgloo-dev
  libmujoco-dev libqhull-dev libegl-dev libegl-mesa0 libgl-dev libopengl-dev
  libhdf5-dev zlib1g-dev
  libcli11-dev nlohmann-json3-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libpng-dev gnuplot-nox ffmpeg
  python3-h5py python3-numpy python3-dev pybind11-dev python3-pybind11 python3-pytest
  python3-cloudpickle python3-typing-extensions
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
