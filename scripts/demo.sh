#!/usr/bin/env bash
# The main job on the built-in demo specimen: install dependencies, build, simulate a TPL
# terrace print with ground truth (37 views, 256×192 px, 4Q-BSE), reconstruct it with
# NFH-SEM, and leave the mesh and pictures in demo/.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$root/demo}"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"
semfield="${SEMFIELD_BUILD_DIR:-$root/build}/apps/semfield/semfield"
"$semfield" simulate --specimen terrace --size 256 192 -o "$out/terrace"
"$semfield" info "$out/terrace"
# The defaults: 3000 steps of SPEC §5–§7, 65536 samples per step (docs/reconstruction.md).
# --overwrite: a second demo run replaces the first one's reconstruction.
"$semfield" reconstruct "$out/terrace" -o "$out/reconstruction" --overwrite
echo "demo: mesh in $out/reconstruction/mesh.ply (µm: mesh_um.ply), per-view maps in"
echo "      $out/reconstruction/views/, learned detector model in bse_parameters.json"
