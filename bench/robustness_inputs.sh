#!/usr/bin/env bash
# A bench folder for bench/robustness.sh that reuses another's inputs, so that a run compares
# one tool alone (docs/tracking.md, "Lost limbs": "the sequences, scans and calibrations of the
# run before linked in"):
#
#   bench/robustness_inputs.sh FROM NEW [calib]
#   BIN=DIR PIPELINE=full JOBS=2 BENCH_DIR=NEW bench/robustness.sh
#   python3 bench/robustness_report.py compare FROM NEW
#
# NEW gets links to FROM's subjects (the scanned bodies) and to each cell's cell.txt, rig.yaml,
# sequence and synth logs; with "calib" also to each cell's calibration, so that only the tracking
# runs again. NEW must not exist yet: nothing of anyone's is overwritten.
set -euo pipefail

if [ $# -lt 2 ] || [ $# -gt 3 ] || { [ $# -eq 3 ] && [ "$3" != calib ]; }; then
  echo "usage: bench/robustness_inputs.sh FROM NEW [calib]" >&2
  exit 2
fi
from=$(cd "$1" && pwd) || { echo "robustness_inputs: $1: no such bench folder" >&2; exit 1; }
new=$2
if [ ! -d "$from/cells" ] || [ ! -d "$from/subjects" ]; then
  echo "robustness_inputs: $from: not a bench folder (no cells/ or subjects/)" >&2
  exit 1
fi
if [ -e "$new" ]; then
  echo "robustness_inputs: $new exists; give a new folder" >&2
  exit 1
fi
mkdir -p "$new/cells"
ln -s "$from/subjects" "$new/subjects"
for cell in "$from"/cells/*/; do
  cell=${cell%/}
  name=$(basename "$cell")
  mkdir "$new/cells/$name"
  for f in cell.txt rig.yaml seq synth.log synth.log.rc synth.log.seconds; do
    if [ -e "$cell/$f" ]; then ln -s "$cell/$f" "$new/cells/$name/$f"; fi
  done
  if [ "${3:-}" = calib ] && [ -e "$cell/calib" ]; then ln -s "$cell/calib" "$new/cells/$name/calib"; fi
done
echo "robustness_inputs: $new reuses $from's inputs${3:+ and calibrations}"
