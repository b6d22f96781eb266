#!/bin/bash
# Accuracy by number of views and acquisition kind, 256x192, defaults.
S=${SEMFIELD:-build/apps/semfield/semfield}
mkdir -p ${OUT:-/tmp/acquisitions}; S=$(realpath $S); cd ${OUT:-/tmp/acquisitions}
plans=("2:x:-5,x:5" "3:x:-5,none:0,x:5" "5:x:-10,x:-5,none:0,x:5,x:10" "7:x:-15,x:-10,x:-5,none:0,x:5,x:10,x:15" "37:")
for sp in terrace sic; do
 for kind in se bse; do
  for p in "${plans[@]}"; do
    n=${p%%:*}; v=${p#*:}
    out=$sp-$kind-$n
    flags="--size 256 192 --tiff zeiss"
    [ $kind = se ] && flags="$flags --no-bse"
    if [ -z "$v" ]; then flags="$flags --single-axis-stage"; else flags="$flags --views $v"; fi
    rm -rf $out; $S simulate --specimen $sp $flags -o $out/sim > $out.log 2>&1 || { echo "$out simulate failed"; continue; }
    start=$(date +%s.%N)
    $S run $out/sim/tiff -o $out/run >> $out.log 2>&1 || { echo "$out run failed: $(grep error $out.log | tail -1)"; continue; }
    end=$(date +%s.%N)
    m=$($S eval $out/run/reconstruction --truth $out/sim --align 2>&1 | tail -1)
    echo "$sp $kind $n views: $(echo "$end - $start" | bc) s: $m"
  done
 done
done
