#!/usr/bin/env bash
# Calibration accuracy over several rigs (issue "calibration", docs/calibration.md): for each rig
# (angle between the cameras, their distance and height) synthesise 120 frames of a swing with
# kinect-v1 noise, calibrate with mocap-calibrate from each camera tracked alone (the default;
# JOINTS=truth: from the per-camera truth joints of --camera-joints instead), compare the relative camera pose and the world's up and heights with the true
# rig, then track the sequence with the true and with the calibrated rig (--init auto, the true
# body) and compare the errors (mocap-eval --align rigid, since a self-calibrated rig fixes its
# own world). Prints a Markdown table; with the default JOINTS and MOTION also writes it to
# docs/calibration_results.md (or $RESULTS_MD; RESULTS_MD= empty writes nothing).
#
#   bench/calibration_results.sh [WORK_DIR]      (default /tmp/mocap-calibration)
# Environment: JOINTS (tracked | truth), BIN (build/bin), MOTION (builtin:swing; a clip or
# builtin:NAME, centred on the rig's target), FRAMES (120), START (0, first motion frame).
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-/tmp/mocap-calibration}
bin=${BIN:-build/bin}
joints=${JOINTS:-tracked}
motion=${MOTION:-builtin:swing}
frames=${FRAMES:-120}
start=${START:-0}
default_md=""
if [ "$joints" = tracked ] && [ "$motion" = builtin:swing ] && [ "$frames" = 120 ] && [ "$start" = 0 ]; then
  default_md=docs/calibration_results.md
fi
results_md=${RESULTS_MD-$default_md}
case $joints in tracked|truth) ;; *) echo "calibration_results: JOINTS must be tracked or truth" >&2; exit 2 ;; esac
mkdir -p "$work"

# name | angle between the cameras (deg) | distance to the centre (m) | height (m)
rigs=("90deg|90|2.5|1.0" "120deg|120|2.8|1.3" "180deg|180|2.6|0.8")

rows=()
for rig in "${rigs[@]}"; do
  IFS='|' read -r name angle distance height <<<"$rig"
  dir=$work/$name
  mkdir -p "$dir"
  python3 - "$angle" "$distance" "$height" >"$dir/rig.yaml" <<'EOF'
import math, sys
angle, distance, height = map(float, sys.argv[1:])
def cross(a, b):
    return [a[1]*b[2]-a[2]*b[1], a[2]*b[0]-a[0]*b[2], a[0]*b[1]-a[1]*b[0]]
def normal(a):
    n = math.sqrt(sum(x*x for x in a)); return [x/n for x in a]
print("fps: 30\ncameras:")
for k, side in enumerate((-1, 1)):
    azimuth = math.radians(side * angle / 2)
    c = [distance*math.sin(azimuth), height, distance*math.cos(azimuth)]
    z = normal([0-c[0], 1.0-c[1], 0-c[2]])
    x = normal(cross(z, [0, 1, 0]))
    y = cross(z, x)
    print(f"  - name: cam{k}\n    depth: {{width: 640, height: 480, fx: 580, fy: 580, cx: 319.5, cy: 239.5, "
          f"distortion: [0, 0, 0, 0, 0], scale: 0.001}}\n    color: {{registered: true}}\n    world_from_camera:")
    for r in range(3):
        print(f"      - [{x[r]!r}, {y[r]!r}, {z[r]!r}, {c[r]!r}]")
    print("      - [0, 0, 0, 1]")
