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
"$bin/hullcast-seg" --quiet --estimate-plate --green agf --shadow none \
  ${LKB_OPTS:---keep-largest 1 --agf-t 0.3 --open 2 --bg-min 0.15} --out "$out/lkB" "$data/tsinghua-lkB/images"
"$bin/hullcast-eval" --map 'lkB_%05d.png:lkB_000%d_segmented.png' --offset -1 \
  --range 1-20 ${EVAL_OPTS:-} "$out/lkB" "$data/tsinghua-lkB/lkB_segmented" | tee "$out/lkB.txt"

for model in ${MODELS:-none rgb hsv c1c2c3 nrgb}; do
  echo "== cdnet-highway: median plate of 60 frames, shadow model $model"
  "$bin/hullcast-seg" --quiet --plate-from-frames 60 --green none --shadow "$model" \
    ${HW_OPTS:---min-area 15 --hole-area 3000 --bg-k 2 --close 3 --spread-k 4 --shadow-dark 8 --ratio-lo 0.1 --ratio-hi 0.3 --beta1 0.1 --beta2 0.35 --tau-cand 0.35} --out "$out/highway-$model" "$data/cdnet-highway/input"
  "$bin/hullcast-eval" --map 'in%06d.png:gt%06d.png' --range 470-1100 ${EVAL_OPTS:-} \
    "$out/highway-$model" "$data/cdnet-highway/groundtruth" | tee "$out/highway-$model.txt"
done
