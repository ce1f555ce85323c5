#!/usr/bin/env bash
# Detection alone on the robustness bench's cells (issue 14, docs/detection.md "The shipped
# forest"): every EVERY-th frame of each cell's sequence detected independently from both cameras
# by bench/detection_bench with the cell's true body, then the mean joint error per cell and the
# means per axis (each axis with the base cell, as in docs/robustness.md).
#
#   bench/detection_robustness.sh [BENCH_DIR]   (default /tmp/bench-robustness: the cells that
#                                                 bench/robustness.sh made; run it first)
# Environment: BIN (build/bin), EVERY (10), FOREST (data/detector/parts.forest).
set -euo pipefail
cd "$(dirname "$0")/.."
bench_dir=${1:-/tmp/bench-robustness}
bin=${BIN:-build/bin}
every=${EVERY:-10}
forest=${FOREST:-data/detector/parts.forest}
[ -x "$bin/detection_bench" ] || { echo "detection_robustness: $bin/detection_bench missing" >&2; exit 1; }
[ -d "$bench_dir/cells" ] || { echo "detection_robustness: $bench_dir/cells missing (run bench/robustness.sh)" >&2; exit 1; }
lines=()
for cell_dir in "$bench_dir"/cells/*/; do
  cell=$(basename "$cell_dir")
  [ -f "$cell_dir/seq/truth/joints.csv" ] || { echo "skip $cell: no sequence" >&2; continue; }
  line=$("$bin/detection_bench" "$cell_dir/seq" "$every" "$forest" | tail -1)
  echo "$cell: $line" >&2
  lines+=("$cell|$line")
done
python3 - "${lines[@]}" <<'PY'
import re, statistics, sys
rows = []
for arg in sys.argv[1:]:
    cell, line = arg.split("|", 1)
    m = re.search(r"mean joint error ([0-9.]+) mm.*?; ([0-9.]+) ms per frame", line)
    if m:
        rows.append((cell, float(m.group(1)), float(m.group(2))))
prefix = {"subj": "subjects", "rig": "rigs", "mot": "motions", "hard": "combined"}
axis = lambda cell: "base" if cell == "base" else prefix.get(cell.split("-")[0], "other")
print("| axis | cells | mean joint error, mm | worst cell (mm) | ms per frame (median) |")
print("|---|---|---|---|---|")
for name in ("subjects", "rigs", "motions", "combined"):
    group = [r for r in rows if axis(r[0]) in (name, "base")]
    if not group:
        continue
    worst = max(group, key=lambda r: r[1])
    print("| %s | %d | %.1f | %s (%.0f) | %.1f |" % (name, len(group), statistics.mean(r[1] for r in group),
          worst[0], worst[1], statistics.median(r[2] for r in group)))
print("| **all cells** | %d | %.1f (median %.1f; %d within 60 mm) | | %.1f |" % (
    len(rows), statistics.mean(r[1] for r in rows), statistics.median(r[1] for r in rows),
    sum(r[1] <= 60 for r in rows), statistics.median(r[2] for r in rows)))
PY
