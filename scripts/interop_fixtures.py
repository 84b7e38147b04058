#!/usr/bin/env python3
"""Generates the fixtures of tests/all/convert.rs: what `convert` writes, read by the formats' own
tools (Datumaro, TrackEval), and what those tools read in it.

Needs the pip packages `datumaro` (1.13) and `trackeval` (1.3, with numpy and scipy), e.g.:
    python3 -m venv /tmp/dm && /tmp/dm/bin/pip install datumaro trackeval
    /tmp/dm/bin/python scripts/interop_fixtures.py --bin target/debug/trafficscope --data ../shared/data
cargo test never needs them. Writes, under tests/fixtures/convert/:
  mixed/tracks.txt    `track --max-frames 250` on the bundled clip, as written
  mixed/classes.csv   its classes.csv with classes changed (the clip has cars only): ids 1, 4, 7…
                      pedestrian, ids 2, 5, 8… bike, the rest car (the frames as `track` wrote them)
  mixed.xml           convert mixed/tracks.txt --to cvat --clip assets/highway.mp4
  HW-MIXED/           convert mixed/tracks.txt HW-MIXED --to mot16 --clip assets/highway.mp4
                      (gt/gt.txt, seqinfo.ini)
  mixed.coco.json     convert mixed/tracks.txt --to coco --clip assets/highway.mp4 (Datumaro
                      reads it as DIR/annotations/instances_default.json beside an empty
                      DIR/images/, the layout its COCO importer looks for)
  datumaro.json       what Datumaro reads in them: {"version", "cvat": [[frame (0-based), track_id,
                      label, x, y, w, h, ignore]], "mot_seq": {"items", "size", "boxes": [[frame,
                      track_id, label, x, y, w, h, ignored]]}, "coco": {"images": [[id, w, h]],
                      "boxes": [[image id, track_id, label, x, y, w, h, is_crowd]]}}
                      (boxes with outside set are left out: they only end a CVAT track);
                      with --data, "ngsim": Datumaro's COCO import of the NGSIM view's GT.json
                      converted to the project's JSON and back to COCO (`convert GT.json n.json
                      --clip images/test`, `convert n.json n.coco.json --to coco --clip
                      images/test`): {"items", "boxes", "names_fnv", "boxes_fnv"}, the FNV-1a
                      hashes of its sorted item names and of its sorted boxes "name x y x+w y+h label"
                      (the corners as Datumaro holds them, 32-bit floats, as their bits in hexadecimal)
  trackeval.json      TrackEval (MOT17 protocol, pedestrian class) on HW-MIXED as it is, the
                      sequence named by SEQ_INFO {HW-MIXED: None} so that its length comes from
                      seqinfo.ini: "pedestrians" scores the pedestrian tracks of mixed/tracks.txt,
                      "results" the whole of `convert --to results` of it (cars and bikes too)
"""

import argparse
import csv
import json
import os
import shutil
import subprocess
import tempfile

import datumaro as dm
import numpy as np
import trackeval

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
OUT = os.path.join(ROOT, "tests", "fixtures", "convert")
CLIP = os.path.join(ROOT, "assets", "highway.mp4")
COCO = os.path.join(OUT, "mixed.coco.json")


def run(binary, *args):
    subprocess.run([binary, *args], check=True, cwd=ROOT)


def rel(p):
    return os.path.relpath(p, ROOT)


def mixed_tracks(binary, tmp):
    out = os.path.join(tmp, "hw")
    run(binary, "track", "--out", out, "--max-frames", "250", "-q")
    os.makedirs(os.path.join(OUT, "mixed"), exist_ok=True)
    shutil.copy(os.path.join(out, "tracks.txt"), os.path.join(OUT, "mixed", "tracks.txt"))
    rows = list(csv.reader(open(os.path.join(out, "classes.csv"))))
    with open(os.path.join(OUT, "mixed", "classes.csv"), "w") as fp:
        fp.write(",".join(rows[0]) + "\n")
        for r in rows[1:]:
            i = int(r[0])
            r[1] = ["car", "pedestrian", "bike"][i % 3]
            fp.write(",".join(r) + "\n")


def converted(binary):
    src = rel(os.path.join(OUT, "mixed", "tracks.txt"))
    clip = rel(CLIP)
    run(binary, "convert", src, rel(os.path.join(OUT, "mixed.xml")), "--to", "cvat", "--clip", clip)
    seq = os.path.join(OUT, "HW-MIXED")
    shutil.rmtree(seq, ignore_errors=True)
    run(binary, "convert", src, rel(seq), "--to", "mot16", "--clip", clip)
    run(binary, "convert", src, rel(COCO), "--to", "coco", "--clip", clip)


