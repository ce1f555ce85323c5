#!/usr/bin/env python3
"""Helpers of bench/robustness.sh (python3 standard library only).

  robustness_report.py rig "AZ:DIST:HEIGHT:LOOK_H/..."   a rig.yaml on stdout (one camera per
      '/'-separated spec: azimuth in degrees about +Y with 0 = +z, horizontal distance to the
      centre in m, camera height in m, height of the point on the centre's vertical it looks at)
  robustness_report.py report --bench-dir DIR --cells CELLS.txt [--out FILE.md] [--json FILE]
      the tables of docs/robustness.md from the cells' outputs (missing cells are listed as such)
"""
import argparse
import datetime
import json
import math
import os
import re
import statistics
import sys

# ----------------------------------------------------------------------------------------------
# Rigs


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def normalised(a):
    n = math.sqrt(sum(x * x for x in a))
    return [x / n for x in a]


def write_rig(spec, out=sys.stdout):
    """Kinect v1 cameras looking at points on the vertical through the origin (DESIGN.md §5)."""
    out.write("fps: 30\ncameras:\n")
    for k, cam in enumerate(spec.split("/")):
        azimuth, distance, height, look = (float(x) for x in cam.split(":"))
        a = math.radians(azimuth)
        c = [distance * math.sin(a), height, distance * math.cos(a)]
        z = normalised([-c[0], look - c[1], -c[2]])       # optical axis (OpenCV: z forward)
        x = normalised(cross(z, [0.0, 1.0, 0.0]))          # x right (horizontal)
        y = cross(z, x)                                    # y down
        out.write(f"  - name: cam{k}\n"
                  "    depth: {width: 640, height: 480, fx: 580, fy: 580, cx: 319.5, cy: 239.5, "
                  "distortion: [0, 0, 0, 0, 0], scale: 0.001}\n"
                  "    color: {registered: true}\n"
                  "    world_from_camera:\n")
        for r in range(3):
            out.write(f"      - [{x[r]!r}, {y[r]!r}, {z[r]!r}, {c[r]!r}]\n")
        out.write("      - [0, 0, 0, 1]\n")


NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def read_rig_poses(path):
    """{camera name: 4x4 world_from_camera} of a rig.yaml (the 16 numbers after the key)."""
    text = open(path).read()
    poses = {}
    names = [(m.start(), m.group(1)) for m in re.finditer(r"name:\s*['\"]?([A-Za-z0-9_.-]+)", text)]
    for m in re.finditer(r"world_from_camera:", text):
        numbers = [float(v) for v in re.findall(NUMBER, text[m.end():m.end() + 2000])[:16]]
        if len(numbers) < 16:
            continue
        name = None
        for pos, n in names:
            if pos < m.start():
                name = n
        poses[name] = [numbers[4 * r:4 * r + 4] for r in range(4)]
    return poses


def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def inv(a):
    r = [[a[j][i] for j in range(3)] for i in range(3)]
    t = [a[i][3] for i in range(3)]
    return [r[i] + [-sum(r[i][k] * t[k] for k in range(3))] for i in range(3)] + [[0, 0, 0, 1]]


def rot_angle_deg(a):
    c = (a[0][0] + a[1][1] + a[2][2] - 1) / 2
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def calibration_error(true_rig, calibrated_rig):
    """Worst over the cameras after the first: rotation (deg) and translation (mm) of the camera
    relative to the first one (reference_from_camera), calibrated against true. The calibrated
    rig's world (floor + the person's first heading) differs from the true one, so only the
    relative poses are compared, as bench/calibration_results.sh does."""
    t, c = read_rig_poses(true_rig), read_rig_poses(calibrated_rig)
    names = list(t)
    if len(names) < 2 or any(n not in c for n in names):
        return None, None
    worst_deg = worst_mm = 0.0
    for n in names[1:]:
        rt = mul(inv(t[names[0]]), t[n])
        rc = mul(inv(c[names[0]]), c[n])
        worst_deg = max(worst_deg, rot_angle_deg(mul(inv(rt), rc)))
        worst_mm = max(worst_mm, 1000 * math.dist([rt[i][3] for i in range(3)],
                                                  [rc[i][3] for i in range(3)]))
    return worst_deg, worst_mm


# ----------------------------------------------------------------------------------------------
# Cells


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def read_text(path, default=None):
    try:
        with open(path) as f:
            return f.read().strip()
    except OSError:
        return default


def last_line(path):
    text = read_text(path, "")
    lines = [l for l in text.splitlines() if l.strip()]
    return lines[-1] if lines else ""


