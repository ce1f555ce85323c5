#!/usr/bin/env bash
# Robustness bench (issue 12 item 1, docs/robustness.md): every cell is the whole pipeline as a
# new user runs it, on a synthetic two-camera kinect-v1 sequence of one subject, rig and motion:
#
#   mocap-synth --subject BODY --rig RIG.yaml --motion CLIP --center --start S --frames N  -> SEQ
#   mocap-synth --subject BODY --motion builtin:scan-pose, mocap-scan      -> the scanned body
#   mocap-calibrate SEQ                                                    -> the calibrated rig
#   mocap-track SEQ' --body SCANNED --init auto (SEQ' = SEQ with the calibrated rig.yaml)
#   mocap-eval --align rigid --json
#
# and, as a second column set, the same sequence tracked with the TRUE body and the TRUE rig
# (isolates the tracker from the scan and the calibration). The cells follow an axis-wise design:
# a base cell (default template subject, a two-Kinect-like rig, one CMU clip), then one axis at a
# time (subjects, rigs, motions), plus a few combined hard cells. bench/robustness_report.py
# writes the tables (one per axis, overall means) to docs/robustness.md.
#
#   bench/robustness.sh                    all cells, then the report
#   CELLS="base rig-a180" bench/robustness.sh    a subset (names as in the cell list below)
#   bench/robustness.sh --list             the cell names
#
# Environment:
#   BENCH_DIR   per-cell outputs, kept between runs (default /tmp/bench-robustness): a cell's
#               sequence, the subjects' scans and the calibrations are reused while their spec
#               (cell.txt) is unchanged, tracking runs while TRACK_ARGS is unchanged
#   CELLS       space-separated subset of the cells (default all)
#   BIN         the tools (default build/bin of the repository)
#   DATA        the shared data (default ../shared/data of the repository)
#   TRACK_ARGS  appended to every mocap-track (e.g. --limb-search off; a change re-tracks)
#   PIPELINE    full (default): also scan + calibrate; truth: only the true-body / true-rig run
#   FRAMES      frames per cell (default 75 at 30 fps; the clip windows below are for 75)
#   SCAN_FRAMES frames of the scan-pose capture (default 0 = all 241), SCAN_ARGS extra mocap-scan
#               arguments (the smoke test: SCAN_FRAMES=60 SCAN_ARGS="--shape-sweeps 0 --turn-step 0")
#   JOBS        cells run at once (default 1; at most 2 on the shared two cores)
#   RESULTS_MD  the report (default docs/robustness.md; empty: no file, the tables on stdout)
#   REPORT_ARGS extra arguments of bench/robustness_report.py (e.g. --json FILE)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
self=$root/bench/robustness.sh
export BENCH_DIR=${BENCH_DIR:-/tmp/bench-robustness}
export BIN=${BIN:-$root/build/bin}
export DATA=${DATA:-$root/../shared/data}
export TRACK_ARGS=${TRACK_ARGS:-}
export PIPELINE=${PIPELINE:-full}
export FRAMES=${FRAMES:-75}
export SCAN_FRAMES=${SCAN_FRAMES:-0}
export SCAN_ARGS=${SCAN_ARGS:-}
jobs=${JOBS:-1}
results_md=${RESULTS_MD-$root/docs/robustness.md}
report=$root/bench/robustness_report.py
cmu=$DATA/motion/cmu
mh=$DATA/makehuman

