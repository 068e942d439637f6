#!/bin/sh
# Runs the studio pipeline on the public data sets and scores it (make eval).
# usage: scripts/eval_real.sh [DATA_DIR] [OUT_DIR]
set -eu
data=${1:-../shared/data}
out=${2:-build/eval}
bin=${BIN:-build/bin}
[ -d "$data/tsinghua-lkB" ] || { echo "eval: no data under $data" >&2; exit 1; }
mkdir -p "$out"

echo "== tsinghua-lkB: estimated clean plate, AGF, no shadow model (green floor)"
# The outline decided again by its alpha (--edge-alpha); no hole filling or
# closing: the gaps between arms and body are real.
"$bin/hullcast-seg" --quiet --estimate-plate --green agf --shadow none \
  ${LKB_OPTS:---keep-largest 1 --agf-t 0.3 --open 2 --bg-min 0.15 --edge-alpha 0.4 --hole-area 0 --close 0} --out "$out/lkB" "$data/tsinghua-lkB/images"
"$bin/hullcast-eval" --map 'lkB_%05d.png:lkB_000%d_segmented.png' --offset -1 \
  --range 1-20 ${EVAL_OPTS:-} "$out/lkB" "$data/tsinghua-lkB/lkB_segmented" | tee "$out/lkB.txt"

# Highway: the plate and its spread from the 469 frames before the scored
# range (CDnet leaves them unscored for learning), the spread at its median.
HW_PLATE=${HW_PLATE:---plate-from-frames 469 --spread-k 4 --spread-q 0.5}
HW_OPTS=${HW_OPTS:---min-area 15 --hole-area 3000 --bg-k 2 --close 3 --shadow-dark 8 --ratio-lo 0.1 --ratio-hi 0.3 --beta1 0.1 --beta2 0.35 --tau-cand 0.35}
# The edge band, 0 px at the top row growing to 16 at the bottom
# (perspective), and a looser hsv model that the band makes usable.
HW_BAND=${HW_BAND:---shadow-reach 16 --shadow-reach-top 0}
HW_LOOSE=${HW_LOOSE:---beta1 0.03 --beta2 0.6 --tau-S 0.4 --tau-H 60}

highway() { # NAME MODEL [options]
  name=$1 model=$2
  shift 2
  echo "== cdnet-highway: $name"
  # shellcheck disable=SC2086
  "$bin/hullcast-seg" --quiet $HW_PLATE --green none --shadow "$model" $HW_OPTS "$@" \
    --out "$out/highway-$name" "$data/cdnet-highway/input"
  "$bin/hullcast-eval" --map 'in%06d.png:gt%06d.png' --range 470-1100 ${EVAL_OPTS:-} \
    "$out/highway-$name" "$data/cdnet-highway/groundtruth" | tee "$out/highway-$name.txt"
}

for model in ${MODELS:-none rgb hsv c1c2c3 nrgb}; do
  highway "$model" "$model"
  # shellcheck disable=SC2086
  [ "$model" = none ] || highway "$model-band" "$model" $HW_BAND
done
# shellcheck disable=SC2086
highway hsv-loose-band hsv $HW_LOOSE $HW_BAND
