#!/usr/bin/env bash
# Tracking accuracy and speed over the development clips (issue "tracker", docs/results.md):
# synthesises two-camera kinect-v1 sequences from built-in motions and shared CMU clips, each with
# its own subject shape, tracks them with the subject's true body and --init truth under several
# configurations, evaluates, and writes the tables to docs/results.md (or $RESULTS_MD).
#
#   bench/tracking_results.sh [WORK_DIR]      (default /tmp/mocap-results; sequences are reused)
#
# Environment: REUSE=1 keeps runs that already have an eval.json, FRAMES (150), CONFIGS (space-separated subset of the names below), BIN (build/bin),
# DATA (../shared/data), RESULTS_MD (docs/results.md). Needs python3 for the tables.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
work=${1:-/tmp/mocap-results}
frames=${FRAMES:-150}
bin=${BIN:-$root/build/bin}
data=${DATA:-$root/../shared/data}
results_md=${RESULTS_MD:-$root/docs/results.md}
cmu=$data/motion/cmu

# name | motion | shape of builtin:default (every subject differs from the default build) |
# first motion frame (mb_* clips open with a rest-pose reference frame 0, which would make the
# first output frame jump). The
# CMU clips are the first 5 s of: cc_002_05 punch/strike, cc_002_06 bend over and lift arm,
# max_131_03 start-hop-stop, mb_01_01 playground forward jumps (three joint-name conventions);
# --center keeps each inside the rig's view.
clips=(
  "swing|builtin:swing|height=1.82,shoulder_width=1.08,torso_girth=1.05"
  "turn-360|builtin:turn-360|height=1.62,hip_width=1.1,leg_length=0.95"
  "squat-stand|builtin:squat-stand|height=1.70,belly=1.2,leg_girth=1.1"
  "cmu-punch|$cmu/cc_002_05.bvh|height=1.78,arm_length=1.05,arm_girth=0.9"
  "cmu-bend|$cmu/cc_002_06.bvh|height=1.90,shoulder_width=1.1,leg_length=1.05"
  "cmu-hop|$cmu/max_131_03.bvh|height=1.66,torso_girth=0.92,head_size=1.05"
  "cmu-playground|$cmu/mb_01_01.bvh|height=1.74,hip_width=0.92,arm_length=0.95,belly=0.9|1"
)
# name | mocap-track arguments
all_configs=(
  "two-quadratic|--temporal quadratic"
  "one-quadratic|--cameras 0 --temporal quadratic"
  "two-linear|--temporal linear"
  "two-none|--temporal none"
  "two-quadratic-rgb-silhouette|--weights rgb=0.0001,silhouette=0.00001 --temporal quadratic"
  "two-quadratic-threads2|--threads 2 --temporal quadratic"
  "two-quadratic-temporal-term|--weights temporal=1 --temporal quadratic"
  "two-auto|--init auto"
)
# The rgb+silhouette configuration is not in the default list: the CPD adds ~400 ms per frame.
selected=${CONFIGS:-two-quadratic one-quadratic two-linear two-none two-quadratic-threads2 two-quadratic-temporal-term two-auto}

for tool in mocap-synth mocap-track mocap-eval; do
  [ -x "$bin/$tool" ] || { echo "tracking_results: $bin/$tool missing (run scripts/setup)" >&2; exit 1; }
done
mkdir -p "$work/seq" "$work/track"

for clip in "${clips[@]}"; do
  IFS='|' read -r name motion shape start <<<"$clip"
  case $motion in builtin:*) ;; *) [ -f "$motion" ] || { echo "skip $name: $motion missing"; continue; } ;; esac
  seq_dir=$work/seq/$name
  if [ ! -f "$seq_dir/truth/joints.csv" ]; then
    echo "== synth $name ($motion, $shape)"
    "$bin/mocap-synth" --motion "$motion" --shape "$shape" --noise kinect-v1 --frames "$frames" \
      --seed 1 --center --start "${start:-0}" --out "$seq_dir"
  fi
  for config in "${all_configs[@]}"; do
    IFS='|' read -r config_name args <<<"$config"
    case " $selected " in *" $config_name "*) ;; *) continue ;; esac
    out=$work/track/$name/$config_name
    if [ "${REUSE:-0}" = 1 ] && [ -f "$out/eval.json" ]; then continue; fi
    echo "== track $name $config_name"
    threads="--threads 1"
    case " $args " in *" --threads "*) threads="" ;; esac
    init="--init truth"
    case " $args " in *" --init "*) init="" ;; esac
    # shellcheck disable=SC2086  # args are word lists on purpose
    "$bin/mocap-track" "$seq_dir" --out "$out" --body "$seq_dir/truth/body" $init \
      $threads $args
    "$bin/mocap-eval" --result "$out" --truth "$seq_dir" --json "$out/eval.json" >/dev/null
  done
done

python3 - "$work" "$results_md" "$frames" <<'EOF'
import json, os, statistics, sys
work, out_path, frames = sys.argv[1], sys.argv[2], sys.argv[3]
track = os.path.join(work, "track")
clips = sorted(os.listdir(track))
rows = {}
for clip in clips:
    for config in sorted(os.listdir(os.path.join(track, clip))):
        d = os.path.join(track, clip, config)
        try:
            ev = json.load(open(os.path.join(d, "eval.json")))
            su = json.load(open(os.path.join(d, "summary.json")))
        except (OSError, ValueError):
            continue
        rows[(clip, config)] = (ev, su)
configs = []
for _, config in rows:
    if config not in configs:
        configs.append(config)