# ---------------------------------------------------------------------------------------------
# Subjects: name | how the body folder is made.
#   shape:K=V,...      mocap-body export builtin:default --shape K=V,...
#   mh:TARGET[:W]+...@H  mocap-body import-makehuman DATA/makehuman --target
#                      DATA/makehuman/targets/TARGET.target[:W] ... --height H
# The template extremes: every proportion/girth key at its bound (docs/body_template.md), heights
# 1.40 m and 2.00 m (the height bounds 1.2/2.2 m are outside the adult range the rigs frame).
subjects=(
  "default|shape:"
  "tmpl-small|shape:height=1.40,shoulder_width=0.75,hip_width=0.75,arm_length=0.8,leg_length=0.8,torso_girth=0.75,belly=0.5,arm_girth=0.7,leg_girth=0.7,head_size=1.2"
  "tmpl-large|shape:height=2.00,shoulder_width=1.3,hip_width=1.35,arm_length=1.2,leg_length=1.2,torso_girth=1.4,belly=2.0,arm_girth=1.4,leg_girth=1.4,head_size=0.8"
  "mh-f150|mh:asian-female-young@1.50"
  "mh-f165|mh:universal-female-young-minmuscle-maxweight@1.65"
  "mh-m180|mh:african-male-young@1.80"
  "mh-m195|mh:universal-male-young-minmuscle-minweight:0.8+caucasian-male-old:0.3@1.95"
)
# Rigs: name | per camera az:dist:height:look_h separated by '/': azimuth (deg, 0 = +z), horizontal
# distance to the centre (m), camera height (m), height of the point it looks at (m, above the
# centre); cam0 on the subject's +x side (azimuth > 0) as in builtin:two-kinect. All Kinect v1 intrinsics (640x480, f = 580). "base" is the two-Kinect rig
# (builtin:two-kinect: 90 deg apart, 2.5 m, 1.0 m high, looking at the subject's centre).
rigs=(
  "base|45:2.5:1.0:1.0/-45:2.5:1.0:1.0"
  "a60|30:2.5:1.0:1.0/-30:2.5:1.0:1.0"
  "a120|60:2.8:1.3:1.0/-60:2.8:1.3:1.0"
  "a180|90:2.6:0.8:1.0/-90:2.6:0.8:1.0"
  "far|45:3.5:1.2:1.0/-45:3.5:1.2:1.0"
  "high|45:2.5:1.8:1.0/-45:2.5:1.8:1.0"
  "near-low|45:2.5:1.0:1.0/-45:1.8:0.6:1.0"
  "tilt-down|45:2.5:1.0:1.0/-45:2.5:1.8:0.6"
)
# Motions: name | motion | start | frames. Windows of the CMU clips by bench/clip_windows.py
# --frames 75 (the least horizontal root excursion among the windows of at least median activity;
# the metres are the root's largest distance from the centre after --center, computed from the
# BVH): cc_005_04 207 (0.08 m), cc_005_05 23 (0.11), cc_005_06 15 (0.60), cc_005_08 106 (0.31),
# cc_005_12 94 (0.02), cc_005_18 167 (0.01), cc_002_07 365 (0.02), cc_002_10 481 (0.01).
# cc_005_*: dance; cc_002_07 swordplay; cc_002_10 wash self. builtin:swing is the gentle one.
motions=(
  "swing|builtin:swing|0"
  "cc_002_07|$cmu/cc_002_07.bvh|365"
  "cc_002_10|$cmu/cc_002_10.bvh|481"
  "cc_005_04|$cmu/cc_005_04.bvh|207"
  "cc_005_05|$cmu/cc_005_05.bvh|23"
  "cc_005_06|$cmu/cc_005_06.bvh|15"
  "cc_005_08|$cmu/cc_005_08.bvh|106"
  "cc_005_12|$cmu/cc_005_12.bvh|94"
  "cc_005_18|$cmu/cc_005_18.bvh|167"
)
# Cells: name | axis | subject | rig | motion. The base: default / base / cc_002_07.
cells=(
  "base|base|default|base|cc_002_07"
  "subj-tmpl-small|subjects|tmpl-small|base|cc_002_07"
  "subj-tmpl-large|subjects|tmpl-large|base|cc_002_07"
  "subj-mh-f150|subjects|mh-f150|base|cc_002_07"
  "subj-mh-f165|subjects|mh-f165|base|cc_002_07"
  "subj-mh-m180|subjects|mh-m180|base|cc_002_07"
  "subj-mh-m195|subjects|mh-m195|base|cc_002_07"
  "rig-a60|rigs|default|a60|cc_002_07"
  "rig-a120|rigs|default|a120|cc_002_07"
  "rig-a180|rigs|default|a180|cc_002_07"
  "rig-far|rigs|default|far|cc_002_07"
  "rig-high|rigs|default|high|cc_002_07"
  "rig-near-low|rigs|default|near-low|cc_002_07"
  "rig-tilt-down|rigs|default|tilt-down|cc_002_07"
  "mot-swing|motions|default|base|swing"
  "mot-cc_002_10|motions|default|base|cc_002_10"
  "mot-cc_005_04|motions|default|base|cc_005_04"
  "mot-cc_005_05|motions|default|base|cc_005_05"
  "mot-cc_005_06|motions|default|base|cc_005_06"
  "mot-cc_005_08|motions|default|base|cc_005_08"
  "mot-cc_005_12|motions|default|base|cc_005_12"
  "mot-cc_005_18|motions|default|base|cc_005_18"
  "hard-large-nearlow-05_06|combined|tmpl-large|near-low|cc_005_06"
  "hard-small-a180-05_18|combined|tmpl-small|a180|cc_005_18"
  "hard-mh195-tilt-05_05|combined|mh-m195|tilt-down|cc_005_05"
)

