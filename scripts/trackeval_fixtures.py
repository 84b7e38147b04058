#!/usr/bin/env python3
"""Generates the HOTA / CLEAR / identity fixtures of tests/all/eval_trackeval.rs, scored by TrackEval.

Needs the pip package `trackeval` (1.3; with numpy and scipy), e.g. in a venv:
    python3 -m venv /tmp/te && /tmp/te/bin/pip install trackeval
    /tmp/te/bin/python scripts/trackeval_fixtures.py [--bin target/release/trafficscope] [--data ../shared/data]
cargo test never needs it. Writes, under tests/fixtures/eval/trackeval/:
  NAME.gt.txt      MOT16/17 ground truth, 9 columns (class 1 pedestrian, or 8 distractor)
  NAME.pred.txt    MOTChallenge results, 10 columns (conf 1, -1, -1, -1)
  expected.json    {NAME: {hota, deta, assa, loca, mota, motp, idf1, idp, idr, tp, fp, fn, idsw, idtp}}
                   (HOTA, DetA, AssA, LocA: TrackEval's per-alpha arrays, averaged over alpha)
  bench/           a MOTChallenge folder of two sequences: seqmaps/bench.txt, SEQ/gt/gt.txt,
                   SEQ/seqinfo.ini; bench_results/SEQ.txt one results file per sequence;
                   bench_expected.json {SEQ: {...}, "COMBINED": {...}} as TrackEval combines them
  pets_expected.json (with --bin and --data) TrackEval on our own tracks.txt of PETS S2L1,
                   frames 1-400 (`track vtest.avi --preset paper --max-frames 400`), unedited,
                   against gt.txt as MOT17 ground truth (its conf-0 boxes as distractors: class 8, id + 10000),
                   with the FNV-1a hash of the tracks.txt it scored

The sequences are deterministic (fixed seeds). Besides jittered tracks with switches, gaps and
false positives, "grid" sequences put boxes on an integer grid, crowded, so that exact ties
(equal IoUs, equal scores) and competing matches (one box overlapping several) happen in most
frames: their outcome depends on how the assignment breaks ties (SciPy's linear_sum_assignment).
"""

import argparse
import configparser
import json
import os
import random
import shutil
import subprocess
import tempfile

import numpy as np
import trackeval

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
OUT = os.path.join(ROOT, "tests", "fixtures", "eval", "trackeval")


def num(v):
    return ("%d" % v) if float(v).is_integer() else repr(float(v))


