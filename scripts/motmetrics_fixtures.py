#!/usr/bin/env python3
"""Generates the CLEAR-MOT / identity fixtures of tests/all/eval_motmetrics.rs, scored by py-motmetrics.

Run once (pip install motmetrics); commits nothing itself. Writes, under tests/fixtures/eval/motmetrics/:
  NAME.gt.txt    MOT16 ground truth, 9 columns (consider 1, class 1 pedestrian, visibility 1)
  NAME.pred.txt  MOTChallenge results, 10 columns (conf 1, class 1, -1, -1)
  expected.json  {NAME: {mota, motp, moda, idf1, idp, idr, precision, recall, tp, fp, fn, idsw,
                 frag, mt, pt, ml, gt, objects, idtp, idfp, idfn}} with motp = mean IoU
                 (1 - py-motmetrics' motp, which is a mean distance 1 - IoU).

The sequences are pseudo-random but deterministic (fixed seeds): objects moving with constant
velocity, some with gaps, predictions jittered (IoUs kept away from the 0.5 threshold), dropped,
given new ids (switches) and padded with false positives.

    python3 scripts/motmetrics_fixtures.py
"""

import json
import os
import random

import motmetrics as mm
import numpy as np

if not hasattr(np, "asfarray"):  # motmetrics 1.4 still calls it; NumPy 2 removed it
    np.asfarray = lambda a, dtype=float: np.asarray(a, dtype=dtype)

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "fixtures", "eval", "motmetrics")


def iou(a, b):
    ax2, ay2, bx2, by2 = a[0] + a[2], a[1] + a[3], b[0] + b[2], b[1] + b[3]
    iw = min(ax2, bx2) - max(a[0], b[0])
    ih = min(ay2, by2) - max(a[1], b[1])
    if iw <= 0 or ih <= 0:
        return 0.0
    inter = iw * ih
    return inter / (a[2] * a[3] + b[2] * b[3] - inter)