def read_joints(path):
    """{frame: {joint: (x, y, z)}} of a joints.csv (frame,time,joint,x,y,z[,confidence])."""
    frames = {}
    with open(path) as f:
        header = f.readline().strip().split(",")
        col = {h: i for i, h in enumerate(header)}
        for line in f:
            v = line.strip().split(",")
            frames.setdefault(int(v[col["frame"]]), {})[v[col["joint"]]] = (
                float(v[col["x"]]), float(v[col["y"]]), float(v[col["z"]]))
    return frames


def root_excursion(seq):
    """Largest horizontal distance (m) of the truth pelvis (mid-hips) from the rig's centre."""
    try:
        frames = read_joints(os.path.join(seq, "truth", "joints.csv"))
    except (OSError, KeyError, ValueError, IndexError):
        return None
    dists = [math.hypot((j["left_hip"][0] + j["right_hip"][0]) / 2,
                        (j["left_hip"][2] + j["right_hip"][2]) / 2)
             for j in frames.values() if "left_hip" in j and "right_hip" in j]
    return max(dists) if dists else None


LIMB_ENDS = ("left_wrist", "right_wrist", "left_ankle", "right_ankle")


def limb_off_pct(result_joints, truth_joints, alignment, threshold_m=0.10):
    """Share (%) of the result's frames in which a wrist or an ankle lies farther than
    threshold_m from the truth, after mocap-eval's alignment (truth_from_result, 4x4): a limb
    lost by the truth's measure, whatever the tracker's own lost-limb flag says."""
    try:
        result = read_joints(result_joints)
        truth = read_joints(truth_joints)
    except (OSError, KeyError, ValueError, IndexError):
        return None
    m = alignment or [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    frames = off = 0
    for frame, joints in result.items():
        if frame not in truth:
            continue
        frames += 1
        for name in LIMB_ENDS:
            x = joints.get(name)
            t = truth[frame].get(name)
            if x is None or t is None:
                continue
            y = [m[i][0] * x[0] + m[i][1] * x[1] + m[i][2] * x[2] + m[i][3] for i in range(3)]
            if math.dist(y, t) > threshold_m:
                off += 1
                break
    return 100.0 * off / frames if frames else None


def run_metrics(run_dir, seq=None):
    """The numbers of one tracking run (OUT of track_and_eval), or a failure string."""
    if not os.path.exists(os.path.join(run_dir, "done")):
        return {"status": "not run"}
    ev = load_json(os.path.join(run_dir, "eval.json"))
    su = load_json(os.path.join(run_dir, "result", "summary.json"))
    if su is None:
        return {"status": "track failed: " + last_line(os.path.join(run_dir, "track.log"))[:120]}
    if ev is None:
        return {"status": "eval failed: " + last_line(os.path.join(run_dir, "eval.log"))[:120]}
    if su.get("format") not in (None, "mocap-result") or ev.get("format") not in (None, "mocap-eval"):
        return {"status": "unexpected format markers"}
    frames = su.get("frames") or ev.get("frames") or 0
    pct = lambda key: 100.0 * len(su.get(key, []) or []) / frames if frames else None
    ms = su.get("ms_per_frame") or {}
    return {
        "status": "ok",
        "frames": frames,
        "raw_mm": ev.get("mpjpe_mm"),
        "offset_corrected_mm": ev.get("mpjpe_offset_corrected_mm"),
        "pck10": ev.get("pck10"),
        "lost_limb_pct": pct("lost_limb_frames"),
        "limb_off_pct": (limb_off_pct(os.path.join(run_dir, "result", "joints.csv"),
                                      os.path.join(seq, "truth", "joints.csv"),
                                      ev.get("alignment"))
                         if seq else None),
        "reinit_pct": pct("reinit_frames"),
        "failed_pct": pct("failed_frames"),
        # Over all the frames the tracker ran on: those with joints and those it skipped.
        "skipped_pct": (100.0 * len(su.get("skipped_frames", []) or []) /
                        (frames + len(su.get("skipped_frames", []) or []))
                        if frames else None),
        "ms_median": ms.get("median"),
        "per_joint_mm": ev.get("per_joint_mm"),
        "track_seconds": float(read_text(os.path.join(run_dir, "track.log.seconds"), "nan")),
    }


def cell_metrics(bench, name):
    d = os.path.join(bench, "cells", name)
    out = {"name": name}
    if not os.path.isdir(d):
        out["status"] = "not run"
        return out
    failed = read_text(os.path.join(d, "failed"))
    if failed:
        log = {"synth": os.path.join(d, "synth.log")}.get(failed, "")
        out["status"] = f"{failed} failed" + (": " + last_line(log)[:120] if log else "")
        return out
    out["status"] = "ok"
    out["excursion_m"] = root_excursion(os.path.join(d, "seq"))
    out["synth_seconds"] = float(read_text(os.path.join(d, "synth.log.seconds"), "nan"))
    out["true"] = run_metrics(os.path.join(d, "true"), os.path.join(d, "seq"))
    c = os.path.join(d, "calib")
    rc = read_text(os.path.join(c, "calibrate.log.rc"))
    if rc is None:
        out["calibration"] = {"status": "not run"}
    elif rc == "0" and os.path.exists(os.path.join(c, "calibrated.yaml")):
        deg, mm = calibration_error(os.path.join(d, "seq", "rig.yaml"),
                                    os.path.join(c, "calibrated.yaml"))
        out["calibration"] = {"status": "ok", "rot_deg": deg, "trans_mm": mm,
                              "seconds": float(read_text(os.path.join(c, "calibrate.log.seconds"), "nan"))}
    else:
        out["calibration"] = {"status": "failed", "reason": last_line(os.path.join(c, "calibrate.log"))[:160],
                              "seconds": float(read_text(os.path.join(c, "calibrate.log.seconds"), "nan"))}
    if os.path.exists(os.path.join(d, "pipeline", "done")):
        out["pipeline"] = run_metrics(os.path.join(d, "pipeline"), os.path.join(d, "seq"))
        out["pipeline"]["notes"] = read_text(os.path.join(d, "pipeline", "notes.txt"), "")
    else:
        out["pipeline"] = {"status": "not run"}
    return out


def subject_scan(bench, subject):
    d = os.path.join(bench, "subjects", subject)
    rc = read_text(os.path.join(d, "scan.log.rc"))
    if rc is None:
        return {"status": "not run"}
    seconds = read_text(os.path.join(d, "scan.log.seconds"))
    if rc == "0" and os.path.exists(os.path.join(d, "scanned", "skeleton.yaml")):
        shape = ""
        for line in read_text(os.path.join(d, "scan.log"), "").splitlines():
            if line.startswith("shape:"):
                shape = line.split()[1] if len(line.split()) > 1 else ""
        return {"status": "ok", "seconds": float(seconds or "nan"), "shape": shape}
    log = os.path.join(d, "scan.log") if os.path.exists(os.path.join(d, "scan.log")) else \
        os.path.join(d, "scan_synth.log")
    return {"status": "failed", "reason": last_line(log)[:160]}


# ----------------------------------------------------------------------------------------------
# Report


def fmt(v, digits=1):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v:.{digits}f}"


