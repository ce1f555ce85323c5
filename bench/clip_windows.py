#!/usr/bin/env python3
"""Picks a window of a BVH clip in which the person stays near the rig's centre.

bench/robustness.sh synthesises short windows of hard CMU clips. Some of them (the dance clips
cc_005_05/06/08/18) travel 2-3 m within 100 frames, so even with `mocap-synth --center` (which
centres the root's horizontal bounding box over the output frames, body/motion.cc
CenterMotionHorizontally) the person walks next to or out of a camera. This helper reads the
BVH root's translation and, for N output frames at FPS, scores every start frame S
(`mocap-synth --start S` counts frames of the retargeted motion, i.e. at 30 fps, docs/motion.md):

  excursion(S) = max over the window's frames of the horizontal distance of the root from the
                 centre of the window's horizontal bounding box (what --center puts on the
                 rig's target), converted to metres like mocap-synth does: the root translation
                 is scaled by our leg length over the source's (hip -> knee -> ankle from the
                 BVH offsets; docs/motion.md "Root translation"), our leg taken as LEG_M.
  activity(S)  = mean absolute change per output frame of all rotation channels (degrees).

The least excursion alone would pick the dullest part of a clip (standing still), so the window
is the one with the least excursion among those whose activity is at least the median activity
of all windows of the clip (ties: the earlier start); when that one still exceeds
--max-excursion (0.6 m), the least-excursion window of all. Prints one line per clip:

  NAME START FRAMES EXCURSION_M ACTIVITY_DEG   (and the clip's full-window excursion for reference)

  bench/clip_windows.py [--frames N] [--fps 30] [--leg 0.83] FILE.bvh ...

python3 standard library only.
"""
import argparse
import math
import os
import statistics
import sys


def read_bvh(path):
    """Returns (joints, channel_names_per_joint, frame_time, frames) of a BVH file."""
    with open(path) as f:
        text = f.read()
    head, _, motion = text.partition("MOTION")
    joints = []  # (name, offset, channels, parent)
    stack = []
    pending = None
    for raw in head.splitlines():
        tok = raw.split()
        if not tok:
            continue
        if tok[0] in ("ROOT", "JOINT"):
            pending = tok[1]
        elif tok[0] == "End":
            pending = (stack[-1] if stack else "") + "_end"
        elif tok[0] == "{":
            joints.append([pending, [0.0, 0.0, 0.0], [], stack[-1] if stack else None])
            stack.append(pending)
        elif tok[0] == "}":
            stack.pop()
        elif tok[0] == "OFFSET":
            joints[-1][1] = [float(x) for x in tok[1:4]]
        elif tok[0] == "CHANNELS":
            joints[-1][2] = tok[2:]
    lines = motion.strip().splitlines()
    frame_time = None
    rows = []
    for line in lines:
        if line.startswith("Frames:"):
            continue
        if line.startswith("Frame Time:"):
            frame_time = float(line.split(":")[1])
            continue
        if line.strip():
            rows.append([float(x) for x in line.split()])
    return joints, frame_time, rows


def leg_length(joints):
    """Source thigh + shank length (BVH units) from the offsets: the knee's and ankle's."""
    by_name = {j[0]: j for j in joints}
    candidates = [("CC_Base_L_Calf", "CC_Base_L_Foot"), ("LeftLeg", "LeftFoot"),
                  ("lknee", "lankle"), ("LeftKnee", "LeftAnkle"), ("lfemur", "ltibia")]
    for knee, ankle in candidates:
        if knee in by_name and ankle in by_name:
            return math.dist(by_name[knee][1], [0, 0, 0]) + math.dist(by_name[ankle][1], [0, 0, 0])
    raise SystemExit("clip_windows: no known knee/ankle joints (CC, mb, max names) in the BVH")


def root_path(joints, rows):
    """Root translation per frame (x, y, z in BVH units) and rotation-channel indices."""
    root = joints[0]
    channels = root[2]
    idx = {c: i for i, c in enumerate(channels)}
    path = []
    for r in rows:
        path.append([root[1][k] + (r[idx[a]] if a in idx else 0.0)
                     for k, a in enumerate(("Xposition", "Yposition", "Zposition"))])
    rot = []
    col = 0
    for j in joints:
        for c in j[2]:
            if c.endswith("rotation"):
                rot.append(col)
            col += 1
    return path, rot


def windows(path_bvh, frames, fps, leg_m):
    joints, frame_time, rows = read_bvh(path_bvh)
    scale = leg_m / leg_length(joints)
    path, rot = root_path(joints, rows)
    step = 1.0 / (frame_time * fps)  # source frames per output frame
    total_out = int((len(rows) - 1) / step) + 1
    scored = []
    for start in range(0, total_out - frames + 1):
        src = [min(len(rows) - 1, int(round((start + i) * step))) for i in range(frames)]
        xs = [path[s][0] * scale for s in src]
        zs = [path[s][2] * scale for s in src]
        cx, cz = (min(xs) + max(xs)) / 2, (min(zs) + max(zs)) / 2
        exc = max(math.hypot(x - cx, z - cz) for x, z in zip(xs, zs))
        act = 0.0
        for a, b in zip(src, src[1:]):
            d = 0.0
            for c in rot:
                diff = (rows[b][c] - rows[a][c] + 180.0) % 360.0 - 180.0
                d += abs(diff)
            act += d
        act /= max(1, frames - 1)
        scored.append((start, exc, act))
    return scored


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=75)
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--leg", type=float, default=0.83,
                    help="our hip-to-ankle length in metres (builtin:default, 1.75 m)")
    ap.add_argument("--max-excursion", type=float, default=0.6,
                    help="metres; when no window of at least median activity stays within it, "
                         "the least-excursion window of all is taken")
    ap.add_argument("clips", nargs="+")
    args = ap.parse_args()
    for clip in args.clips:
        scored = windows(clip, args.frames, args.fps, args.leg)
        if not scored:
            print(f"{os.path.basename(clip)}: shorter than {args.frames} frames", file=sys.stderr)
            continue
        median_act = statistics.median(s[2] for s in scored)
        active = [s for s in scored if s[2] >= median_act]
        best = min(active, key=lambda s: (s[1], s[0]))
        if best[1] > args.max_excursion:  # no active window stays close: the closest of all
            best = min(scored, key=lambda s: (s[1], s[0]))
        first = scored[0]
        name = os.path.splitext(os.path.basename(clip))[0]
        print(f"{name} {best[0]} {args.frames} {best[1]:.3f} {best[2]:.1f}"
              f"   # from frame 0: {first[1]:.3f} m; worst window {max(s[1] for s in scored):.3f} m")


if __name__ == "__main__":
    main()
