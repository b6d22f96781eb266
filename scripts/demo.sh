#!/usr/bin/env bash
# The main job on the built-in demo specimen: install dependencies, build, simulate a TPL
# terrace print with ground truth (37 views, 256×192 px, 4Q-BSE), reconstruct it with
# NFH-SEM, score it and its coarse input against the truth, and leave the mesh, the figures
# and the HTML report in demo/.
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
# The simulated truth scores the reconstruction and, beside it, the coarse geometry it
# started from (its depth maps fused: semfield baseline tsdf); the report shows both.
"$semfield" baseline tsdf "$out/terrace" -o "$out/coarse_tsdf" --overwrite
"$semfield" eval "$out/coarse_tsdf" --truth "$out/terrace" > "$out/coarse_tsdf/eval.txt"
"$semfield" eval "$out/reconstruction" --truth "$out/terrace" > "$out/reconstruction/eval.txt"
"$semfield" report "$out/reconstruction" --compare "$out/coarse_tsdf"
echo
echo "demo: the report is $out/reconstruction/report/index.html (open it in a browser)"
echo "      accuracy against the simulated truth:"
echo "        NFH-SEM reconstruction: $(cat "$out/reconstruction/eval.txt")"
echo "        coarse geometry (TSDF): $(cat "$out/coarse_tsdf/eval.txt")"
echo "      mesh: $out/reconstruction/mesh.ply (µm: mesh_um.ply, .obj, .stl); figures in report/"