def mean(xs):
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    return statistics.mean(xs) if xs else None


def median(xs):
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    return statistics.median(xs) if xs else None


def run_cols(r):
    if r.get("status") != "ok":
        return ["**" + r.get("status", "?").replace("|", "/") + "**"] + ["—"] * 6
    reinit = fmt(r["reinit_pct"])
    if r.get("skipped_pct"):  # frames without joints are not in the errors: say how many
        reinit += f" (skipped {fmt(r['skipped_pct'])})"
    return [fmt(r["raw_mm"]), fmt(r["offset_corrected_mm"]), fmt(r["pck10"], 3),
            fmt(r["lost_limb_pct"]), fmt(r.get("limb_off_pct")), reinit, fmt(r["ms_median"], 0)]


def calib_cols(c):
    cal = c.get("calibration", {})
    if cal.get("status") == "ok":
        return [fmt(cal["rot_deg"], 2), fmt(cal["trans_mm"]), "ok"]
    if cal.get("status") == "failed":
        return ["—", "—", "**FAILED** (true rig used)"]
    return ["—", "—", cal.get("status", "—")]


def pipeline_note(c):
    p = c.get("pipeline", {})
    notes = p.get("notes", "")
    marks = []
    if "true-body-fallback" in notes:
        marks.append("scan failed: true body")
    if "true-rig-fallback" in notes:
        marks.append("true rig")
    return ", ".join(marks)


