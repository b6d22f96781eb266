#!/usr/bin/env bash
# bench/accuracy/terrace_layers.sh DIR: the full-size terrace (37 views of 1024×768 px) with the
# default settings, scored against its truth, its TSDF beside it, and its 0.5 µm layers read
# along a profile from the top outwards (bench/README.md "Accuracy", docs/outputs.md).
# A long run (its timings: bench/README.md "Accuracy"). SEMFIELD names the binary.
set -euo pipefail
[[ $# -eq 1 ]] || { sed -n 2,5p "$0"; exit 2; }
dir=$1
semfield=${SEMFIELD:-build/apps/semfield/semfield}
mkdir -p "$dir"
[[ -f $dir/data/scene.yaml ]] || "$semfield" simulate --specimen terrace -o "$dir/data"
"$semfield" reconstruct "$dir/data" -o "$dir/nfh" --overwrite output.view_map_stride=0
"$semfield" eval "$dir/nfh" --truth "$dir/data"
"$semfield" baseline tsdf "$dir/data" -o "$dir/tsdf" --overwrite
"$semfield" eval "$dir/tsdf" --truth "$dir/data"
"$semfield" profile "$dir/nfh" --from 0 0 --to 0 25 --truth "$dir/data"