EOF
  "$bin/mocap-synth" --motion "$motion" --rig "$dir/rig.yaml" --out "$dir/seq" --frames "$frames" \
    --start "$start" --center \
    --noise kinect-v1 --seed 2 --camera-joints >/dev/null
  joint_args=()
  if [ "$joints" = truth ]; then
    joint_args=(--joints "cam0=$dir/seq/truth/joints_cam0.csv,cam1=$dir/seq/truth/joints_cam1.csv")
  fi
  calibrate_start=$(date +%s.%N)
  "$bin/mocap-calibrate" "$dir/seq" --out "$dir/calibrated.yaml" --check "$dir/check.png" \
    "${joint_args[@]}" >"$dir/calibrate.txt"
  calibrate_end=$(date +%s.%N)
  echo "$calibrate_start $calibrate_end" | awk '{printf "%.0f\n", $2 - $1}' >"$dir/calibrate_seconds.txt"
  # The same sequence with the calibrated rig.
  rm -rf "$dir/seq_calibrated"
  cp -r "$dir/seq" "$dir/seq_calibrated"
  cp "$dir/calibrated.yaml" "$dir/seq_calibrated/rig.yaml"
  for which in seq seq_calibrated; do
    "$bin/mocap-track" "$dir/$which" --out "$dir/track_$which" --body "$dir/seq/truth/body" \
      --threads 1 >/dev/null
    "$bin/mocap-eval" --result "$dir/track_$which" --truth "$dir/seq" --align rigid \
      --json "$dir/eval_$which.json" >/dev/null
  done
  label="${angle}°, ${distance} m away, ${height} m high"
  rows+=("$(python3 - "$dir" "$label" <<'EOF'
import json, math, re, sys
d, name = sys.argv[1:]
def mats(p):
    out = []
    t = open(p).read()
    for m in re.finditer(r'world_from_camera:\s*\n((?:\s*- \[.*\]\n){4})', t):
        out.append([list(map(float, r.strip()[3:-1].split(','))) for r in m.group(1).strip().split('\n')])
    return out
def mul(a, b): return [[sum(a[i][k]*b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]
def inv(a):
    R = [[a[j][i] for j in range(3)] for i in range(3)]; t = [a[i][3] for i in range(3)]
    return [R[i] + [-sum(R[i][k]*t[k] for k in range(3))] for i in range(3)] + [[0, 0, 0, 1]]
def angle(a):
    return math.degrees(math.acos(max(-1, min(1, (a[0][0]+a[1][1]+a[2][2]-1)/2))))
truth, calib = mats(d + "/rig.yaml"), mats(d + "/calibrated.yaml")
rt, rc = mul(inv(truth[0]), truth[1]), mul(inv(calib[0]), calib[1])
e = mul(inv(rt), rc)
offset = 1000*math.dist([rt[i][3] for i in range(3)], [rc[i][3] for i in range(3)])
up = max(math.degrees(math.acos(max(-1, min(1, sum(truth[c][1][k]*calib[c][1][k] for k in range(3))))))
         for c in range(2))
height = max(1000*abs(truth[c][1][3]-calib[c][1][3]) for c in range(2))
report = open(d + "/calibrate.txt").read()
inliers = re.search(r'inliers \(([0-9.]+) %\)', report)
icp = "used" if "moved the skeleton estimate" in report else ("skipped" if "ICP stage: skipped" in report else "not used")
passes = re.findall(r'refinement by tracking, pass [0-9]+: [0-9]+ frames; cam1 moved by ([0-9.e-]+) deg, ([0-9.e-]+) mm', report)
moved = " / ".join(f"{float(a):.2f}° {float(b):.1f} mm" for a, b in passes) or "none"
seconds = open(d + "/calibrate_seconds.txt").read().strip()
true_err = json.load(open(d + "/eval_seq.json"))["mpjpe_mm"]
cal_err = json.load(open(d + "/eval_seq_calibrated.json"))["mpjpe_mm"]
inl = f"{float(inliers.group(1)):.0f} %" if inliers else "?"
print(f"| {name} | {inl} | {icp} | {moved} | {angle(e):.3f} | {offset:.1f} | {up:.3f} | {height:.1f} | {true_err:.1f} | {cal_err:.1f} | {100*(cal_err-true_err)/true_err:+.1f} % | {seconds} |")
EOF
)")
done
table=$(
  echo "| rig | RANSAC inliers | ICP | refinement moved cam1 (per pass) | rotation error (deg) | translation error (mm) | worst up error (deg) | worst height error (mm) | tracking, true rig (mm, rigid) | tracking, calibrated rig (mm, rigid) | change | calibration s |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
  printf '%s\n' "${rows[@]}"
)
echo "$table"
if [ -n "$results_md" ]; then
  # The robustness section from the marker on (bench/calibration_robustness.sh, pasted) is kept.
  marker="<!-- robustness section -->"
  kept=""
  if [ -f "$results_md" ] && grep -qF "$marker" "$results_md"; then
    kept=$(sed -n "/$marker/,\$p" "$results_md")
  fi
  {
    echo "# Calibration results"
    echo
    echo "Generated by \`bench/calibration_results.sh\` (do not edit by hand; docs/calibration.md explains"
    echo "the stages). Per rig (angle between the cameras, their distance to the subject and height):"
    echo "$frames frames of \`$motion\` synthesised with kinect-v1 noise, calibrated by \`mocap-calibrate\`"
    echo "from each camera tracked alone (no \`--joints\`), compared with the true rig (cam1 relative to"
    echo "cam0; up and heights per camera), then tracked with the true and with the calibrated rig"
    echo "(\`--init auto\`, the true body, \`mocap-eval --align rigid\`). Targets: rotation <= 0.5 deg,"
    echo "translation <= 10 mm, tracking within 10 % of the true rig. Machine: $(hostname) ($(nproc) cores)."
    echo
    echo "$table"
    if [ -n "$kept" ]; then
      echo
      echo "$kept"
    fi
  } >"$results_md.tmp"
  mv "$results_md.tmp" "$results_md"
  echo "wrote $results_md"
fi