def axis_table(cells, label_key):
    head = ("| cell | " + label_key + " | root max (m) | raw mm | offset-corr. mm | PCK@10 | lost limb % | limb off % | re-init % | ms/frame |"
            " raw mm | offset-corr. mm | PCK@10 | lost limb % | limb off % | re-init % | ms/frame | calib. rot ° | calib. trans mm | calibration |")
    lines = [head, "|---|---|---|" + "---|" * 17]
    for c in cells:
        label = c.get("label", "")
        if c.get("status") != "ok":
            lines.append(f"| {c['name']} | {label} | **{c.get('status')}** |" + " — |" * 17)
            continue
        true = run_cols(c["true"])
        pipe = run_cols(c["pipeline"]) if c["pipeline"].get("status") != "not run" else ["not run"] + ["—"] * 6
        note = pipeline_note(c)
        if note and pipe[0] != "—":
            pipe[0] += f" ({note})"
        lines.append(f"| {c['name']} | {label} | {fmt(c.get('excursion_m'), 2)} | " +
                     " | ".join(true + pipe + calib_cols(c)) + " |")
    return lines


def summary_row(name, cells):
    ok_t = [c["true"] for c in cells if c.get("status") == "ok" and c["true"].get("status") == "ok"]
    ok_p = [c["pipeline"] for c in cells if c.get("status") == "ok" and c["pipeline"].get("status") == "ok"]
    cal = [c["calibration"] for c in cells if c.get("status") == "ok" and c.get("calibration", {}).get("status") in ("ok", "failed")]
    cal_ok = [x for x in cal if x["status"] == "ok"]
    worst = max(ok_t, key=lambda r: r["raw_mm"], default=None)
    worst_name = next((c["name"] for c in cells if c.get("status") == "ok" and c["true"] is worst), "—")
    worst_p = max(ok_p, key=lambda r: r["raw_mm"], default=None)
    worst_p_name = next((c["name"] for c in cells if c.get("status") == "ok" and c["pipeline"] is worst_p), "—")
    not_ok = len(cells) - len(ok_t)
    return (f"| {name} | {len(cells)} ({not_ok} not tracked) | {fmt(mean(r['raw_mm'] for r in ok_t))} | "
            f"{fmt(median(r['raw_mm'] for r in ok_t))} | "
            f"{fmt(mean(r['offset_corrected_mm'] for r in ok_t))} | {fmt(mean(r['pck10'] for r in ok_t), 3)} | "
            f"{fmt(mean(r['lost_limb_pct'] for r in ok_t))} | {fmt(mean(r.get('limb_off_pct') for r in ok_t))} | "
            f"{fmt(mean(r['reinit_pct'] for r in ok_t))} | "
            f"{worst_name} ({fmt(worst['raw_mm']) if worst else '—'}) | "
            f"{len(ok_p)} | {fmt(mean(r['raw_mm'] for r in ok_p))} | {fmt(median(r['raw_mm'] for r in ok_p))} | "
            f"{fmt(mean(r['offset_corrected_mm'] for r in ok_p))} | "
            f"{fmt(mean(r['lost_limb_pct'] for r in ok_p))} | {fmt(mean(r.get('limb_off_pct') for r in ok_p))} | "
            f"{fmt(mean(r['reinit_pct'] for r in ok_p))} | "
            f"{worst_p_name} ({fmt(worst_p['raw_mm']) if worst_p else '—'}) | "
            f"{len(cal) - len(cal_ok)} / {len(cal)} | {fmt(mean(x['rot_deg'] for x in cal_ok), 2)} | "
            f"{fmt(mean(x['trans_mm'] for x in cal_ok))} |")


