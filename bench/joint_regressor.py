#!/usr/bin/python3
"""Learns where the template's joints go (docs/shape.md, "Where the joints are").

Reads the rows of bench/joint_samples (MakeHuman subjects, the template fitted to each one's rest
surface, the template's rest joints and the subject's own cmu_mb joints carried into the
template's rest frame) and fits, per joint, the offset from the template's anatomy to the rig:

    offset / height = b + A (s - 1)

s the fitted template's nine shape fields other than height, by ridge regression (the intercept
unpenalised). Left and right joints share one model (the right mirrored); midline joints have no
sideways offset. Leave-one-target-out cross-validation (every subject made with a target left out
of the training, the subjects of that target pure predicted) chooses, per joint, between no
offset, the intercept alone and intercept + shape at each ridge weight of RIDGES; the chosen
models, fitted on every subject, are written as CSV:

    joint,axis,intercept,shoulder_width,...,head_size

    joint_regressor.py SAMPLES.csv [...] [--ridges R,...] --out data/joints/template_joint_offsets.csv
"""

import argparse
import sys

import numpy as np

FIELDS = ["shoulder_width", "hip_width", "arm_length", "leg_length", "torso_girth", "belly",
          "arm_girth", "leg_girth", "head_size"]
JOINTS = ["waist", "upper_back", "neck", "left_shoulder", "left_elbow", "left_wrist",
          "left_hip", "left_knee", "left_ankle", "head_centre"]
# Ridge weights tried for intercept + shape models (--ridges). None by default: on the 40
# subjects of docs/shape.md they cross-validated at 15.3 mm against 18.4 for the intercepts (all offsets applied), but
# extrapolated to the template's other builds they moved joints the wrong way (longer legs
# lowering the hip joints, wider hips moving the shoulders 2 cm), which template_body_test
# catches.
RIDGES = []
# Offsets learned but not applied (set to 0). The shoulder's forward-back one: the rig's shoulder
# sits 15 mm further back against the chest than the fitted template's, because the template's
# shape space cannot move its arm back on the chest; moving the template's joint instead puts it
# behind the middle of its own arm. Tracked that way, the default template lost its left forearm
# in cc_002_07 on four rigs and the turn of cc_005_06 (robustness bench, docs/body_template.md).
NOT_APPLIED = {("left_shoulder", 2)}


def read(paths):
    rows = {}
    for path in paths:
        for line in open(path):
            cells = line.rstrip("\n").split(",")
            subject, name, joint = int(cells[0]), cells[1], cells[2]
            tmpl = np.array([float(c) for c in cells[3:6]])
            truth = np.array([float(c) for c in cells[6:9]])
            shape = dict(kv.split("=") for kv in cells[13:])
            shape = {k: float(v) for k, v in shape.items()}
            rows.setdefault(subject, {"name": name, "shape": shape, "joints": {}})
            rows[subject]["joints"][joint] = (tmpl, truth)
    return rows


def targets_of(name):
    return [part.split(":")[0] for part in name.split("@")[0].split("+")]


def samples(rows, joint):
    """Per subject: features (9), offset / height (3), the subject's targets."""
    out = []
    for subject in sorted(rows):
        r = rows[subject]
        h = r["shape"]["height"]
        x = np.array([r["shape"][f] - 1.0 for f in FIELDS])
        names = [joint] if not joint.startswith("left_") else [joint, "right_" + joint[5:]]
        for n in names:
            if n not in r["joints"]:
                continue
            tmpl, truth = r["joints"][n]
            d = (truth - tmpl) / h
            if n.startswith("right_"):
                d = d * np.array([-1.0, 1.0, 1.0])
            out.append((x, d, targets_of(r["name"]), subject))
    return out


def fit(data, ridge, with_shape):
    X = np.array([s[0] for s in data])
    Y = np.array([s[1] for s in data])
    if not with_shape:
        return np.vstack([Y.mean(axis=0), np.zeros((len(FIELDS), 3))])
    A = np.hstack([np.ones((len(X), 1)), X])
    P = ridge * np.eye(A.shape[1])
    P[0, 0] = 0.0
    return np.linalg.solve(A.T @ A + P, A.T @ Y)


