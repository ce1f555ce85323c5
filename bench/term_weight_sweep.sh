#!/usr/bin/env bash
# The term-weight sweeps behind docs/energy.md ("Silhouette and RGB on the development clips")
# and docs/tracking.md ("Term weights"): the first 90 frames of swing and cmu-hop from
# bench/tracking_results.sh (run that first: it synthesises the clips), two cameras, true body,
# --init truth, one thread; mpjpe per clip and weight setting. The sweeps were run when the
# temporal term was still in the defaults at weight 1, so every setting here adds temporal=1
# unless it sets temporal itself.
#
#   bench/term_weight_sweep.sh [WORK_DIR=/tmp/mocap-results]
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-/tmp/mocap-results}
bin=${BIN:-build/bin}
settings=(temporal=1 temporal=1,rgb=0.0001 temporal=1,rgb=0.001 temporal=1,rgb=0.01
          temporal=1,silhouette=0.00001 temporal=1,silhouette=0.0001
          temporal=0.1 temporal=0.01 temporal=0 temporal=0,previous=0)
echo "| weights | swing | cmu-hop |"
echo "|---|---|---|"
for weights in "${settings[@]}"; do
  row="| $weights |"
  for clip in swing cmu-hop; do
    seq=$work/seq/$clip
    [ -f "$seq/truth/joints.csv" ] || { echo "term_weight_sweep: $seq missing" >&2; exit 1; }
    out=$work/sweep/$clip/$weights
    "$bin/mocap-track" "$seq" --out "$out" --body "$seq/truth/body" --init truth --threads 1 \
      --frames 0:90 --weights "$weights" >/dev/null
    "$bin/mocap-eval" --result "$out" --truth "$seq" --json "$out/eval.json" >/dev/null
    row="$row $(python3 -c "import json,sys; print('%.1f' % json.load(open(sys.argv[1]))['mpjpe_mm'])" "$out/eval.json") |"
  done
  echo "$row"
done