INTRO = """\
# Robustness bench

Generated by `bench/robustness.sh` (do not edit the tables by hand; the script's comments list
every subject, rig, motion window and cell). Each cell is the whole pipeline as a new user runs
it, on a synthetic sequence (`mocap-synth`, two Kinect v1 cameras with `kinect-v1` noise, seed 1,
{frames} frames at 30 fps) of one subject, rig and motion window. Two column sets per cell:

- **true body + true rig** (left): `mocap-track SEQ --body BODY --init auto --threads 1`, BODY the
  subject's true body folder, SEQ/rig.yaml the true rig. This isolates the tracker (pose
  detector initialisation, re-initialisation, lost limbs) from subject modelling and calibration.
- **pipeline** (right): the subject's scanned body (`mocap-synth --subject BODY --motion
  builtin:scan-pose`, 241 frames, the `builtin:two-kinect` rig, kinect-v1 noise, seed 11, then
  `mocap-scan` with its defaults; one scan per subject, shared by its cells), the rig from
  `mocap-calibrate SEQ` (defaults: each camera tracked alone, skeleton RANSAC, guarded ICP, floor
  and heading, refinement by tracking), then `mocap-track SEQ' --body SCANNED --init auto
  --threads 1`, where SEQ' is SEQ with the calibrated rig.yaml (`mocap-track --rig` is refused for
  a sequence folder, so a user copies the folder; the bench links the frames). When
  `mocap-calibrate` fails the failure is recorded (calibration column **FAILED**) and the cell is
  tracked with the true rig instead, marked "(true rig)"; a failed scan likewise falls back to
  the true body, marked.

Both sets are scored by `mocap-eval --result R --truth SEQ --align rigid --json` (one rigid
transform over all frames and joints first, since a calibrated rig has a world of its own; the
same for the true rig, so the two sets compare like for like).

How a cell is made: the subject's body folder (`mocap-body export builtin:default --shape ...`
or `mocap-body import-makehuman DATA/makehuman --target ... --height H`), the rig.yaml from the
rig table below (`robustness_report.py rig`), `mocap-synth --subject BODY --rig RIG.yaml --motion
CLIP --center --start S --frames {frames} --noise kinect-v1 --seed 1`. The CMU windows (start S)
come from `bench/clip_windows.py --frames 75`. It picks, among the windows of at least median
activity, the one whose root stays closest to the centre, from the BVH's root translation scaled
as mocap-synth scales it. The measured "root max" column agrees with its prediction.

Columns:
- **root max (m)**: largest horizontal distance of the true pelvis (mid-hips) from the rig's
  centre over the cell's frames (after `--center`), from `SEQ/truth/joints.csv`.
- **raw mm**: `mpjpe_mm` of mocap-eval, the mean over frames and the 15 evaluation joints of
  ‖estimate − truth‖.
- **offset-corr. mm**: `mpjpe_offset_corrected_mm` of mocap-eval (DESIGN.md §6): each joint's
  constant mean offset, expressed in the truth pelvis frame, is removed first (what is left when
  skeleton definitions differ, e.g. a scanned body's joint centres). mocap-eval reports it, so
  the report does not recompute it. It is not bounded by the raw error: when a joint is far off
  in some frames only (a lost arm), removing its mean offset moves the good frames off instead.
- **PCK@10**: `pck10`, the share of joint estimates within 10 cm.
- **lost limb %**: frames listed in `summary.json` `lost_limb_frames` over the frames tracked:
  the tracker's own flag.
- **limb off %**: the truth's measure of the same: frames in which a wrist or an ankle lies more
  than 10 cm from the truth (after mocap-eval's alignment), over the frames tracked
  (`robustness_report.py` `limb_off_pct`, from `result/joints.csv`, `SEQ/truth/joints.csv` and
  `eval.json`'s alignment). With a scanned body a wrist can sit 10 cm off by the joint
  definition alone (its joints against the subject's own rig), so in the pipeline columns it
  also counts joint placement.
- **re-init %**: frames in `reinit_frames` (re-initialised by the pose detector after a failed
  frame; the first frame's initialisation is not counted) over the frames tracked. "(skipped
  N)": the share of the frames the tracker ran on that it skipped (`skipped_frames`: nobody
  found, or a detection too poor to keep); they have no joints and are not in the errors.
- **ms/frame**: `summary.json` `ms_per_frame.median` (one thread; the machine was shared, see
  below, so treat it as indicative).
- **calib. rot ° / trans mm**: the calibrated rig against the true one: rotation angle and
  translation distance of cam1 relative to cam0 (worst over cameras after the first), as in
  `bench/calibration_results.sh`. **calibration**: ok, or FAILED (`mocap-calibrate` exited
  non-zero; its last line is listed under the tables).
"""


