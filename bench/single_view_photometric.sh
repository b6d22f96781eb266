#!/bin/bash
# Single-view photometric stereo on simulated views of 512x384 (docs/acquisitions.md): the
# segment layout turned 10° from the SPEC §1 default, which the dataset claims (as import
# does), or other detector settings; then one view from 16-bit Thermo Fisher TIFFs through
# `semfield run`. bench/README.md "Acquisitions" has the numbers.
set -e
S=$(realpath ${SEMFIELD:-build/apps/semfield/semfield})
mkdir -p ${OUT:-/tmp/single_view}; cd ${OUT:-/tmp/single_view}
one() {  # name, simulate options, default azimuths the dataset is told
  local name=$1 options=$2 defaults=$3
  rm -rf $name $name-ps
  $S simulate --size 512 384 --views none:0 $options -o $name > /dev/null 2>&1
  if [ -n "$defaults" ]; then
    sed -i "s/^segment_azimuths_deg:.*/segment_azimuths_deg: $defaults/; s/^segment_azimuths_source:.*/segment_azimuths_source: default/" $name/scene.yaml
  fi
  $S baseline photometric $name -o $name-ps > /dev/null 2>&1
  local az=$(python3 -c "import json;j=json.load(open('$name-ps/baseline.json'));print(['%.2f' % a for a in j['azimuths_deg']], j['azimuths_from'])")
  echo "$name: azimuths $az: $($S eval $name-ps --truth $name 2>&1 | tail -1 | sed 's/.*in view/in view/')"
}
Q4="[-65, 205, 115, 25]"; Q3="[90, 210, 330]"
one indent4Q "--specimen indent --azimuths -55 215 125 35" "$Q4"
one indent3Q "--specimen indent --detector 3Q --azimuths 100 220 340" "$Q3"
one terrace "--specimen terrace --azimuths -55 215 125 35" "$Q4"
one sic "--specimen sic --azimuths -55 215 125 35" "$Q4"
one pollen "--specimen pollen --azimuths -55 215 125 35" "$Q4"
one wd5 "--specimen indent --working-distance 5" ""
one wd12 "--specimen indent --working-distance 12" ""
one radii "--specimen indent --inner-radius 1 --outer-radius 6" ""
one brightness "--specimen indent --bse-brightest 0.5" ""
one noise "--specimen indent --bse-noise 0.01" ""
rm -rf tiff run
$S simulate --specimen indent --size 512 384 --views none:0 --detector 3Q --azimuths 100 220 340 --tiff fei -o tiff > /dev/null 2>&1
start=$(date +%s.%N); $S run tiff/tiff -o run > run.log 2>&1; end=$(date +%s.%N)
echo "TIFF run ($(echo "$end - $start" | bc) s): $($S eval run/reconstruction --truth tiff --align 2>&1 | tail -1 | sed 's/.*in view/in view/')"