def label_name(ds, ann):
    return ds.categories()[dm.AnnotationType.label][ann.label].name if ann.label is not None else None


def fnv(text):
    h = 0xcbf29ce484222325
    for b in text.encode():
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return "%016x" % h


def ngsim(binary, data, tmp):
    seq = os.path.join(os.path.abspath(data), "ngsim-us101-seq1")
    images = os.path.join(seq, "images", "test")
    ours = os.path.join(tmp, "ngsim.json")
    run(binary, "convert", os.path.join(seq, "annotations", "GT.json"), ours, "--clip", images)
    coco = os.path.join(tmp, "ngsim")
    os.makedirs(os.path.join(coco, "images"))
    os.makedirs(os.path.join(coco, "annotations"))
    run(binary, "convert", ours, os.path.join(coco, "annotations", "instances_default.json"), "--to", "coco",
        "--clip", images)
    ds = dm.Dataset.import_from(coco, "coco_instances")
    names = sorted(item.id for item in ds)
    # Datumaro keeps a box as its corners, 32-bit floats (w, h are differences of them): the
    # corners are hashed, as the floats' bits in hexadecimal.
    bits = lambda v: "%08x" % int(np.float32(v).view(np.uint32))
    boxes = sorted("%s %s %s %s %s %s" % (item.id, *map(bits, a.points), label_name(ds, a))
                   for item in ds for a in item.annotations if a.type == dm.AnnotationType.bbox)
    return {"items": len(names), "boxes": len(boxes), "names_fnv": fnv("\n".join(names)),
            "boxes_fnv": fnv("\n".join(boxes))}


def datumaro_reads(tmp, binary, data):
    out = {"version": dm.__version__}
    ds = dm.Dataset.import_from(os.path.join(OUT, "mixed.xml"), "cvat")
    boxes = []
    for item in ds:
        for a in item.annotations:
            if a.type != dm.AnnotationType.bbox or a.attributes.get("outside"):
                continue
            boxes.append([item.attributes["frame"], a.attributes["track_id"], label_name(ds, a), a.x, a.y, a.w, a.h,
                          a.attributes.get("ignore", False) in (True, "true", "True")])
    out["cvat"] = sorted(boxes)
    ds = dm.Dataset.import_from(os.path.join(OUT, "HW-MIXED"), "mot_seq")
    boxes, sizes = [], set()
    for item in ds:
        sizes.add(tuple(item.media.size) if item.media is not None and item.media.has_size else None)
        for a in item.annotations:
            boxes.append([int(item.id), a.attributes.get("track_id"), label_name(ds, a), a.x, a.y, a.w, a.h,
                          bool(a.attributes.get("ignored"))])
    out["mot_seq"] = {"items": len(ds), "size": sorted(sizes), "boxes": sorted(boxes)}
    coco = os.path.join(tmp, "coco")
    os.makedirs(os.path.join(coco, "annotations"))
    os.makedirs(os.path.join(coco, "images"))
    shutil.copy(COCO, os.path.join(coco, "annotations", "instances_default.json"))
    ds = dm.Dataset.import_from(coco, "coco_instances")
    boxes, images = [], []
    for item in ds:
        images.append([item.id, item.media.size[1], item.media.size[0]])
        for a in item.annotations:
            if a.type != dm.AnnotationType.bbox:
                continue
            boxes.append([item.id, a.attributes.get("track_id"), label_name(ds, a), a.x, a.y, a.w, a.h,
                          bool(a.attributes.get("is_crowd"))])
    out["coco"] = {"images": sorted(images), "boxes": sorted(boxes)}
    if data:
        out["ngsim"] = ngsim(binary, data, tmp)
    write_records(os.path.join(OUT, "datumaro.json"), out)


def write_records(path, value):
    """JSON with one record (a list of scalars) a line."""
    with open(path, "w") as fp:
        fp.write(records(value, "") + "\n")


def records(v, indent):
    inner = indent + " "
    if isinstance(v, dict):
        return "{\n" + ",\n".join(inner + json.dumps(k) + ": " + records(x, inner) for k, x in v.items()) + "\n" + indent + "}"
    if isinstance(v, list) and v and isinstance(v[0], (list, dict)):
        return "[\n" + ",\n".join(inner + records(x, inner) for x in v) + "\n" + indent + "]"
    return json.dumps(v)


