#!/usr/bin/env bash
# Which part of the pipeline breaks a robustness cell (docs/robustness.md, "Which part fails"):
# each cell tracked once more with one factor swapped, the true body with the calibrated rig and
# the scanned body with the true rig, beside the bench's own two runs (true body with the true
# rig, the pipeline). Same tracker arguments as bench/robustness.sh, same scoring.
#
#   BIN=build/bin bench/robustness_factors.sh BENCH_DIR OUT CELL...
#
# BENCH_DIR is a full bench run (its subjects' bodies and scans, its cells' sequences and
# calibrations); OUT must not exist yet (nothing of anyone's is overwritten). Prints a markdown
# table of raw mm (mocap-eval --align rigid) and each run's lost-limb frames.
set -euo pipefail

if [ $# -lt 3 ]; then
  echo "usage: bench/robustness_factors.sh BENCH_DIR OUT CELL..." >&2
  exit 2
fi
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${BIN:-$root/build/bin}
bench=$(cd "$1" && pwd) || { echo "robustness_factors: $1: no such bench folder" >&2; exit 1; }
out=$2
shift 2
if [ -e "$out" ]; then
  echo "robustness_factors: $out exists; give a new folder" >&2
  exit 1
fi
for cell in "$@"; do
  d=$bench/cells/$cell
  for f in cell.txt seq/rig.yaml calib/seq/rig.yaml true/eval.json pipeline/eval.json; do
    [ -e "$d/$f" ] || { echo "robustness_factors: $d/$f is missing (not a full bench run?)" >&2; exit 1; }
  done
done
mkdir -p "$out"

# raw mm and lost-limb frames of a run folder holding eval.json and result/summary.json
figures() {
  python3 - "$1" <<'EOF'
import json, os, sys
d = sys.argv[1]
ev = json.load(open(os.path.join(d, "eval.json")))
su = json.load(open(os.path.join(d, "result", "summary.json")))
print(f"{ev['mpjpe_mm']:.1f} (lost {len(su.get('lost_limb_frames', []))})")
EOF
}

echo "| cell | true body, true rig | true body, calibrated rig | scanned body, true rig | pipeline |"
echo "|---|---|---|---|---|"
for cell in "$@"; do
  d=$bench/cells/$cell
  subject=$(sed -n 's/^subject=\([^:]*\):.*/\1/p' "$d/cell.txt")
  for combo in "true-body-calibrated-rig|$bench/subjects/$subject/body|$d/calib/seq" \
               "scanned-body-true-rig|$bench/subjects/$subject/scanned|$d/seq"; do
    IFS='|' read -r name body seq <<<"$combo"
    run=$out/$cell/$name
    mkdir -p "$run"
    "$bin/mocap-track" "$seq" --body "$body" --init auto --threads 1 --quiet --out "$run/result" \
      >"$run/track.log" 2>&1
    "$bin/mocap-eval" --result "$run/result" --truth "$d/seq" --align rigid --json "$run/eval.json" \
      >"$run/eval.log" 2>&1
  done
  echo "| \`$cell\` | $(figures "$d/true") | $(figures "$out/$cell/true-body-calibrated-rig") |" \
    "$(figures "$out/$cell/scanned-body-true-rig") | $(figures "$d/pipeline") |"
done