def predict(W, x):
    return W[0] + x @ W[1:]


def cross_validate(rows, ridge, with_shape, midline):
    """Mean joint error (mm, per subject's height) of the pure subjects, each predicted by a
    model that never saw its target."""
    errors = []
    targets = sorted({t for r in rows.values() for t in targets_of(r["name"])})
    for joint in JOINTS:
        data = samples(rows, joint)
        for target in targets:
            train = [s for s in data if target not in s[2]]
            test = [s for s in data if s[2] == [target]]
            if not train or not test:
                continue
            W = fit(train, ridge, with_shape)
            if joint in midline:
                W[:, 0] = 0.0
            for j, axis in NOT_APPLIED:
                if j == joint:
                    W[:, axis] = 0.0
            for x, d, _, subject in test:
                h = rows[subject]["shape"]["height"]
                errors.append((joint, 1000 * h * np.linalg.norm(predict(W, x) - d)))
    return errors


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("samples", nargs="+")
    parser.add_argument("--out")
    parser.add_argument("--ridges", default="", help="comma-separated ridge weights to try")
    args = parser.parse_args()
    ridges = [float(r) for r in args.ridges.split(",") if r] or RIDGES
    rows = read(args.samples)
    midline = {"waist", "upper_back", "neck", "head_centre"}
    print(f"{len(rows)} subjects")

    def mean(errors):
        return np.mean([e for _, e in errors])

    none = []
    for joint in JOINTS:
        for x, d, t, subject in samples(rows, joint):
            if len(t) == 1:
                none.append((joint, 1000 * rows[subject]["shape"]["height"] * np.linalg.norm(d)))
    print(f"no correction: {mean(none):.1f} mm over the pure subjects' joints")
    # Per joint, the model with the lowest cross-validated error: none (the anatomy's joint),
    # the intercept alone, or intercept + shape at one of the ridge weights.
    candidates = [("none", None), ("intercept", None)] + [("ridge", r) for r in ridges]
    errors = {}
    for kind, ridge in candidates:
        if kind == "none":
            errors[(kind, ridge)] = none
        else:
            errors[(kind, ridge)] = cross_validate(rows, ridge or 0.0, kind == "ridge", midline)
        label = kind if ridge is None else f"ridge {ridge}"
        print(f"{label:12s} leave one target out: {mean(errors[(kind, ridge)]):.1f} mm")
    chosen = {}
    total = []
    for joint in JOINTS:
        def joint_mean(key):
            return np.mean([e for j, e in errors[key] if j == joint])
        key = min(candidates, key=joint_mean)
        chosen[joint] = key
        total += [(j, e) for j, e in errors[key] if j == joint]
        label = key[0] if key[1] is None else f"ridge {key[1]}"
        print(f"  {joint:12s} {joint_mean(('none', None)):6.1f} -> {joint_mean(key):6.1f} mm "
              f"({label})")
    print(f"chosen per joint, leave one target out: {mean(total):.1f} mm")
    if args.out:
        with open(args.out, "w") as out:
            out.write("# Offsets of the template's joints from its anatomy to where a MakeHuman cmu_mb\n"
                      "# rig puts them, per unit of height: intercept + sum_k coefficient_k (s_k - 1).\n"
                      "# Learned by bench/joint_regressor.py from bench/joint_samples (docs/shape.md).\n")
            out.write("joint,axis,intercept," + ",".join(FIELDS) + "\n")
            for joint in JOINTS:
                kind, ridge = chosen[joint]
                W = fit(samples(rows, joint), ridge or 0.0, kind == "ridge")
                if kind == "none":
                    W[:] = 0.0
                if joint in midline:
                    W[:, 0] = 0.0
                for j, axis in NOT_APPLIED:
                    if j == joint:
                        W[:, axis] = 0.0
                for axis in range(3):
                    out.write(f"{joint},{'xyz'[axis]}," +
                              ",".join(repr(float(v)) for v in W[:, axis]) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
