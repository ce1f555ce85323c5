#!/usr/bin/env python3
"""Does joints.csv's confidence rank the tracking errors? (issue 17: Spearman >= 0.5.)

    bench/confidence_rank.py RESULT:SEQ [RESULT:SEQ ...]

For every tracked frame and joint of every pair, the joint's error against SEQ/truth/joints.csv
(metres, no alignment) and its confidence. Prints per pair and pooled over all pairs: Spearman's
rho between error and (1 - confidence) (so a confidence that ranks errors gives rho > 0), the
mean error of the quarter of samples with the lowest and the highest confidence, and how many
samples. Python 3 standard library only.
"""
import csv
import math
import sys


def read_joints(path):
    rows = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            conf = float(r["confidence"]) if r.get("confidence") not in (None, "") else None
            rows[(int(r["frame"]), r["joint"])] = (
                (float(r["x"]), float(r["y"]), float(r["z"])), conf)
    return rows


def ranks(values):
    order = sorted(range(len(values)), key=lambda i: values[i])
    out = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            out[order[k]] = (i + j) / 2.0 + 1.0
        i = j + 1
    return out


def spearman(a, b):
    ra, rb = ranks(a), ranks(b)
    n = len(a)
    ma, mb = sum(ra) / n, sum(rb) / n
    cov = sum((x - ma) * (y - mb) for x, y in zip(ra, rb))
    va = math.sqrt(sum((x - ma) ** 2 for x in ra))
    vb = math.sqrt(sum((y - mb) ** 2 for y in rb))
    return cov / (va * vb) if va > 0 and vb > 0 else float("nan")


def report(name, errors, confidences):
    n = len(errors)
    rho = spearman(errors, [1.0 - c for c in confidences])
    by_conf = sorted(zip(confidences, errors))
    q = max(1, n // 4)
    low = sum(e for _, e in by_conf[:q]) / q
    high = sum(e for _, e in by_conf[-q:]) / q
    print(f"{name:40s} rho {rho:6.3f}  error lowest-confidence quarter {1000 * low:7.1f} mm, "
          f"highest {1000 * high:6.1f} mm  ({n} samples)")
    return rho


def main():
    if len(sys.argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    all_e, all_c = [], []
    for pair in sys.argv[1:]:
        result, seq = pair.split(":", 1)
        tracked = read_joints(result + "/joints.csv")
        truth = read_joints(seq + "/truth/joints.csv")
        errors, confs = [], []
        for key, (pos, conf) in tracked.items():
            if conf is None or key not in truth:
                continue
            errors.append(math.dist(pos, truth[key][0]))
            confs.append(conf)
        if not errors:
            print(f"{result}: no confidence column or no frames in common", file=sys.stderr)
            return 1
        report(result, errors, confs)
        all_e += errors
        all_c += confs
    report("pooled", all_e, all_c)
    return 0


if __name__ == "__main__":
    sys.exit(main())
