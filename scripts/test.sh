#!/usr/bin/env bash
# The test command: install dependencies, build, run the whole suite.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" "$@"
cd "${SEMFIELD_BUILD_DIR:-$root/build}"
ctest --output-on-failure -j"$(nproc)"