lookup() {  # lookup NAME ENTRY... -> the entry's fields after the name
  local name=$1 entry
  shift
  for entry in "$@"; do
    if [ "${entry%%|*}" = "$name" ]; then
      echo "${entry#*|}"
      return 0
    fi
  done
  return 1
}

log() { echo "[$(date -u +%H:%M:%S)] $*" >&2; }

# Runs a command, its output in LOG, the wall seconds in LOG.seconds and the exit code in
# LOG.rc; returns the exit code.
timed() {
  local logfile=$1
  shift
  local start end rc=0
  start=$(date +%s.%N)
  "$@" >"$logfile" 2>&1 || rc=$?
  end=$(date +%s.%N)
  echo "$start $end" | awk '{printf "%.1f\n", $2 - $1}' >"$logfile.seconds"
  echo "$rc" >"$logfile.rc"
  return "$rc"
}

# The body folder of a subject (built once, kept while its spec is unchanged).
make_subject() {
  local name=$1 spec dir
  spec=$(lookup "$name" "${subjects[@]}") || { log "no subject $name"; return 1; }
  dir=$BENCH_DIR/subjects/$name
  if [ -f "$dir/spec.txt" ] && [ "$(cat "$dir/spec.txt")" = "$spec" ] && [ -f "$dir/body/skeleton.yaml" ]; then
    return 0
  fi
  rm -rf "$dir"
  mkdir -p "$dir"
  case $spec in
    shape:*)
      local shape=${spec#shape:}
      local args=(export builtin:default --out "$dir/body")
      [ -n "$shape" ] && args+=(--shape "$shape")
      timed "$dir/body.log" "$BIN/mocap-body" "${args[@]}" || { log "subject $name: mocap-body failed"; return 1; }
      ;;
    mh:*)
      local rest=${spec#mh:} targets height target_args=() t
      targets=${rest%@*}
      height=${rest##*@}
      IFS='+' read -r -a list <<<"$targets"
      for t in "${list[@]}"; do
        local file=${t%%:*} weight=""
        [ "$file" != "$t" ] && weight=":${t#*:}"
        target_args+=(--target "$mh/targets/$file.target$weight")
      done
      timed "$dir/body.log" "$BIN/mocap-body" import-makehuman "$mh" "${target_args[@]}" \
        --height "$height" --out "$dir/body" || { log "subject $name: import-makehuman failed: $(tail -1 "$dir/body.log")"; return 1; }
      ;;
  esac
  echo "$spec" >"$dir/spec.txt"
}

# The subject's scan: a scan-pose capture (builtin:two-kinect rig, kinect-v1 noise, SCAN_FRAMES
# frames, 0 = all 241) and mocap-scan SCAN_ARGS (kept while both are unchanged).
scan_subject() {
  local name=$1 dir=$BENCH_DIR/subjects/$1
  local scan_spec="frames=$SCAN_FRAMES args=$SCAN_ARGS"
  if [ -f "$dir/scan.log.rc" ] && [ "$(cat "$dir/scan_spec.txt" 2>/dev/null)" = "$scan_spec" ]; then
    return 0
  fi
  rm -rf "$dir/scan_seq" "$dir/scanned" "$dir"/scan.log* "$dir"/scan_synth.log*
  echo "$scan_spec" >"$dir/scan_spec.txt"
  log "scan $name"
  if ! timed "$dir/scan_synth.log" "$BIN/mocap-synth" --subject "$dir/body" --motion builtin:scan-pose \
      --frames "$SCAN_FRAMES" --noise kinect-v1 --seed 11 --threads 1 --out "$dir/scan_seq"; then
    log "subject $name: scan synth failed: $(tail -1 "$dir/scan_synth.log")"
    echo 1 >"$dir/scan.log.rc"
    return 0
  fi
  # shellcheck disable=SC2086  # SCAN_ARGS is a word list on purpose
  timed "$dir/scan.log" "$BIN/mocap-scan" "$dir/scan_seq" --out "$dir/scanned" --threads 1 $SCAN_ARGS ||
    log "subject $name: mocap-scan failed: $(tail -1 "$dir/scan.log")"
  return 0
}

# A tracking run with TRACK_ARGS into OUT (kept while TRACK_ARGS is the same): mocap-track, then
# mocap-eval --align rigid (a self-calibrated rig fixes its own world) into OUT/eval.json.
# KEY (default TRACK_ARGS) identifies the run's inputs besides the sequence.
track_and_eval() {
  local seq=$1 body=$2 out=$3 key=${4:-$TRACK_ARGS}
  if [ -f "$out/done" ] && [ "$(cat "$out/key.txt" 2>/dev/null)" = "$key" ]; then
    return 0
  fi
  rm -rf "$out"
  mkdir -p "$out"
  echo "$key" >"$out/key.txt"
  # shellcheck disable=SC2086  # TRACK_ARGS is a word list on purpose
  if timed "$out/track.log" "$BIN/mocap-track" "$seq" --body "$body" --init auto --threads 1 \
      --out "$out/result" $TRACK_ARGS; then
    timed "$out/eval.log" "$BIN/mocap-eval" --result "$out/result" --truth "$seq" --align rigid \
      --json "$out/eval.json" || true
  else
    log "$(basename "$(dirname "$out")"): mocap-track failed: $(tail -1 "$out/track.log")"
  fi
  touch "$out/done"
}

run_cell() {
  local cell=$1 fields axis subject rig motion rig_spec motion_fields motion_spec start dir spec
  fields=$(lookup "$cell" "${cells[@]}") || { log "no cell $cell"; return 1; }
  IFS='|' read -r axis subject rig motion <<<"$fields"
  rig_spec=$(lookup "$rig" "${rigs[@]}")
  motion_fields=$(lookup "$motion" "${motions[@]}")
  IFS='|' read -r motion_spec start <<<"$motion_fields"
  dir=$BENCH_DIR/cells/$cell
  # The sequence's key (tracking runs are keyed by TRACK_ARGS on their own).
  spec="subject=$subject:$(lookup "$subject" "${subjects[@]}") rig=$rig:$rig_spec motion=$motion:${motion_spec#"$DATA"/} start=$start frames=$FRAMES"
  if [ -f "$dir/cell.txt" ] && [ "$(cat "$dir/cell.txt")" != "$spec" ]; then
    log "$cell: spec changed, redone"
    rm -rf "$dir"
  fi
  mkdir -p "$dir"
  local body=$BENCH_DIR/subjects/$subject/body
  if ! make_subject "$subject"; then
    echo "subject" >"$dir/failed"
    return 0
  fi
  # 1. The sequence.
  if [ ! -f "$dir/seq/truth/joints.csv" ]; then
    rm -rf "$dir/seq" "$dir/true" "$dir/calib" "$dir/pipeline"
    python3 "$report" rig "$rig_spec" >"$dir/rig.yaml"
    log "$cell: synth ($subject, $rig, $motion from $start)"
    if ! timed "$dir/synth.log" "$BIN/mocap-synth" --subject "$body" --rig "$dir/rig.yaml" \
        --motion "$motion_spec" --center --start "$start" --frames "$FRAMES" --noise kinect-v1 \
        --seed 1 --threads 1 --out "$dir/seq"; then
      log "$cell: mocap-synth failed: $(tail -1 "$dir/synth.log")"
      echo "synth" >"$dir/failed"
      return 0
    fi
  fi
  echo "$spec" >"$dir/cell.txt"
  rm -f "$dir/failed"
  # 2. True body, true rig.
  log "$cell: track (true body, true rig)"
  track_and_eval "$dir/seq" "$body" "$dir/true"
  [ "$PIPELINE" = full ] || return 0
  # 3. The pipeline: the subject's scan, mocap-calibrate on the sequence, tracking with both.
  local scanned=$BENCH_DIR/subjects/$subject/scanned c=$dir/calib
  scan_subject "$subject"
  if [ ! -f "$c/calibrate.log.rc" ]; then
    rm -rf "$c"
    mkdir -p "$c"
    log "$cell: calibrate"
    timed "$c/calibrate.log" "$BIN/mocap-calibrate" "$dir/seq" --out "$c/calibrated.yaml" ||
      log "$cell: mocap-calibrate failed: $(tail -1 "$c/calibrate.log")"
  fi
  local use_body=$scanned body_note=scanned rig_note=calibrated
  [ -f "$scanned/skeleton.yaml" ] || { use_body=$body; body_note=true-body-fallback; }
  if [ "$(cat "$c/calibrate.log.rc")" != 0 ] || [ ! -f "$c/calibrated.yaml" ]; then
    rig_note=true-rig-fallback
  fi
  # mocap-track refuses --rig for a sequence folder, so the user's way is a copy of the folder
  # with the calibrated rig.yaml (here: links to the frames and the truth).
  local pseq=$c/seq entry
  if [ ! -f "$pseq/rig.yaml" ]; then
    mkdir -p "$pseq"
    for entry in "$dir/seq"/*; do
      [ "$(basename "$entry")" = rig.yaml ] || ln -sfn "$entry" "$pseq/"
    done
    if [ $rig_note = calibrated ]; then cp "$c/calibrated.yaml" "$pseq/rig.yaml"; else cp "$dir/seq/rig.yaml" "$pseq/rig.yaml"; fi
  fi
  log "$cell: track ($body_note body, $rig_note rig)"
  track_and_eval "$pseq" "$use_body" "$dir/pipeline" \
    "$TRACK_ARGS|scan $(cat "$BENCH_DIR/subjects/$subject/scan_spec.txt")|body=$body_note rig=$rig_note"
  echo "body=$body_note rig=$rig_note" >"$dir/pipeline/notes.txt"
}

all_cells() { local c; for c in "${cells[@]}"; do echo "${c%%|*}"; done; }

case ${1:-} in
  --list) all_cells; exit 0 ;;
  --cell) run_cell "$2"; exit 0 ;;
  --scan) make_subject "$2" && scan_subject "$2"; exit 0 ;;
  "") ;;
  *) echo "usage: bench/robustness.sh [--list]" >&2; exit 2 ;;
esac

for tool in mocap-synth mocap-track mocap-eval mocap-calibrate mocap-scan mocap-body; do
  [ -x "$BIN/$tool" ] || { echo "robustness: $BIN/$tool missing (build first: scripts/setup)" >&2; exit 1; }
done
[ -d "$cmu" ] || { echo "robustness: $cmu missing (the CMU clips of ../shared/data)" >&2; exit 1; }
case $PIPELINE in full|truth) ;; *) echo "robustness: PIPELINE must be full or truth" >&2; exit 2 ;; esac
selected=${CELLS:-$(all_cells | tr '\n' ' ')}
for c in $selected; do lookup "$c" "${cells[@]}" >/dev/null || { echo "robustness: no cell $c (--list)" >&2; exit 2; }; done
mkdir -p "$BENCH_DIR"
run_start=$(date +%s)
log "cells: $selected (JOBS=$jobs, FRAMES=$FRAMES, PIPELINE=$PIPELINE, TRACK_ARGS='$TRACK_ARGS')"
if [ "$PIPELINE" = full ]; then
  # The subjects' scans first (shared by the cells of a subject).
  needed=$(for c in $selected; do f=$(lookup "$c" "${cells[@]}"); IFS='|' read -r _ s _ _ <<<"$f"; echo "$s"; done | sort -u)
  printf '%s\n' $needed | xargs -P "$jobs" -I{} "$self" --scan {}
fi
printf '%s\n' $selected | xargs -P "$jobs" -I{} "$self" --cell {}
run_end=$(date +%s)
log "cells done in $((run_end - run_start)) s"
echo "$((run_end - run_start))" >"$BENCH_DIR/last_run_seconds"
# Every invocation: start, end (UTC), wall seconds, PIPELINE, JOBS, the cells asked for.
echo "$(date -u -d "@$run_start" +%FT%TZ) $(date -u -d "@$run_end" +%FT%TZ) $((run_end - run_start)) $PIPELINE $jobs $(echo $selected | wc -w) $(echo $selected | tr ' ' ',')" >>"$BENCH_DIR/runs.txt"

{
  echo "# name|axis|subject|subject spec|rig|rig spec|motion|motion spec|start"
  for c in $(all_cells); do
    IFS='|' read -r axis subject rig motion <<<"$(lookup "$c" "${cells[@]}")"
    IFS='|' read -r motion_spec start <<<"$(lookup "$motion" "${motions[@]}")"
    echo "$c|$axis|$subject|$(lookup "$subject" "${subjects[@]}")|$rig|$(lookup "$rig" "${rigs[@]}")|$motion|${motion_spec#"$DATA"/}|$start"
  done
} >"$BENCH_DIR/cells.txt"
# shellcheck disable=SC2086
python3 "$report" report --bench-dir "$BENCH_DIR" --cells "$BENCH_DIR/cells.txt" --frames "$FRAMES" \
  --pipeline "$PIPELINE" ${results_md:+--out "$results_md"} \
  --commit "$(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo unknown)" ${REPORT_ARGS:-}