def jittered(seed, frames, n_objects, p_drop, p_switch, n_fp, n_distractors):
    rng = random.Random(seed)
    gt, pred = [], []  # gt: (frame, id, x, y, w, h, class); pred: (frame, id, x, y, w, h)
    next_pred = 100
    for oid in range(1, n_objects + 1):
        start = rng.randint(1, frames // 2)
        end = rng.randint(start + 5, frames)
        w, h = rng.randint(20, 60), rng.randint(30, 90)
        x, y = rng.uniform(0, 500), rng.uniform(0, 350)
        vx, vy = rng.uniform(-4, 4), rng.uniform(-3, 3)
        pid = next_pred
        next_pred += 1
        for f in range(start, end + 1):
            x += vx
            y += vy
            box = (round(x, 2), round(y, 2), float(w), float(h))
            gt.append((f, oid) + box + (1,))
            if rng.random() < p_drop:
                continue
            if rng.random() < p_switch:
                pid = next_pred
                next_pred += 1
            s = rng.choice([1.0, 3.0, 6.0, 12.0])
            p = (round(box[0] + rng.gauss(0, s), 2), round(box[1] + rng.gauss(0, s), 2),
                 round(max(5.0, box[2] + rng.gauss(0, s / 2)), 2), round(max(5.0, box[3] + rng.gauss(0, s / 2)), 2))
            pred.append((f, pid) + p)
    for k in range(n_distractors):
        did = 500 + k
        x, y = rng.uniform(0, 500), rng.uniform(0, 350)
        for f in range(1, frames + 1, 2):
            gt.append((f, did, round(x, 2), round(y, 2), 30.0, 60.0, 8))
            if rng.random() < 0.7:
                pred.append((f, next_pred, round(x + rng.gauss(0, 1), 2), round(y + rng.gauss(0, 1), 2), 30.0, 60.0))
                next_pred += 1
    for _ in range(n_fp):
        f = rng.randint(1, frames)
        pred.append((f, next_pred, round(rng.uniform(0, 600), 2), round(rng.uniform(0, 400), 2), 30.0, 50.0))
        next_pred += 1
    return gt, pred


def grid(seed, frames, n_objects, n_tracks):
    """Boxes of 10x10 on a 3-pixel grid in a 40x20 field: ties and competing matches everywhere."""
    rng = random.Random(seed)
    gt, pred = [], []
    pos = {o: (rng.randint(0, 10) * 3, rng.randint(0, 3) * 3) for o in range(1, n_objects + 1)}
    ids = {o: 100 + o for o in pos}
    next_pred = 200
    for f in range(1, frames + 1):
        used_gt, used_pred = set(), set()
        for o in sorted(pos):
            x, y = pos[o]
            x = min(36, max(0, x + 3 * rng.randint(-1, 1)))
            y = min(12, max(0, y + 3 * rng.randint(-1, 1)))
            pos[o] = (x, y)
            if rng.random() < 0.15:
                continue
            gt.append((f, o, float(x), float(y), 10.0, 10.0, 1))
            used_gt.add(o)
        for o in sorted(pos)[:n_tracks]:
            if rng.random() < 0.2:
                continue
            if rng.random() < 0.1:
                ids[o] = next_pred
                next_pred += 1
            x, y = pos[o]
            dx, dy = 3 * rng.randint(-1, 1), 3 * rng.randint(-1, 1)
            pred.append((f, ids[o], float(x + dx), float(y + dy), 10.0, 10.0))
        if rng.random() < 0.3:
            pred.append((f, 900 + f, float(3 * rng.randint(0, 10)), float(3 * rng.randint(0, 3)), 10.0, 10.0))
    return gt, pred


def ties():
    """Hand-made exact ties: two identical ground-truth boxes and one prediction on them; a
    prediction halfway between two objects; two identical predictions on two identical objects."""
    gt, pred = [], []
    for f in range(1, 13):
        gt.append((f, 1, 0.0, 0.0, 10.0, 10.0, 1))
        gt.append((f, 2, 0.0, 0.0, 10.0, 10.0, 1))
        gt.append((f, 3, 40.0, 0.0, 10.0, 10.0, 1))
        gt.append((f, 4, 42.0, 0.0, 10.0, 10.0, 1))
        pred.append((f, 10 if f <= 6 else 11, 0.0, 0.0, 10.0, 10.0))
        if f % 3 == 0:
            pred.append((f, 12, 0.0, 0.0, 10.0, 10.0))
        pred.append((f, 20, 41.0, 0.0, 10.0, 10.0))
        if f >= 5:
            pred.append((f, 21 if f < 9 else 22, 41.0, 0.0, 10.0, 10.0))
    return gt, pred


def write_gt(path, gt):
    with open(path, "w") as fp:
        for r in sorted(gt):
            fp.write("%d,%d,%s,%s,%s,%s,1,%d,1\n" % (r[0], r[1], num(r[2]), num(r[3]), num(r[4]), num(r[5]), r[6]))


def write_pred(path, pred):
    with open(path, "w") as fp:
        for r in sorted(pred):
            fp.write("%d,%d,%s,%s,%s,%s,1,-1,-1,-1\n" % (r[0], r[1], num(r[2]), num(r[3]), num(r[4]), num(r[5])))


def last_frame(*paths):
    m = 1
    for p in paths:
        for line in open(p):
            if line.strip():
                m = max(m, int(line.split(",")[0]))
    return m


def trackeval_scores(seqs, tmp):
    """Runs TrackEval (MOT17 protocol, preprocessing on) on {seq: (gt_path, pred_path, length)}."""
    gt_dir, tr_dir = os.path.join(tmp, "gt"), os.path.join(tmp, "trackers", "ours", "data")
    os.makedirs(tr_dir, exist_ok=True)
    with open(os.path.join(tmp, "seqmap.txt"), "w") as fp:
        fp.write("name\n")
        for seq, (g, p, length) in seqs.items():
            fp.write(seq + "\n")
            os.makedirs(os.path.join(gt_dir, seq, "gt"), exist_ok=True)
            shutil.copy(g, os.path.join(gt_dir, seq, "gt", "gt.txt"))
            shutil.copy(p, os.path.join(tr_dir, seq + ".txt"))
            with open(os.path.join(gt_dir, seq, "seqinfo.ini"), "w") as ini:
                ini.write("[Sequence]\nname=%s\nseqLength=%d\n" % (seq, length))
    eval_config = dict(trackeval.Evaluator.get_default_eval_config(), PRINT_RESULTS=False, PRINT_CONFIG=False,
                       TIME_PROGRESS=False, OUTPUT_SUMMARY=False, OUTPUT_DETAILED=False, PLOT_CURVES=False,
                       USE_PARALLEL=False)
    ds_config = dict(trackeval.datasets.MotChallenge2DBox.get_default_dataset_config(), GT_FOLDER=gt_dir,
                     TRACKERS_FOLDER=os.path.join(tmp, "trackers"), TRACKERS_TO_EVAL=["ours"], SKIP_SPLIT_FOL=True,
                     SEQMAP_FILE=os.path.join(tmp, "seqmap.txt"), BENCHMARK="MOT17", PRINT_CONFIG=False)
    evaluator = trackeval.Evaluator(eval_config)
    metrics = [trackeval.metrics.HOTA(), trackeval.metrics.CLEAR({"PRINT_CONFIG": False}),
               trackeval.metrics.Identity({"PRINT_CONFIG": False})]
    res, msg = evaluator.evaluate([trackeval.datasets.MotChallenge2DBox(ds_config)], metrics)
    out = {}
    for seq, r in res["MotChallenge2DBox"]["ours"].items():
        r = r["pedestrian"]
        h, c, i = r["HOTA"], r["CLEAR"], r["Identity"]
        out["COMBINED" if seq == "COMBINED_SEQ" else seq] = {
            "hota": float(np.mean(h["HOTA"])), "deta": float(np.mean(h["DetA"])),
            "assa": float(np.mean(h["AssA"])), "loca": float(np.mean(h["LocA"])),
            "mota": float(c["MOTA"]), "motp": float(c["MOTP"]), "idf1": float(i["IDF1"]),
            "idp": float(i["IDP"]), "idr": float(i["IDR"]), "tp": int(c["CLR_TP"]), "fp": int(c["CLR_FP"]),
            "fn": int(c["CLR_FN"]), "idsw": int(c["IDSW"]), "idtp": int(i["IDTP"]),
        }
    return out


def fnv(data):
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def pets(binary, data, tmp):
    """Our tracks.txt of PETS S2L1 (frames 1-400), scored by TrackEval as it is."""
    out = os.path.join(tmp, "pets")
    subprocess.run([binary, "track", os.path.join(data, "pets2009-s2l1", "vtest.avi"), "--preset", "paper",
                    "--max-frames", "400", "--out", out, "-q"], check=True)
    gt = os.path.join(tmp, "pets_gt.txt")
    with open(gt, "w") as fp:
        for line in open(os.path.join(data, "pets2009-s2l1", "gt.txt")):
            f = line.strip().split(",")
            if len(f) >= 7:
                # MOT15 columns: conf 0 = ignore. As MOT17: a distractor (class 8, its own id
                # 10000 + id: an object's class does not change in MOT17 files), else a pedestrian.
                ignore = float(f[6]) == 0
                oid = int(f[1]) + (10000 if ignore else 0)
                fp.write("%s,%d,%s,%s,%s,%s,1,%d,1\n" % (f[0], oid, f[2], f[3], f[4], f[5], 8 if ignore else 1))
    tracks = os.path.join(out, "tracks.txt")
    r = trackeval_scores({"PETS09-S2L1": (gt, tracks, 400)}, os.path.join(tmp, "te_pets"))["PETS09-S2L1"]
    r["tracks_fnv"] = "%016x" % fnv(open(tracks, "rb").read())
    return r


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", help="the trafficscope binary (for the PETS fixture)")
    ap.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data"))
    args = ap.parse_args()
    os.makedirs(OUT, exist_ok=True)
    specs = {
        "jitter": jittered(21, 60, 6, 0.1, 0.05, 15, 2),
        "crowded": jittered(22, 80, 14, 0.15, 0.04, 30, 3),
        "grid_a": grid(31, 40, 6, 6),
        "grid_b": grid(32, 50, 7, 5),
        "grid_c": grid(33, 30, 5, 5),
        "ties": ties(),
    }
    expected = {}
    with tempfile.TemporaryDirectory() as tmp:
        seqs = {}
        for name, (gt, pred) in specs.items():
            g, p = os.path.join(OUT, name + ".gt.txt"), os.path.join(OUT, name + ".pred.txt")
            write_gt(g, gt)
            write_pred(p, pred)
            seqs[name] = (g, p, last_frame(g, p))
        for name, seq in seqs.items():
            expected[name] = trackeval_scores({name: seq}, os.path.join(tmp, name))[name]
        # A MOTChallenge folder of two sequences, and the combined scores.
        bench, results = os.path.join(OUT, "bench"), os.path.join(OUT, "bench_results")
        shutil.rmtree(bench, ignore_errors=True)
        shutil.rmtree(results, ignore_errors=True)
        os.makedirs(os.path.join(bench, "seqmaps"))
        os.makedirs(results)
        two = {"SEQ-A": specs["jitter"], "SEQ-B": specs["grid_b"]}
        with open(os.path.join(bench, "seqmaps", "bench.txt"), "w") as fp:
            fp.write("name\n" + "".join(s + "\n" for s in two))
        bseqs = {}
        for seq, (gt, pred) in two.items():
            os.makedirs(os.path.join(bench, seq, "gt"))
            g, p = os.path.join(bench, seq, "gt", "gt.txt"), os.path.join(results, seq + ".txt")
            write_gt(g, gt)
            write_pred(p, pred)
            length = last_frame(g, p) + 3  # a few frames without boxes at the end
            ini = configparser.ConfigParser()
            ini.optionxform = str
            ini["Sequence"] = {"name": seq, "imDir": "img1", "frameRate": "25", "seqLength": str(length),
                               "imWidth": "640", "imHeight": "480", "imExt": ".jpg"}
            with open(os.path.join(bench, seq, "seqinfo.ini"), "w") as fp:
                ini.write(fp)
            bseqs[seq] = (g, p, length)
        with open(os.path.join(OUT, "bench_expected.json"), "w") as fp:
            json.dump(trackeval_scores(bseqs, os.path.join(tmp, "bench")), fp, indent=1, sort_keys=True)
        if args.bin and os.path.isdir(args.data):
            with open(os.path.join(OUT, "pets_expected.json"), "w") as fp:
                json.dump(pets(args.bin, args.data, tmp), fp, indent=1, sort_keys=True)
    with open(os.path.join(OUT, "expected.json"), "w") as fp:
        json.dump(expected, fp, indent=1, sort_keys=True)
    print("wrote", OUT, {k: round(v["hota"], 4) for k, v in expected.items()})


if __name__ == "__main__":
    main()
