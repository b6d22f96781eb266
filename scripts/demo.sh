#!/usr/bin/env bash
# The main job on the built-in demo specimen: install dependencies, build, simulate a
# TPL terrace print with ground truth, and validate/describe the dataset. (Until
# `semfield reconstruct` exists this is where the demo stops; see README.md.)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$root/demo}"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"
semfield="${SEMFIELD_BUILD_DIR:-$root/build}/apps/semfield/semfield"
"$semfield" simulate --specimen terrace --width 256 --height 192 -o "$out/terrace"
"$semfield" info "$out/terrace"
echo "demo: dataset in $out/terrace (BSE segments in Q1..Q4/, SE/, ground truth in truth/)"
