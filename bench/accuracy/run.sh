#!/usr/bin/env bash
# bench/accuracy/run.sh DATASET OUT [key=value ...]: one reconstruction as bench/README.md
# "Accuracy" measures it (render.target_samples=16384, no view maps, any settings after the
# two folders), scored by `semfield eval` against DATASET's truth; prints the summary and the
# wall time. SEMFIELD names the binary (default build/apps/semfield/semfield).
#
# The datasets of that section: semfield simulate --specimen S -o DIR --size 256 192, and
# their shadow-free copies: /usr/bin/python3 bench/accuracy/remove_shadows.py DIR DIR_ns.
set -euo pipefail
[[ $# -ge 2 ]] || { sed -n 2,8p "$0"; exit 2; }
data=$1 out=$2
shift 2
semfield=${SEMFIELD:-build/apps/semfield/semfield}
start=$(date +%s)
"$semfield" reconstruct "$data" -o "$out" --overwrite render.target_samples=16384 \
  output.view_map_stride=0 "$@" > "$out.log" 2>&1 || { tail -5 "$out.log" >&2; exit 1; }
"$semfield" eval "$out" --truth "$data" > "$out.eval.log" 2>&1
echo "$(basename "$out"): $(grep -o 'Chamfer.*' "$out.eval.log" | tail -1), $(($(date +%s) - start)) s"