def main_report(args):
    rows = []
    with open(args.cells) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            name, axis, subject, subject_spec, rig, rig_spec, motion, motion_spec, start = \
                line.rstrip("\n").split("|")
            rows.append(dict(name=name, axis=axis, subject=subject, subject_spec=subject_spec,
                             rig=rig, rig_spec=rig_spec, motion=motion, motion_spec=motion_spec,
                             start=start))
    cells = []
    for r in rows:
        c = cell_metrics(args.bench_dir, r["name"])
        c.update({k: r[k] for k in ("axis", "subject", "rig", "motion")})
        cells.append(c)
    by_name = {c["name"]: c for c in cells}
    base = by_name.get("base")
    lines = [INTRO.format(frames=args.frames), ""]
    run_seconds = read_text(os.path.join(args.bench_dir, "last_run_seconds"))
    tool_seconds = 0.0
    for c in cells:
        if c.get("status") != "ok":
            continue
        for v in (c.get("synth_seconds"), c["true"].get("track_seconds"),
                  c.get("calibration", {}).get("seconds"), c["pipeline"].get("track_seconds")):
            if v is not None and math.isfinite(v):
                tool_seconds += v
    scans = {s: subject_scan(args.bench_dir, s) for s in dict.fromkeys(c["subject"] for c in cells)}
    scan_seconds = sum(s.get("seconds", 0) for s in scans.values() if s.get("status") == "ok")
    done = sum(1 for c in cells if c.get("status") == "ok" and c["true"].get("status") == "ok")
    wall_total = 0
    for line in (read_text(os.path.join(args.bench_dir, "runs.txt"), "") or "").splitlines():
        f = line.split()
        if len(f) >= 3 and f[2].isdigit():
            wall_total += int(f[2])
    lines += ["## Run", "",
              f"- Command: `{args.command}`",
              f"- Date: {args.date or datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}",
              f"- Machine: {os.uname().nodename}, {os.cpu_count()} cores "
              f"({args.machine_note})" if args.machine_note else
              f"- Machine: {os.uname().nodename}, {os.cpu_count()} cores",
              (f"- Wall time: {wall_total / 60:.1f} min over the invocations below" if wall_total else
               f"- Wall time of the last invocation: {run_seconds or '?'} s") + "; the tools' own times "
              f"summed over the cells (two jobs at a time): {tool_seconds / 60:.1f} min (synth, both tracking runs, "
              f"calibration) + {scan_seconds / 60:.1f} min of scans",
              f"- Cells tracked: {done} of {len(cells)}; pipeline: {args.pipeline}"
              + (f"; tools built from commit `{args.commit}`" if args.commit else ""), ""]
    runs = read_text(os.path.join(args.bench_dir, "runs.txt"), "")
    if runs:
        lines += ["Invocations that filled the cache (each skips what an earlier one made):", "",
                  "| start (UTC) | end (UTC) | wall s | PIPELINE | JOBS | cells |", "|---|---|---|---|---|---|"]
        for line in runs.splitlines():
            f = line.split()
            if len(f) >= 6:
                lines.append(f"| {f[0]} | {f[1]} | {f[2]} | {f[3]} | {f[4]} | {f[5]} |")
        lines.append("")
    # Overall and per-axis means.
    lines += ["## Summary per axis", "",
              "Means over the axis's cells (the base cell counts in every axis). Left: true body + "
              "true rig; right: the pipeline (scanned body, calibrated rig; \"pipeline cells\" is "
              "how many of the axis's cells have a pipeline run, those tracked with the true rig "
              "after a failed calibration included). \"worst\" is the cell with the highest raw "
              "error. The calibration means are over the calibrations that succeeded.", "",
              "| axis | cells | raw mm | median raw mm | offset-corr. mm | PCK@10 | lost limb % | limb off % | re-init % | worst (raw mm) |"
              " pipeline cells | pipeline raw mm | pipeline median raw mm | pipeline offset-corr. mm | pipeline lost limb % | pipeline limb off % | pipeline re-init % | pipeline worst (raw mm) |"
              " calibration failures | calib. rot ° | calib. trans mm |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    axes = [("subjects", "subject"), ("rigs", "rig"), ("motions", "motion"), ("combined", None)]
    for axis, _ in axes:
        group = [c for c in cells if c["axis"] == axis]
        if axis != "combined" and base:
            group = [base] + group
        if group:
            lines.append(summary_row(axis, group))
    lines.append(summary_row("**all cells**", cells))
    lines.append("")
    for axis, key in axes:
        group = [c for c in cells if c["axis"] == axis]
        if axis != "combined" and base:
            group = [base] + group
        if not group:
            continue
        for c in group:
            r = next(x for x in rows if x["name"] == c["name"])
            if key == "subject":
                c["label"] = f"`{r['subject']}`"
            elif key == "rig":
                c["label"] = f"`{r['rig']}` {r['rig_spec']}"
            elif key == "motion":
                c["label"] = f"`{r['motion']}` from {r['start']}"
            else:
                c["label"] = f"`{r['subject']}`, `{r['rig']}`, `{r['motion']}`"
        title = {"subjects": "Subjects (base rig, base motion)", "rigs": "Rigs (default subject, base motion)",
                 "motions": "Motions (default subject, base rig)",
                 "combined": "Combined hard cells"}[axis]
        lines += [f"## {title}", "",
                  "Columns 4–9: true body + true rig; 10–15: the pipeline (scanned body, calibrated rig).", ""]
        lines += axis_table(group, key or "subject, rig, motion")
        lines.append("")
    # Failures and notes.
    notes = []
    for c in cells:
        cal = c.get("calibration", {})
        if cal.get("status") == "failed":
            notes.append(f"- `{c['name']}`: mocap-calibrate failed: `{cal.get('reason', '')}`")
        for which in ("true", "pipeline"):
            r = c.get(which, {})
            if r.get("status") not in (None, "ok", "not run"):
                notes.append(f"- `{c['name']}` ({which}): {r['status']}")
        if c.get("status") not in ("ok", "not run"):
            notes.append(f"- `{c['name']}`: {c.get('status')}")
    not_run = [c["name"] for c in cells if c.get("status") == "not run" or
               (c.get("status") == "ok" and c["true"].get("status") == "not run")]
    lines += ["## Rigs", "",
              "Every camera Kinect v1 (640×480, f = 580 px, 57°×45° field of view), looking at a point "
              "on the vertical through the rig's centre; tilt = angle below the horizontal (negative: up).", "",
              "| rig | cameras (azimuth, distance, height, tilt) | angle between cam0 and cam1 |",
              "|---|---|---|"]
    seen = set()
    for r in rows:
        if r["rig"] in seen:
            continue
        seen.add(r["rig"])
        cams = []
        az = []
        for cam in r["rig_spec"].split("/"):
            a, dist, h, look = (float(x) for x in cam.split(":"))
            az.append(a)
            tilt = math.degrees(math.atan2(h - look, dist))
            cams.append(f"{a:+.0f}°, {dist:.1f} m, {h:.1f} m high, tilt {tilt:.0f}°")
        sep = abs(az[0] - az[1]) if len(az) > 1 else 0
        lines.append(f"| `{r['rig']}` | " + "; ".join(cams) + f" | {sep:.0f}° |")
    lines.append("")
    lines += ["## Subjects and scans", "",
              "| subject | body | scan | scan s | fitted height (scan) |", "|---|---|---|---|---|"]
    specs = {r["subject"]: r["subject_spec"] for r in rows}
    for s, scan in scans.items():
        spec = specs.get(s, "")
        if spec.startswith("shape:"):
            body = "builtin:default" + (f" `--shape {spec[6:]}`" if spec[6:] else "")
        else:
            rest = spec[3:]
            targets, height = rest.rsplit("@", 1)
            body = "import-makehuman " + " ".join(f"`--target {t}`" for t in targets.split("+")) + f" `--height {height}`"
        height = ""
        m = re.search(r"height=([0-9.]+)", scan.get("shape", ""))
        if m:
            height = f"{float(m.group(1)):.3f} m"
        status = scan.get("status")
        if status == "failed":
            status = f"**failed**: `{scan.get('reason', '')}`"
        lines.append(f"| `{s}` | {body} | {status} | {fmt(scan.get('seconds'), 0)} | {height} |")
    lines.append("")
    if notes:
        lines += ["## Failures", ""] + notes + [""]
    if not_run:
        lines += ["Cells not run (yet): " + ", ".join(f"`{n}`" for n in not_run) + ".", ""]
    text = "\n".join(lines) + "\n"
    if args.notes is None:
        args.notes = os.path.join(os.path.dirname(os.path.abspath(__file__)), "robustness_notes.md")
    if args.notes and os.path.exists(args.notes):
        text += "\n" + open(args.notes).read()
    if args.out:
        with open(args.out + ".tmp", "w") as f:
            f.write(text)
        os.replace(args.out + ".tmp", args.out)
        print("wrote " + args.out)
    else:
        sys.stdout.write(text)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"cells": cells, "scans": scans}, f, indent=1, default=str)