def make(seed, frames, n_objects, p_drop, p_switch, n_fp, p_gap):
    rng = random.Random(seed)
    gt = []  # (frame, id, x, y, w, h)
    pred = []
    next_pred_id = 100
    for oid in range(1, n_objects + 1):
        start = rng.randint(1, frames // 2)
        end = rng.randint(start + 5, frames)
        w, h = rng.randint(20, 60), rng.randint(30, 90)
        x, y = rng.uniform(0, 560), rng.uniform(0, 380)
        vx, vy = rng.uniform(-4, 4), rng.uniform(-3, 3)
        gap = None
        if rng.random() < p_gap:
            g0 = rng.randint(start + 1, max(start + 1, end - 2))
            gap = (g0, g0 + rng.randint(1, 4))
        pid = next_pred_id
        next_pred_id += 1
        for f in range(start, end + 1):
            x += vx
            y += vy
            if gap and gap[0] <= f <= gap[1]:
                continue
            box = (round(x, 2), round(y, 2), float(w), float(h))
            gt.append((f, oid) + box)
            if rng.random() < p_drop:
                continue
            if rng.random() < p_switch:
                pid = next_pred_id
                next_pred_id += 1
            # Jitter, with the IoU kept clear of the threshold; sometimes a poor box (a miss + FP).
            poor = rng.random() < 0.08
            for _ in range(100):
                s = 12.0 if poor else 3.0
                p = (round(box[0] + rng.gauss(0, s), 2), round(box[1] + rng.gauss(0, s), 2),
                     round(max(5.0, box[2] + rng.gauss(0, s / 2)), 2), round(max(5.0, box[3] + rng.gauss(0, s / 2)), 2))
                v = iou(box, p)
                if (poor and v < 0.4) or (not poor and v > 0.6):
                    break
            pred.append((f, pid) + p)
    for _ in range(n_fp):
        f = rng.randint(1, frames)
        pred.append((f, next_pred_id, round(rng.uniform(0, 600), 2), round(rng.uniform(0, 400), 2), 30.0, 50.0))
        next_pred_id += 1
    gt.sort()
    pred.sort()
    return gt, pred


def make_competing(seed, frames, n_pairs):
    """Pairs of objects that walk into each other and cross (so one prediction overlaps both
    truths with IoU > 0.5 and the assignment has to choose), with the predictions' ids swapped
    at some crossings and dropped for a few frames at others (then the continuity rule decides
    whether the object that comes back counts as switched: py-motmetrics remembers its last
    match however old, TrackEval only the previous frame's)."""
    rng = random.Random(seed)
    gt, pred = [], []
    next_pred_id = 200
    for k in range(n_pairs):
        y = 40.0 + 90.0 * k
        w, h = 40.0, 80.0
        a_pid, b_pid = next_pred_id, next_pred_id + 1
        next_pred_id += 2
        mid = frames // 2 + rng.randint(-3, 3)
        swap = k % 3 == 0
        drop = k % 3 == 1
        for f in range(1, frames + 1):
            xa = 100.0 + 4.0 * (f - mid) + rng.uniform(-0.5, 0.5)
            xb = 100.0 - 4.0 * (f - mid) + rng.uniform(-0.5, 0.5)
            ga = (round(xa, 2), round(y + rng.uniform(-1, 1), 2), w, h)
            gb = (round(xb, 2), round(y + 6 + rng.uniform(-1, 1), 2), w, h)
            gt.append((f, 2 * k + 1) + ga)
            gt.append((f, 2 * k + 2) + gb)
            if swap and f == mid + 1:
                a_pid, b_pid = b_pid, a_pid
            for box, pid, who in ((ga, a_pid, 0), (gb, b_pid, 1)):
                if drop and who == 0 and mid - 4 <= f <= mid - 2:
                    continue  # a gap of three frames just before the crossing
                if drop and who == 0 and f == mid - 1:
                    # The object comes back with its own prediction (a fair box) and a newcomer
                    # (a better one): remembered over the gap, its own wins; otherwise the
                    # better box does, and the object switches.
                    for lo, hi, q in ((0.55, 0.7, pid), (0.92, 1.0, next_pred_id)):
                        for _ in range(1000):
                            c = (round(box[0] + rng.gauss(0, 4.0), 2), round(box[1] + rng.gauss(0, 4.0), 2), box[2], box[3])
                            if lo < iou(box, c) < hi:
                                break
                        pred.append((f, q) + c)
                    next_pred_id += 1
                    continue
                for _ in range(100):
                    p = (round(box[0] + rng.gauss(0, 2.0), 2), round(box[1] + rng.gauss(0, 2.0), 2),
                         round(box[2] + rng.gauss(0, 1.0), 2), round(box[3] + rng.gauss(0, 1.0), 2))
                    if iou(box, p) > 0.6:
                        break
                pred.append((f, pid) + p)
    gt.sort()
    pred.sort()
    return gt, pred


def score(gt, pred):
    acc = mm.MOTAccumulator(auto_id=False)
    frames = sorted({r[0] for r in gt} | {r[0] for r in pred})
    for f in range(1, max(frames) + 1):
        g = [r for r in gt if r[0] == f]
        p = [r for r in pred if r[0] == f]
        d = mm.distances.iou_matrix([r[2:6] for r in g], [r[2:6] for r in p], max_iou=0.5)
        acc.update([r[1] for r in g], [r[1] for r in p], d, frameid=f)
    mh = mm.metrics.create()
    names = ["mota", "motp", "idf1", "idp", "idr", "precision", "recall", "num_detections",
             "num_false_positives", "num_misses", "num_switches", "num_fragmentations",
             "mostly_tracked", "partially_tracked", "mostly_lost", "num_objects",
             "num_unique_objects", "idtp", "idfp", "idfn"]
    s = mh.compute(acc, metrics=names, name="x").loc["x"]
    n = float(s["num_objects"])
    return {
        "mota": float(s["mota"]),
        "motp": 1.0 - float(s["motp"]),
        "moda": 1.0 - (float(s["num_misses"]) + float(s["num_false_positives"])) / n,
        "idf1": float(s["idf1"]),
        "idp": float(s["idp"]),
        "idr": float(s["idr"]),
        "precision": float(s["precision"]),
        "recall": float(s["recall"]),
        "tp": int(s["num_detections"]),
        "fp": int(s["num_false_positives"]),
        "fn": int(s["num_misses"]),
        "idsw": int(s["num_switches"]),
        "frag": int(s["num_fragmentations"]),
        "mt": int(s["mostly_tracked"]),
        "pt": int(s["partially_tracked"]),
        "ml": int(s["mostly_lost"]),
        "gt": int(s["num_objects"]),
        "objects": int(s["num_unique_objects"]),
        "idtp": int(round(float(s["idtp"]))),
        "idfp": int(round(float(s["idfp"]))),
        "idfn": int(round(float(s["idfn"]))),
    }


def num(v):
    return ("%d" % v) if float(v).is_integer() else repr(float(v))


def main():
    os.makedirs(OUT, exist_ok=True)
    specs = {
        "easy": dict(seed=1, frames=40, n_objects=4, p_drop=0.05, p_switch=0.0, n_fp=5, p_gap=0.0),
        "switches": dict(seed=2, frames=60, n_objects=6, p_drop=0.1, p_switch=0.05, n_fp=12, p_gap=0.3),
        "crowded": dict(seed=3, frames=80, n_objects=12, p_drop=0.15, p_switch=0.03, n_fp=30, p_gap=0.5),
        "sparse": dict(seed=4, frames=50, n_objects=3, p_drop=0.4, p_switch=0.1, n_fp=3, p_gap=0.6),
    }
    expected = {"generator": "scripts/motmetrics_fixtures.py", "motmetrics": mm.__version__, "iou_threshold": 0.5, "fixtures": {}}
    made = {name: make(**spec) for name, spec in specs.items()}
    made["competing"] = make_competing(seed=5, frames=40, n_pairs=4)
    for name, (gt, pred) in made.items():
        with open(os.path.join(OUT, name + ".gt.txt"), "w") as f:
            for r in gt:
                f.write("%d,%d,%s,%s,%s,%s,1,1,1\n" % (r[0], r[1], num(r[2]), num(r[3]), num(r[4]), num(r[5])))
        with open(os.path.join(OUT, name + ".pred.txt"), "w") as f:
            for r in pred:
                f.write("%d,%d,%s,%s,%s,%s,1,1,-1,-1\n" % (r[0], r[1], num(r[2]), num(r[3]), num(r[4]), num(r[5])))
        expected["fixtures"][name] = score(gt, pred)
        print(name, expected["fixtures"][name])
    with open(os.path.join(OUT, "expected.json"), "w") as f:
        json.dump(expected, f, indent=2, sort_keys=True)
        f.write("\n")


if __name__ == "__main__":
    main()
