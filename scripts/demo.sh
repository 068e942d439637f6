#!/bin/sh
# make demo: renders a studio take, runs one hullcast-node per camera in
# replay mode and a hullcast-fuse on loopback, and reports what came out.
# Environment: BIN (build/bin), OUT (build/demo), both of the repository
# when unset; CAMS (8), FRAMES (30), SIZE (640x480), FPS (5), GRID (128),
# SYNC_MS (3000). Exits 1, with the end of the failing program's log, when
# a program fails; 130/143 on SIGINT/SIGTERM, stopping what it started.
set -eu
here=$(cd "$(dirname "$0")/.." && pwd)
BIN=${BIN:-$here/build/bin}
OUT=${OUT:-$here/build/demo}
CAMS=${CAMS:-8}
FRAMES=${FRAMES:-30}
SIZE=${SIZE:-640x480}
FPS=${FPS:-5}
# Replaying nodes start a second or so apart (each builds its kernels), so
# the host waits longer than a hardware-triggered rig would.
SYNC_MS=${SYNC_MS:-3000}
GRID=${GRID:-128}
PORT=${PORT:-$((20000 + $$ % 20000))}

fuse=""
nodes=""
cleanup() {
  # shellcheck disable=SC2086
  [ -n "$nodes" ] && kill $nodes 2>/dev/null || true
  [ -n "$fuse" ] && kill "$fuse" 2>/dev/null || true
  wait 2>/dev/null || true
  nodes=""
  fuse=""
}
trap cleanup EXIT
trap 'cleanup; exit 130' INT
trap 'cleanup; exit 143' TERM

# Says what failed and shows the end of its log.
failed=0
failure() {
  echo "demo: $1 (see $2):" >&2
  tail -n 15 "$2" >&2 2>/dev/null || true
  failed=1
}

case $OUT in
"" | / | .) echo "demo: refusing OUT='$OUT'" >&2; exit 2 ;;
esac
rm -rf "$OUT"
mkdir -p "$OUT"
echo "demo: rendering a studio take: $CAMS cameras, $FRAMES frames, $SIZE"
if ! "$BIN/hullcast-synth" studio --cameras "$CAMS" --frames "$FRAMES" \
  --size "$SIZE" --seed 1 --out "$OUT/take" 2>"$OUT/synth.log"; then
  failure "hullcast-synth failed" "$OUT/synth.log"
  exit 1
fi

echo "demo: fusion host on tcp://127.0.0.1:$PORT, $CAMS nodes replaying at $FPS fps"
"$BIN/hullcast-fuse" --bind "tcp://127.0.0.1:$PORT" --cameras "$CAMS" \
  --min-cameras $((CAMS > 2 ? CAMS - 2 : 1)) --sync-timeout "$SYNC_MS" \
  --rig "$OUT/take/rig.yml" \
  --out "$OUT/mesh" --grid "$GRID" --dump-masks "$OUT/masks" \
  --preview "$OUT/preview.png" \
  --report "$OUT/report.json" >"$OUT/frames.jsonl" 2>"$OUT/fuse.log" &
fuse=$!
sleep 0.5
if ! kill -0 "$fuse" 2>/dev/null; then
  wait "$fuse" || true
  fuse=""
  failure "the fusion host did not start" "$OUT/fuse.log"
  exit 1
fi
i=0
while [ "$i" -lt "$CAMS" ]; do
  "$BIN/hullcast-node" --camera "$i" --source "synth:$OUT/take" \
    --connect "tcp://127.0.0.1:$PORT" --fps "$FPS" --trigger counter \
    >"$OUT/node$i.log" 2>&1 &
  nodes="$nodes $!"
  i=$((i + 1))
done
i=0
for p in $nodes; do
  wait "$p" || failure "node $i exited with an error" "$OUT/node$i.log"
  i=$((i + 1))
done
nodes=""
sleep 1
kill -INT "$fuse" 2>/dev/null || true
wait "$fuse" || failure "the fusion host exited with an error" "$OUT/fuse.log"
fuse=""
if [ "$failed" -ne 0 ] || [ ! -f "$OUT/report.json" ]; then
  [ -f "$OUT/report.json" ] || failure "no report written" "$OUT/fuse.log"
  echo "demo: FAILED" >&2
  exit 1
fi

# The report is JSON; pick numbers with sed so the demo needs no interpreter.
field() { sed -n "s/.*\"$1\": *\([0-9.]*\).*/\1/p" "$2" | head -n 1; }
seen=$(field seen "$OUT/report.json")
complete=$(field complete "$OUT/report.json")
partial=$(field partial "$OUT/report.json")
dropped=$(field dropped "$OUT/report.json")
meshes=$(field meshes "$OUT/mesh/recon.json")
latency=$(field mean_latency_ms "$OUT/mesh/recon.json")
hull_ms=$(field mean_hull_ms "$OUT/mesh/recon.json")
bytes=$(sed -n 's/.*bytes=\([0-9.]*\).*/\1/p' "$OUT/report.json" |
  awk '{s += $1; n++} END {if (n) printf "%.0f", s / n; else print "?"}')

# Hull accuracy: hull of the transmitted masks against the take's true
# occupancy, every 5th frame.
acc=""
f=0
while [ "$f" -lt "$FRAMES" ]; do
  seq=$(printf %06d "$f")
  if [ -f "$OUT/masks/cam00/$seq.png" ]; then
    line=$("$BIN/hullcast-hullcheck" --rig "$OUT/take/rig.yml" \
      --masks "$OUT/masks/cam%02d/$seq.png" --occ "$OUT/take/truth/$seq.occ" \
      --grid "$GRID" 2>/dev/null | tail -n 1)
    acc="$acc $(echo "$line" | sed -n 's/.*"occupancy_iou":\([0-9.]*\).*/\1/p')"
  fi
  f=$((f + 5))
done
acc_mean=$(echo "$acc" | awk '{for (i = 1; i <= NF; i++) s += $i} END {if (NF) printf "%.3f", s / NF; else print "?"}')
acc_min=$(echo "$acc" | awk '{m = 2; for (i = 1; i <= NF; i++) if ($i < m) m = $i} END {if (NF) printf "%.3f", m; else print "?"}')

# Segmentation: transmitted silhouettes against the take's true masks.
seg=""
i=0
while [ "$i" -lt "$CAMS" ]; do
  cam=$(printf cam%02d "$i")
  line=$("$BIN/hullcast-eval" --map '%06d.png:gt%06d.png' "$OUT/masks/$cam" \
    "$OUT/take/$cam" 2>/dev/null | grep '^per frame' || true)
  seg="$seg $(echo "$line" | sed -n 's/.*IoU mean \([0-9.]*\).*/\1/p')"
  i=$((i + 1))
done
seg_mean=$(echo "$seg" | awk '{for (i = 1; i <= NF; i++) s += $i} END {if (NF) printf "%.3f", s / NF; else print "?"}')

cat <<SUMMARY

demo: done
  meshes         $OUT/mesh/frame_NNNNNN.ply ($meshes written; per-frame log $OUT/frames.jsonl)
  preview        $OUT/preview.png (the last frame's mesh)
  frames         $seen seen: $complete complete, $partial partial, $dropped dropped (reasons in $OUT/report.json)
  silhouettes    $bytes bytes mean per mask ($SIZE)
  latency        $latency ms mean from capture to mesh on disk (hull $hull_ms ms)
  segmentation   silhouette IoU against the true masks: mean $seg_mean over $CAMS cameras
  hull accuracy  occupancy IoU against the take's truth: mean $acc_mean, min $acc_min (every 5th frame, grid $GRID)
SUMMARY
