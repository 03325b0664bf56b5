#!/usr/bin/env bash
# Prepares, on this Debian 12 machine, the header-only dependencies that a machine without the
# Debian packages needs for the core-only build (-DHARMODT_CORE_ONLY=ON, README "Building for a GPU
# machine"): fmt 9.1 (used with FMT_HEADER_ONLY), nlohmann_json 3.11 and the GoogleTest 1.12
# sources (built there with add_subdirectory). They come from libfmt-dev, nlohmann-json3-dev and
# googletest (/usr/src/googletest). About 3.3 MB, so they are not committed: the folder is
# build-gpu-deps/ (ignored by git through /build*/), which a run on the GPU machine takes along
# with `carry`.
#   scripts/prepare_gpu_deps.sh [DIR]     # default build-gpu-deps
set -euo pipefail
cd "$(dirname "$0")/.."
DIR=${1:-build-gpu-deps}
for p in /usr/include/fmt/format.h /usr/include/nlohmann/json.hpp /usr/src/googletest/CMakeLists.txt; do
  [[ -e $p ]] || { echo "missing $p (scripts/install-deps.sh installs it)" >&2; exit 1; }
done
rm -rf "$DIR"
mkdir -p "$DIR/include" "$DIR/googletest"
cp -a /usr/include/fmt /usr/include/nlohmann "$DIR/include/"
# GoogleTest and GoogleMock without their own tests, samples and docs.
cp -a /usr/src/googletest/CMakeLists.txt "$DIR/googletest/"
for part in googletest googlemock; do
  mkdir -p "$DIR/googletest/$part"
  for e in CMakeLists.txt cmake include src; do
    [[ -e /usr/src/googletest/$part/$e ]] && cp -a "/usr/src/googletest/$part/$e" "$DIR/googletest/$part/"
  done
done
{
  echo "fmt $(dpkg-query -W -f='${Version}' libfmt-dev 2>/dev/null || echo '?')"
  echo "nlohmann-json3-dev $(dpkg-query -W -f='${Version}' nlohmann-json3-dev 2>/dev/null || echo '?')"
  echo "googletest $(dpkg-query -W -f='${Version}' googletest 2>/dev/null || echo '?')"
} >"$DIR/VERSIONS"
echo "prepared $DIR ($(du -sh "$DIR" | cut -f1)): configure with -DHARMODT_CORE_ONLY=ON -DHARMODT_FETCH_DIR=$PWD/$DIR"
