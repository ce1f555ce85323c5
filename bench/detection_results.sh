#!/usr/bin/env bash
# Detection alone (issue "pose detection", docs/detection.md): every 10th frame of each of the
# tracking clips detected independently from both cameras by bench/detection_bench, printed as
# the markdown table docs/detection.md quotes.
#
#   bench/detection_results.sh [WORK_DIR]   (default /tmp/mocap-results: the sequences that
#                                            bench/tracking_results.sh synthesises; run it first)
# Environment: BIN (build/bin), EVERY (10), STRIDE (the detector's default when unset), FOREST
# (data/detector/parts.forest).
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-/tmp/mocap-results}
bin=${BIN:-build/bin}
every=${EVERY:-10}
forest=${FOREST:-data/detector/parts.forest}
clips=(swing cmu-punch turn-360 cmu-bend squat-stand cmu-hop cmu-playground)
[ -x "$bin/detection_bench" ] || { echo "detection_results: $bin/detection_bench missing" >&2; exit 1; }
errors=() times=() names=()
for clip in "${clips[@]}"; do
  seq_dir=$work/seq/$clip
  [ -f "$seq_dir/truth/joints.csv" ] || { echo "skip $clip: $seq_dir missing" >&2; continue; }
  # shellcheck disable=SC2086
  line=$("$bin/detection_bench" "$seq_dir" "$every" "$forest" ${STRIDE:-})
  echo "$line" >&2
  names+=("$clip")
  errors+=("$(sed -E 's/.*mean joint error ([0-9.]+) mm.*/\1/' <<<"$line")")
  times+=("$(sed -E 's/.*; ([0-9.]+) ms per frame.*/\1/' <<<"$line")")
done
python3 - "${#names[@]}" "${names[@]}" "${errors[@]}" "${times[@]}" <<'PY'
import statistics, sys
n = int(sys.argv[1]); names = sys.argv[2:2 + n]
errors = [float(v) for v in sys.argv[2 + n:2 + 2 * n]]
times = [float(v) for v in sys.argv[2 + 2 * n:2 + 3 * n]]
print("| clip | " + " | ".join(names) + " | mean / median |")
print("|---" * (n + 2) + "|")
print("| mean joint error, mm | " + " | ".join("%.1f" % e for e in errors) +
      " | **%.1f** |" % statistics.mean(errors))
print("| ms per frame (median) | " + " | ".join("%.1f" % t for t in times) +
      " | **%.1f** |" % statistics.median(times))
PY
