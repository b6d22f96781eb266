#!/usr/bin/env bash
# The report of a tiny reconstruction, opened in chromium by web/viewer_test.cjs:
#   browser_test.sh SEMFIELD WORK_DIR [SCREENSHOT.png]
set -euo pipefail
semfield=$1 work=$2 screenshot=${3:-}
here="$(cd "$(dirname "$0")" && pwd)"
web="$here/../../web"
chromium="${CHROMIUM:-/usr/bin/chromium}"
[ -x "$chromium" ] || { echo "FAIL: no $chromium (scripts/install-deps.sh installs Debian's chromium)"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
"$semfield" simulate --specimen terrace --size 64 48 --tilt-min -15 --tilt-max 15 --tilt-step 15 \
  --shadow-rays 4 --no-se -o "$work/data" > "$work/simulate.log" 2>&1
"$semfield" reconstruct "$work/data" -o "$work/run" train.steps=60 train.bse_start_step=20 \
  train.shadow_mask_start_step=40 field.log2_table_size=12 render.target_samples=8192 \
  occupancy.resolution=32 extract.resolution=96 output.view_map_stride=2 > "$work/reconstruct.log" 2>&1
grep -q "report: .*index.html" "$work/reconstruct.log" || { echo "FAIL: reconstruct wrote no report"; tail "$work/reconstruct.log"; exit 1; }
CHROMIUM="$chromium" node "$web/viewer_test.cjs" "$work/run/report/index.html" $screenshot
