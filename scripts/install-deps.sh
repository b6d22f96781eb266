#!/usr/bin/env bash
# Installs the Debian 12 packages semfield builds against (DEVELOPERS.md lists why each).
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libeigen3-dev libembree-dev libopenvdb-dev libboost-iostreams-dev libopencv-dev
  libtiff-dev libpugixml-dev libceres-dev libssl-dev
  libzip-dev zipcmp zipmerge ziptool  # libzip's CMake config refers to its tools
  libnanoflann-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  gwyddion  # the tests open the height maps with Gwyddion itself
  chromium  # the report page's browser test (headless)
  pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib  # the Python package
  snakemake slurm-wlm munge  # semfield batch's workflow; the test's single-node Slurm cluster
)
# Node.js and npm bundle the report's 3D viewer (three.js, web/package.json); Debian's own
# unless the machine has them already.
command -v npm > /dev/null || packages+=(nodejs npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "install-deps: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# The npm packages of web/ (three.js, esbuild, playwright-core) at the versions of its
# package-lock.json, again whenever the lock file changes.
web="$(cd "$(dirname "$0")/.." && pwd)/web"
if ! cmp -s "$web/package-lock.json" "$web/node_modules/.package-lock.json.installed"; then
  echo "install-deps: npm ci in web/"
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
  cp "$web/package-lock.json" "$web/node_modules/.package-lock.json.installed"
else
  echo "install-deps: web/node_modules up to date"
fi
