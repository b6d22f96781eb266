#!/usr/bin/env bash
# Full reconstructions of one dataset at several sample budgets (render.target_samples),
# each scored by `semfield eval`; prints one Markdown table row per budget.
#
#   bench/reconstruct/budgets.sh DATASET OUT [BUDGET ...] [-- key=value ...]
#
# Defaults: 262144 65536 16384 (SPEC's budget, ¼ and ¼×¼). Settings after `--` go to every
# run. Wall time and peak memory come from /usr/bin/time; samples/s is the trained samples
# over the training time in loss_history.csv.
set -euo pipefail
[[ $# -ge 2 ]] || { sed -n 2,10p "$0"; exit 2; }
dataset=$1 out=$2
shift 2
budgets=() extra=()
while [[ $# -gt 0 ]]; do
  if [[ $1 == -- ]]; then shift; extra=("$@"); break; fi
  budgets+=("$1"); shift
done
[[ ${#budgets[@]} -gt 0 ]] || budgets=(262144 65536 16384)
semfield=${SEMFIELD:-build/apps/semfield/semfield}
mkdir -p "$out"
echo "| target samples/step | wall (train + extract + maps) | peak RSS | samples/s | Chamfer µm | normal ° (median) | F@0.5 | E_BSE | S_shadow |"
echo "|---|---|---|---|---|---|---|---|---|"
for b in "${budgets[@]}"; do
  run="$out/samples_$b"
  rm -rf "$run"
  /usr/bin/time -v -o "$run.time" "$semfield" reconstruct "$dataset" -o "$run" \
    render.target_samples="$b" "${extra[@]}" > "$run.log" 2>&1
  "$semfield" eval "$run" --truth "$dataset" > "$run.eval" 2>&1
  /usr/bin/python3 - "$run" "$b" <<'PY'
import csv, json, re, sys
run, budget = sys.argv[1], int(sys.argv[2])
t = open(run + ".time").read()
wall = re.search(r"Elapsed \(wall clock\) time.*: (\S+)", t).group(1)
parts = [float(x) for x in wall.split(":")]
seconds = sum(p * 60 ** i for i, p in enumerate(reversed(parts)))
rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024
rows = list(csv.DictReader(open(run + "/loss_history.csv")))
samples = sum(int(r["samples"]) for r in rows)
train = sum(float(r["seconds"]) for r in rows)
m = json.load(open(run + "/metrics.json"))
r = m["reconstruction"]
fmt = lambda v, f: "n/a" if v is None else f.format(v)
print(f"| {budget} | {seconds / 60:.1f} min ({train / 60:.1f} training) | {rss / 1024:.1f} GiB | "
      f"{samples / train / 1e3:.0f} k | {r['chamfer']:.3f} | {r['normal_error_mean_deg']:.1f} "
      f"({r['normal_error_median_deg']:.1f}) | {r['fscore']:.3f} | {fmt(m.get('E_BSE'), '{:.4f}')} | "
      f"{fmt(m.get('S_shadow'), '{:.1f}')} |")
PY
done
