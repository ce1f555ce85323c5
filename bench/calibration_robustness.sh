#!/usr/bin/env bash
# Calibration on odd rigs (issue 12: low cameras, opposite cameras, a near camera, a strongly
# tilted one, one that sees the feet or the head only part of the time): per cell synthesise
# FRAMES frames with kinect-v1 noise, run mocap-calibrate (each camera tracked alone, no --joints)
# and compare cam1 relative to cam0 with the true rig. Prints a Markdown table: whether
# mocap-calibrate succeeded, the rotation / translation error, the refinement's passes and
# whether it converged, and the stages it reported as weak.
#
#   bench/calibration_robustness.sh [WORK_DIR] [CELL ...]   (default /tmp/mocap-calibration-robustness)
# Environment: BIN (build/bin), MOTION (builtin:swing), FRAMES (90).
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:-/tmp/mocap-calibration-robustness}
shift || true
bin=${BIN:-build/bin}
motion=${MOTION:-builtin:swing}
frames=${FRAMES:-90}
mkdir -p "$work"

# name | per camera "azimuth(deg):distance(m):height(m):extra pitch down(deg)", space separated
cells=(
  "180deg-low|-90:2.6:0.6:0 90:2.6:0.6:0"
  "180deg-low-far|-90:3.5:0.6:0 90:3.5:0.6:0"
  "180deg-low-near|-90:1.8:0.6:0 90:1.8:0.6:0"
  "100deg|-50:2.5:1.0:0 50:2.5:1.0:0"
  "90deg-near|-45:2.5:1.0:0 45:1.8:1.0:0"
  "60deg|-30:2.5:1.2:0 30:2.5:1.2:0"
  "120deg-high|-60:3.5:1.8:0 60:3.5:1.8:0"
  "90deg-tilted|-45:2.5:1.0:0 45:2.5:1.8:25"
  "90deg-partial|-45:2.5:1.0:0 45:1.8:1.0:-12"
)
if [ $# -gt 0 ]; then
  selected=()
  for cell in "${cells[@]}"; do
    for want in "$@"; do [ "${cell%%|*}" = "$want" ] && selected+=("$cell"); done
  done
  cells=("${selected[@]}")
fi

rows=()
for cell in "${cells[@]}"; do
  IFS='|' read -r name cameras <<<"$cell"
  dir=$work/$name
  mkdir -p "$dir"
  # shellcheck disable=SC2086
  python3 - $cameras >"$dir/rig.yaml" <<'PY'
import math, sys
def cross(a, b):
    return [a[1]*b[2]-a[2]*b[1], a[2]*b[0]-a[0]*b[2], a[0]*b[1]-a[1]*b[0]]
def normal(a):
    n = math.sqrt(sum(x*x for x in a)); return [x/n for x in a]
print("fps: 30\ncameras:")
for k, spec in enumerate(sys.argv[1:]):
    azimuth, distance, height, pitch = map(float, spec.split(':'))
    a = math.radians(azimuth)
    c = [distance*math.sin(a), height, distance*math.cos(a)]
    z = normal([0-c[0], 1.0-c[1], 0-c[2]])
    x = normal(cross(z, [0, 1, 0]))
    y = cross(z, x)
    p = math.radians(pitch)  # extra pitch down about the camera's x axis
    y, z = ([math.cos(p)*y[i] - math.sin(p)*z[i] for i in range(3)],
            [math.sin(p)*y[i] + math.cos(p)*z[i] for i in range(3)])
    print(f"  - name: cam{k}\n    depth: {{width: 640, height: 480, fx: 580, fy: 580, cx: 319.5, cy: 239.5, "
          f"distortion: [0, 0, 0, 0, 0], scale: 0.001}}\n    color: {{registered: true}}\n    world_from_camera:")
    for r in range(3):
        print(f"      - [{x[r]!r}, {y[r]!r}, {z[r]!r}, {c[r]!r}]")
    print("      - [0, 0, 0, 1]")
PY
  "$bin/mocap-synth" --motion "$motion" --rig "$dir/rig.yaml" --out "$dir/seq" --frames "$frames" \
    --center --noise kinect-v1 --seed 2 --subject builtin:default >/dev/null
  start=$(date +%s)
  rc=0
  "$bin/mocap-calibrate" "$dir/seq" --out "$dir/calibrated.yaml" >"$dir/calibrate.txt" \
    2>"$dir/calibrate.err" || rc=$?
  seconds=$(($(date +%s) - start))
  rows+=("$(python3 - "$dir" "$name" "$rc" "$seconds" <<'PY'
import math, re, sys
d, name, rc, seconds = sys.argv[1:]
def mats(p):
    t = open(p).read()
    return [[list(map(float, r.strip()[3:-1].split(','))) for r in m.group(1).strip().split('\n')]
            for m in re.finditer(r'world_from_camera:\s*\n((?:\s*- \[.*\]\n){4})', t)]
def mul(a, b): return [[sum(a[i][k]*b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]
def inv(a):
    R = [[a[j][i] for j in range(3)] for i in range(3)]; t = [a[i][3] for i in range(3)]
    return [R[i] + [-sum(R[i][k]*t[k] for k in range(3))] for i in range(3)] + [[0, 0, 0, 1]]
def angle(a):
    return math.degrees(math.acos(max(-1, min(1, (a[0][0]+a[1][1]+a[2][2]-1)/2))))
report = open(d + "/calibrate.txt").read()
if rc != "0":
    err = open(d + "/calibrate.err").read().strip().splitlines()
    print(f"| {name} | failed: {err[-1] if err else rc} | | | | | | {seconds} |")
    sys.exit()
truth, calib = mats(d + "/rig.yaml"), mats(d + "/calibrated.yaml")
rt, rc_ = mul(inv(truth[0]), truth[1]), mul(inv(calib[0]), calib[1])
e = mul(inv(rt), rc_)
offset = 1000*math.dist([rt[i][3] for i in range(3)], [rc_[i][3] for i in range(3)])
up = max(math.degrees(math.acos(max(-1, min(1, sum(truth[c][1][k]*calib[c][1][k] for k in range(3))))))
         for c in range(2))
passes = re.findall(r'refinement by tracking, pass [0-9]+: [0-9]+ frames; cam1 moved by ([0-9.e-]+) deg, ([0-9.e-]+) mm', report)
moved = " / ".join(f"{float(a):.2f}° {float(b):.1f}" for a, b in passes) or "none"
conv = re.search(r'refinement by tracking: (converged|not converged)[^\n]*', report)
weak = re.findall(r'weak stage: ([^\n]*)', report)
print(f"| {name} | ok | {angle(e):.3f} | {offset:.1f} | {up:.2f} | {moved} | "
      f"{conv.group(1) if conv else '?'} | {'; '.join(weak) or 'none'} | {seconds} |")
PY
)")
done
echo "| cell | mocap-calibrate | rotation error (deg) | translation error (mm) | worst up error (deg) | refinement moved cam1 (deg mm per pass) | refinement | weak stages | s |"
echo "|---|---|---|---|---|---|---|---|---|"
printf '%s\n' "${rows[@]}"