def trackeval_scores(tracker_file, tmp, name):
    """TrackEval on HW-MIXED as `convert` wrote it, the tracker being `tracker_file`."""
    gt_dir = os.path.join(tmp, name, "gt")
    tr_dir = os.path.join(tmp, name, "trackers", "ours", "data")
    os.makedirs(tr_dir)
    shutil.copytree(os.path.join(OUT, "HW-MIXED"), os.path.join(gt_dir, "HW-MIXED"))
    shutil.copy(tracker_file, os.path.join(tr_dir, "HW-MIXED.txt"))
    eval_config = dict(trackeval.Evaluator.get_default_eval_config(), PRINT_RESULTS=False, PRINT_CONFIG=False,
                       TIME_PROGRESS=False, OUTPUT_SUMMARY=False, OUTPUT_DETAILED=False, PLOT_CURVES=False,
                       USE_PARALLEL=False)
    ds_config = dict(trackeval.datasets.MotChallenge2DBox.get_default_dataset_config(), GT_FOLDER=gt_dir,
                     TRACKERS_FOLDER=os.path.join(tmp, name, "trackers"), TRACKERS_TO_EVAL=["ours"],
                     SKIP_SPLIT_FOL=True, SEQ_INFO={"HW-MIXED": None}, BENCHMARK="MOT17", PRINT_CONFIG=False)
    dataset = trackeval.datasets.MotChallenge2DBox(ds_config)
    metrics = [trackeval.metrics.HOTA(), trackeval.metrics.CLEAR({"PRINT_CONFIG": False}),
               trackeval.metrics.Identity({"PRINT_CONFIG": False})]  # Count is always added
    res, msg = trackeval.Evaluator(eval_config).evaluate([dataset], metrics)
    if msg["MotChallenge2DBox"]["ours"] != "Success":
        raise SystemExit("TrackEval: %s" % msg)
    r = res["MotChallenge2DBox"]["ours"]["HW-MIXED"]["pedestrian"]
    h, c, i, n = r["HOTA"], r["CLEAR"], r["Identity"], r["Count"]
    return {
        "seq_length": dataset.seq_lengths["HW-MIXED"],
        "hota": float(np.mean(h["HOTA"])), "mota": float(c["MOTA"]), "idf1": float(i["IDF1"]),
        "tp": int(c["CLR_TP"]), "fp": int(c["CLR_FP"]), "fn": int(c["CLR_FN"]), "idsw": int(c["IDSW"]),
        "gt_dets": int(n["GT_Dets"]), "gt_ids": int(n["GT_IDs"]), "dets": int(n["Dets"]), "ids": int(n["IDs"]),
    }


def trackeval_reads(binary, tmp):
    classes = {}
    for r in list(csv.reader(open(os.path.join(OUT, "mixed", "classes.csv"))))[1:]:
        classes[int(r[0])] = r[1]
    peds = os.path.join(tmp, "pedestrians.txt")
    with open(os.path.join(OUT, "mixed", "tracks.txt")) as src, open(peds, "w") as dst:
        for line in src:
            if classes.get(int(line.split(",")[1])) == "pedestrian":
                dst.write(line)
    results = os.path.join(tmp, "results", "tracks.txt")
    os.makedirs(os.path.dirname(results))
    run(binary, "convert", rel(os.path.join(OUT, "mixed", "tracks.txt")), results, "--to", "results")
    out = {"version": "trackeval 1.3", "pedestrians": trackeval_scores(peds, tmp, "p"),
           "results": trackeval_scores(results, tmp, "r")}
    with open(os.path.join(OUT, "trackeval.json"), "w") as fp:
        json.dump(out, fp, indent=1, sort_keys=True)
        fp.write("\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "debug", "trafficscope"))
    ap.add_argument("--data", help="../shared/data, for the NGSIM check")
    ap.add_argument("--keep-tracks", action="store_true",
                    help="keep the committed mixed/ tracks instead of running track again")
    args = ap.parse_args()
    binary = os.path.abspath(args.bin)
    with tempfile.TemporaryDirectory() as tmp:
        if not args.keep_tracks:
            mixed_tracks(binary, tmp)
        converted(binary)
        datumaro_reads(tmp, binary, args.data)
        trackeval_reads(binary, tmp)


if __name__ == "__main__":
    main()
