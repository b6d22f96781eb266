#!/usr/bin/env bash
# NFH-SEM from a microscope's files against NFH-SEM from the simulator's coarse geometry
# (bench/README.md "Coarse geometry"). Per specimen: simulate a ZEISS acquisition, `semfield
# run` its TIFFs (import, coarse geometry, reconstruction: no npz read), `semfield reconstruct`
# the simulated dataset itself; score both, and the TSDF of both datasets' coarse depth, against
# the truth (the run's after `--align`). Prints one Markdown table row per specimen.
#
#   bench/coarse/from_tiffs.sh OUT [SPECIMEN ...] [-- key=value ...]
#
# Defaults: terrace woodpile pollen sic at 512×384 (the evaluation suite's size; SIZE="W H"
# to change), render.target_samples=16384 as the suite. Settings after `--` go to both
# reconstructions. Finished steps are kept: run it again to continue.
set -euo pipefail
[[ $# -ge 1 ]] || { sed -n 2,12p "$0"; exit 2; }
out=$1
shift
specimens=() extra=()
while [[ $# -gt 0 ]]; do
  if [[ $1 == -- ]]; then shift; extra=("$@"); break; fi
  specimens+=("$1"); shift
done
[[ ${#specimens[@]} -gt 0 ]] || specimens=(terrace woodpile pollen sic)
semfield=${SEMFIELD:-build/apps/semfield/semfield}
read -r width height <<< "${SIZE:-512 384}"
settings=(render.target_samples=16384 "${extra[@]}")
mkdir -p "$out"

score() {  # RESULT TRUTH LOG [--align]: the summary line of `semfield eval`
  [[ -s $3 ]] || "$semfield" eval "$1" --truth "$2" "${@:4}" -o "$1.eval" > "$3" 2>&1
  grep '^Chamfer' "$3" | sed -E 's/^Chamfer ([0-9.]+) µm, normal error ([0-9.]+)° \(median ([0-9.]+)°\), F-score ([0-9.]+).*/\1 µm, \2° (\3°), F \4/'
}

echo "| specimen | coarse: simulator | coarse: semfield coarse | NFH-SEM from the simulator's | NFH-SEM from semfield coarse |"
echo "|---|---|---|---|---|"
for specimen in "${specimens[@]}"; do
  case $specimen in
    terrace | woodpile) class=TPL ;;
    pollen) class=pollen ;;
    sic) class=SiC ;;
    *) class=other ;;
  esac
  sim=$out/$specimen/sim run=$out/$specimen/run rec=$out/$specimen/reconstruction
  mkdir -p "$out/$specimen"
  [[ -f $sim/scene.yaml ]] ||
    "$semfield" simulate --specimen "$specimen" --size "$width" "$height" --single-axis-stage \
      --tiff zeiss -o "$sim" > "$out/$specimen/simulate.log" 2>&1
  "$semfield" run "$sim/tiff" -o "$run" --specimen-class "$class" "${settings[@]}" \
    > "$out/$specimen/run.log" 2>&1
  [[ -f $rec/mesh.ply ]] ||
    "$semfield" reconstruct "$sim" -o "$rec" "${settings[@]}" > "$out/$specimen/reconstruct.log" 2>&1
  for dataset in sim run/dataset; do
    tsdf=$out/$specimen/tsdf_${dataset%%/*}
    [[ -f $tsdf/mesh.ply ]] || "$semfield" baseline tsdf "$out/$specimen/$dataset" -o "$tsdf" > /dev/null 2>&1
  done
  echo "| $specimen | $(score "$out/$specimen/tsdf_sim" "$sim" "$out/$specimen/eval_tsdf_sim.log") |" \
       "$(score "$out/$specimen/tsdf_run" "$sim" "$out/$specimen/eval_tsdf_run.log" --align) |" \
       "$(score "$rec" "$sim" "$out/$specimen/eval_reconstruction.log") |" \
       "$(score "$run/reconstruction" "$sim" "$out/$specimen/eval_run.log" --align) |"
done
