#!/bin/bash
# Tilts estimated from the images (import --tilt estimate) against the simulator's, on PNG
# exports of SE-only series whose views.csv lost its tilt column; then `run` on them against
# `run` on the same files with their tilts (RUN=1; ONLY="pollen-7x3 sic-7x3" picks cases). 512x384.
S=${SEMFIELD:-build/apps/semfield/semfield}
mkdir -p ${OUT:-/tmp/tilt_estimation}; S=$(realpath $S); cd ${OUT:-/tmp/tilt_estimation}
plans=("7x3:x:-9,x:-6,x:-3,none:0,x:3,x:6,x:9" "5x5:x:-10,x:-5,none:0,x:5,x:10" "9x2.5:x:-10,x:-7.5,x:-5,x:-2.5,none:0,x:2.5,x:5,x:7.5,x:10")
for sp in ${SPECIMENS:-pollen sic terrace woodpile}; do
  for p in "${plans[@]}"; do
    n=${p%%:*}; v=${p#*:}
    out=$sp-$n
    [ -n "$ONLY" ] && [[ " $ONLY " != *" $out "* ]] && continue
    rm -rf $out; mkdir -p $out
    $S simulate --specimen $sp --size 512 384 --no-bse --export png --views $v -o $out/sim > $out.log 2>&1 || { echo "$out simulate failed"; continue; }
    cp -r $out/sim/export $out/known
    mkdir -p $out/unknown
    cp $out/sim/export/*.png $out/unknown/
    cut -d, -f1,3- $out/sim/export/views.csv > $out/unknown/views.csv
    start=$(date +%s.%N)
    $S import $out/unknown --tilt estimate -o $out/imported >> $out.log 2>&1 || { echo "$out import failed: $(grep -i error $out.log | tail -1)"; continue; }
    end=$(date +%s.%N)
    est=$(/usr/bin/python3 - $out <<'PY'
import json, sys, csv
out = sys.argv[1]
r = json.load(open(f"{out}/imported/import_report.json"))
truth = {row["file"]: float(row["tilt_deg"]) for row in csv.DictReader(open(f"{out}/sim/export/views.csv"))}
t = [truth[f["file"]] for f in r["files"]]; e = [f["tilt_deg"] for f in r["files"]]
mt = sum(t) / len(t)
err = [abs(a - (b - mt)) for a, b in zip(e, t)]
te = r["tilt_estimate"]
print(f"tilt error max {max(err):.3f}° mean {sum(err)/len(err):.3f}° ({te['tracks']} tracks, {te['rms_px']:.2f} px, axis {te['axis_spread_px']:.2f} px)")
PY
)
    echo "$out: import $(echo "$end - $start" | bc) s: $est"
    if [ -n "$RUN" ]; then
      for k in known unknown; do
        a=""; [ $k = unknown ] && a="--tilt estimate"
        $S run $out/$k $a -o $out/run-$k >> $out.log 2>&1 || { echo "$out run $k failed"; continue; }
        echo "  run $k: $($S eval $out/run-$k/reconstruction --truth $out/sim --align 2>&1 | tail -1)"
      done
    fi
  done
done