def compare_runs(bench_dirs, threshold_mm=0.5, out=sys.stdout):
    """Compares bench runs of the same cells (e.g. two builds, or one build from other start
    frames): per column a summary line per run, then every cell whose raw error moved by more
    than threshold_mm against the first run. Returns the summaries, per column, run by run."""
    names = sorted(n for n in os.listdir(os.path.join(bench_dirs[0], "cells"))
                   if os.path.isdir(os.path.join(bench_dirs[0], "cells", n)))
    runs = [{n: cell_metrics(d, n) for n in names} for d in bench_dirs]
    summaries = {}
    for column in ("true", "pipeline"):
        print(f"## {column}", file=out)
        print("| run | cells | mean raw mm | median raw mm | cells > 40 mm | cells > 20 mm | "
              "lost limb % | limb off % | re-init % | median ms/frame |", file=out)
        print("|---|---|---|---|---|---|---|---|---|---|", file=out)
        summaries[column] = []
        for d, run in zip(bench_dirs, runs):
            ok = [c[column] for c in run.values()
                  if c.get("status") == "ok" and c.get(column, {}).get("status") == "ok"]
            raw = [r["raw_mm"] for r in ok if r.get("raw_mm") is not None]
            summary = {
                "run": d, "cells": len(raw),
                "mean_mm": mean(raw), "median_mm": median(raw),
                "above_40": sum(x > 40 for x in raw), "above_20": sum(x > 20 for x in raw),
                "lost_limb_pct": mean(r["lost_limb_pct"] for r in ok),
                "limb_off_pct": mean(r.get("limb_off_pct") for r in ok),
                "reinit_pct": mean(r["reinit_pct"] for r in ok),
                "ms_median": median([r.get("ms_median") for r in ok]),
            }
            summaries[column].append(summary)
            print(f"| {d} | {summary['cells']} | {fmt(summary['mean_mm'])} | "
                  f"{fmt(summary['median_mm'])} | {summary['above_40']} | {summary['above_20']} | "
                  f"{fmt(summary['lost_limb_pct'])} | {fmt(summary['limb_off_pct'])} | "
                  f"{fmt(summary['reinit_pct'])} | {fmt(summary['ms_median'], 0)} |", file=out)
        for d, run in zip(bench_dirs[1:], runs[1:]):
            moved = []
            for n in names:
                a, b = runs[0][n].get(column, {}), run[n].get(column, {})
                if a.get("status") != "ok" or b.get("status") != "ok":
                    if a.get("status") != b.get("status"):
                        moved.append(f"{n} ({a.get('status')} -> {b.get('status')})")
                    continue
                if abs(a["raw_mm"] - b["raw_mm"]) > threshold_mm:
                    moved.append(f"{n} {fmt(a['raw_mm'])} -> {fmt(b['raw_mm'])} "
                                 f"(lost limb {fmt(a['lost_limb_pct'])} -> {fmt(b['lost_limb_pct'])} %)")
            print(f"\n{d} against {bench_dirs[0]}: {len(moved)} of {len(names)} cells moved by more "
                  f"than {threshold_mm} mm" + (":" if moved else "."), file=out)
            for m in moved:
                print(f"- {m}", file=out)
        print("", file=out)
    return summaries