order = ["two-quadratic", "one-quadratic", "two-linear", "two-none",
         "two-quadratic-temporal-term", "two-quadratic-rgb-silhouette", "two-quadratic-threads2",
         "two-auto"]
configs.sort(key=lambda c: order.index(c) if c in order else len(order))

def fmt(v, digits=1):
    return "—" if v is None else f"{v:.{digits}f}"

lines = ["# Results", "",
         "Generated by `bench/tracking_results.sh` (do not edit by hand). Two-camera `kinect-v1`-noise",
         f"sequences from `mocap-synth`, {frames} frames each at 30 fps, every subject a shape other",
         "than the default; tracked with the subject's true body (`--body SEQ/truth/body`) and",
         "`--init truth` (frame 0 only), `--threads 1` unless the configuration says otherwise.",
         "Machine: " + os.uname().nodename + f" ({os.cpu_count()} cores).", "",
         "## Mean joint error (mpjpe, mm) per clip and configuration", ""]
lines.append("| clip | " + " | ".join(configs) + " |")
lines.append("|---|" + "---|" * len(configs))
for clip in clips:
    cells = []
    for config in configs:
        r = rows.get((clip, config))
        cells.append(fmt(r[0]["mpjpe_mm"]) if r else "—")
    lines.append(f"| {clip} | " + " | ".join(cells) + " |")
cells = []
for config in configs:
    values = [rows[(c, config)][0]["mpjpe_mm"] for c in clips if (c, config) in rows]
    cells.append(f"**{statistics.mean(values):.1f}**" if values else "—")
lines.append("| **mean** | " + " | ".join(cells) + " |")
lines += ["", "## Per configuration", "",
          "Means over the clips; effective ratio per camera (DESIGN §1.4); failed = share of frames the",
          "failure detector flagged; ms = median ms per frame of processing (median over clips of each",
          "run's median), stage means per frame; memory = peak resident set of a run.", "",
          "| configuration | mpjpe mm | pck@10cm | eff. ratio per camera | failed % | re-init % | ms/frame (median) | preprocess | render | terms | solve | peak MB |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
for config in configs:
    rs = [rows[(c, config)] for c in clips if (c, config) in rows]
    if not rs:
        continue
    mean = lambda xs: statistics.mean(xs) if xs else None
    mp = mean([ev["mpjpe_mm"] for ev, _ in rs])
    pck = mean([ev.get("pck10") for ev, _ in rs if ev.get("pck10") is not None])
    ncam = len(rs[0][1]["effective_ratio"])
    ratios = [mean([su["effective_ratio"][k] for _, su in rs]) for k in range(ncam)]
    failed = mean([100.0 * len(su["failed_frames"]) / su["frames"] for _, su in rs])
    reinit = mean([100.0 * len(su.get("reinit_frames", [])) / su["frames"] for _, su in rs])
    ms = statistics.median([su["ms_per_frame"]["median"] for _, su in rs])
    stage = {k: mean([su["stage_ms"][k] for _, su in rs]) for k in ("preprocess", "render", "terms", "solve")}
    mem = max(su.get("peak_memory_mb", 0) for _, su in rs)
    lines.append(f"| {config} | {fmt(mp)} | {fmt(pck, 3)} | " + " / ".join(f"{r:.3f}" for r in ratios) +
                 f" | {fmt(failed)} | {fmt(reinit, 2)} | {fmt(ms)} | {fmt(stage['preprocess'])} | {fmt(stage['render'])} | "
                 f"{fmt(stage['terms'])} | {fmt(stage['solve'])} | {mem:.0f} |")
lines += ["", "Configurations: `two-*` both cameras, `one-*` camera 0 only; `quadratic` / `linear` /",
          "`none` the prediction of each frame's starting state (`--temporal`); the tracker's default",
          "terms (depth, extra, previous, camera prior) unless named: `temporal-term` adds the temporal",
          "term at weight 1, `rgb-silhouette` the RGB and silhouette terms; `threads2` is `--threads 2`",
          "(renders and normal equations on two threads); `auto` is `--init auto` (the shipped detector",
          "forest initialises frame 0 and re-initialises after failed frames) instead of `--init truth`."]
lines += ["", "## Per clip (default configuration)", ""]
if any((c, "two-quadratic") in rows for c in clips):
    lines += ["| clip | mpjpe mm | mpjpe13 mm | offset-corrected mm | failed frames | ms/frame median |",
              "|---|---|---|---|---|---|"]
    for clip in clips:
        r = rows.get((clip, "two-quadratic"))
        if not r:
            continue
        ev, su = r
        lines.append(f"| {clip} | {fmt(ev['mpjpe_mm'])} | {fmt(ev.get('mpjpe13_mm'))} | "
                     f"{fmt(ev.get('mpjpe_offset_corrected_mm'))} | {len(su['failed_frames'])} / {su['frames']} | "
                     f"{fmt(su['ms_per_frame']['median'])} |")
lines += ["", "## Other results", "",
          "- Calibration (`bench/calibration_results.sh`): [calibration_results.md](calibration_results.md).",
          "- Pose detection alone and `--init auto` (`bench/detection_results.sh`, the forest's held-out",
          "  accuracy and confusion matrix): [detection.md](detection.md).",
          "- Subject scans (`bench/scan_results.sh`): [shape_results.md](shape_results.md).",
          ""]
with open(out_path + ".tmp", "w") as f:
    f.write("\n".join(lines))
os.replace(out_path + ".tmp", out_path)
print("wrote " + out_path)
EOF
