#!/usr/bin/env bash
# Smoke test of bench/robustness.sh (docs/robustness.md): one gentle cell (builtin:swing, the
# default subject, the two-Kinect-like base rig), 18 frames, the whole pipeline (true body + true
# rig, and a short scan + mocap-calibrate + tracking with both). Asserts that the pipeline runs,
# that the report is written with finite numbers, and a loose error bound that catches a broken
# tracker (true body + true rig: raw < 60 mm, PCK@10 > 0.8). Exit 77 (ctest SKIP_RETURN_CODE)
# without ../shared/data or python3.
#
#   tests/robustness_smoke_test.sh SOURCE_DIR BINARY_DIR
set -euo pipefail
source_dir=$1
binary_dir=$2
data=$source_dir/../shared/data
if [ ! -d "$data/motion/cmu" ]; then
  echo "robustness_smoke_test: $data is absent, skipped"
  exit 77
fi
if ! command -v python3 >/dev/null; then
  echo "robustness_smoke_test: no python3, skipped"
  exit 77
fi
tmp=$binary_dir/tests/robustness_smoke_test
rm -rf "$tmp"
mkdir -p "$tmp"
# The truth's count of frames with a limb off (robustness_report.py limb_off_pct): four frames,
# a wrist 0.2 m off in one, an ankle 0.05 m off in another; then the same result seen through a
# translation that the alignment undoes.
python3 - "$source_dir/bench" "$tmp" <<'LIMBS'
import os, sys
sys.path.insert(0, sys.argv[1])
import robustness_report as rr
tmp = sys.argv[2]
joints = ["head", "left_wrist", "right_wrist", "left_ankle", "right_ankle"]
def write(path, moved, shift=(0.0, 0.0, 0.0)):
    with open(path, "w") as f:
        f.write("frame,time,joint,x,y,z\n")
        for frame in range(4):
            for k, name in enumerate(joints):
                x, y, z = 0.1 * k, 1.0, 0.01 * frame
                dx, dy, dz = moved.get((frame, name), (0.0, 0.0, 0.0))
                f.write(f"{frame},{frame / 30},{name},{x + dx + shift[0]},{y + dy + shift[1]},"
                        f"{z + dz + shift[2]}\n")
truth, result, shifted = (os.path.join(tmp, n) for n in ("truth.csv", "result.csv", "shifted.csv"))
write(truth, {})
moved = {(1, "right_wrist"): (0.2, 0.0, 0.0), (2, "left_ankle"): (0.0, 0.05, 0.0)}
write(result, moved)
write(shifted, moved, shift=(1.0, 0.0, 0.0))
undo = [[1, 0, 0, -1.0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
checks = [
    (rr.limb_off_pct(result, truth, None), 25.0),
    (rr.limb_off_pct(truth, truth, None), 0.0),
    (rr.limb_off_pct(shifted, truth, undo), 25.0),
    (rr.limb_off_pct(shifted, truth, None), 100.0),
    (rr.limb_off_pct(os.path.join(tmp, "missing.csv"), truth, None), None),
]
for got, want in checks:
    if got != want:
        print(f"robustness_smoke_test: limb_off_pct {got!r}, expected {want!r}", file=sys.stderr)
        sys.exit(1)
LIMBS
BENCH_DIR=$tmp/bench BIN=$binary_dir/bin DATA=$data CELLS=mot-swing FRAMES=18 \
  SCAN_FRAMES=60 SCAN_ARGS="--shape-sweeps 0 --turn-step 0" RESULTS_MD=$tmp/robustness.md \
  REPORT_ARGS="--json $tmp/report.json" bash "$source_dir/bench/robustness.sh"
for f in robustness.md report.json; do
  [ -s "$tmp/$f" ] || { echo "robustness_smoke_test: $tmp/$f missing" >&2; exit 1; }
done
python3 - "$tmp/report.json" "$tmp/robustness.md" <<'EOF'
import json, math, sys
report = json.load(open(sys.argv[1]))
md = open(sys.argv[2]).read()
cell = next(c for c in report["cells"] if c["name"] == "mot-swing")
errors = []
def finite(v):
    return isinstance(v, (int, float)) and math.isfinite(v)
if cell.get("status") != "ok":
    errors.append(f"cell status {cell.get('status')}")
else:
    for which in ("true", "pipeline"):
        r = cell[which]
        if r.get("status") != "ok":
            errors.append(f"{which}: {r.get('status')}")
            continue
        for key in ("raw_mm", "offset_corrected_mm", "pck10", "lost_limb_pct", "limb_off_pct",
                    "reinit_pct", "ms_median"):
            if not finite(r.get(key)):
                errors.append(f"{which}: {key} = {r.get(key)!r} is not a finite number")
        if r.get("frames") != 18:
            errors.append(f"{which}: {r.get('frames')} frames, expected 18")
    t = cell["true"]
    if t.get("status") == "ok":
        if not t["raw_mm"] < 60:
            errors.append(f"true body + true rig: raw error {t['raw_mm']:.1f} mm >= 60 mm")
        if not t["pck10"] > 0.8:
            errors.append(f"true body + true rig: PCK@10 {t['pck10']:.3f} <= 0.8")
    cal = cell.get("calibration", {})
    if cal.get("status") == "ok":
        if not (finite(cal.get("rot_deg")) and finite(cal.get("trans_mm"))):
            errors.append(f"calibration error not finite: {cal}")
    elif cal.get("status") != "failed":  # a failure is a result (recorded, true rig used)
        errors.append(f"calibration {cal.get('status')}")
    if "| mot-swing |" not in md or "nan" in md.lower().replace("nanoseconds", ""):
        errors.append("the report lacks the cell's row or holds NaN")
if errors:
    print("robustness_smoke_test: " + "; ".join(errors), file=sys.stderr)
    sys.exit(1)
t, p, cal = cell["true"], cell["pipeline"], cell["calibration"]
print(f"true body + true rig: raw {t['raw_mm']:.1f} mm, offset-corrected {t['offset_corrected_mm']:.1f} mm, "
      f"PCK@10 {t['pck10']:.3f}; pipeline: raw {p['raw_mm']:.1f} mm ({p.get('notes')}); calibration {cal.get('status')}")
EOF
# The comparison of runs (robustness_report.py compare): a run against itself moves no cell.
compare=$(python3 "$source_dir/bench/robustness_report.py" compare "$tmp/bench" "$tmp/bench")
for column in true pipeline; do
  grep -q "^## $column" <<<"$compare" || { echo "robustness_smoke_test: compare lacks $column" >&2; exit 1; }
done
if [ "$(grep -c "against $tmp/bench: 0 of 1 cells moved" <<<"$compare")" != 2 ]; then
  echo "robustness_smoke_test: compare of a run with itself moved cells:" >&2
  echo "$compare" >&2
  exit 1
fi
if python3 "$source_dir/bench/robustness_report.py" compare "$tmp/bench" "$tmp" 2>/dev/null; then
  echo "robustness_smoke_test: compare accepted a folder without cells/" >&2
  exit 1
fi