def main():
    if len(sys.argv) >= 2 and sys.argv[1] == "compare":
        ap = argparse.ArgumentParser(
            description="compare bench runs of the same cells (the first is the reference)")
        ap.add_argument("mode", choices=["compare"])
        ap.add_argument("bench_dirs", nargs="+", metavar="BENCH_DIR")
        ap.add_argument("--threshold-mm", type=float, default=0.5,
                        help="list the cells whose raw error moved by more than this")
        args = ap.parse_args()
        if len(args.bench_dirs) < 2:
            raise SystemExit("robustness_report.py compare: give two or more BENCH_DIRs")
        for d in args.bench_dirs:
            if not os.path.isdir(os.path.join(d, "cells")):
                raise SystemExit(f"robustness_report.py compare: {d}: no cells/ folder (not a bench dir)")
        compare_runs(args.bench_dirs, args.threshold_mm)
        return
    if len(sys.argv) >= 2 and sys.argv[1] == "rig":
        if len(sys.argv) != 3:
            raise SystemExit("usage: robustness_report.py rig AZ:DIST:HEIGHT:LOOK_H/...")
        write_rig(sys.argv[2])
        return
    ap = argparse.ArgumentParser(description="tables of docs/robustness.md")
    ap.add_argument("mode", choices=["report"])
    ap.add_argument("--bench-dir", required=True)
    ap.add_argument("--cells", required=True)
    ap.add_argument("--frames", default="?")
    ap.add_argument("--pipeline", default="full")
    ap.add_argument("--out")
    ap.add_argument("--json")
    ap.add_argument("--notes", help="Markdown appended verbatim (measured observations; default "
                    "bench/robustness_notes.md when it exists, '' for none)")
    env = " ".join(f"{k}={os.environ[k]!r}" if " " in os.environ[k] or not os.environ[k] else f"{k}={os.environ[k]}"
                   for k in ("CELLS", "FRAMES", "PIPELINE", "TRACK_ARGS", "JOBS", "SCAN_FRAMES", "SCAN_ARGS")
                   if os.environ.get(k) not in (None, "") and
                   not (k, os.environ.get(k)) in (("FRAMES", "75"), ("PIPELINE", "full"), ("SCAN_FRAMES", "0")))
    ap.add_argument("--command", default=(env + " " if env else "") + "bench/robustness.sh")
    ap.add_argument("--date")
    ap.add_argument("--commit", default="")
    ap.add_argument("--machine-note", default="")
    main_report(ap.parse_args())


if __name__ == "__main__":
    main()
