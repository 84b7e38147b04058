#!/usr/bin/env python3
"""Compares two folders of masks written by `track --masks` (DIR/masks/bin%06d.png): per frame
the pixels that differ, and the F-measure of the second against the first as truth.

    scripts/mask_diff.py A/masks B/masks
prints one JSON line: frames, largest per-frame difference (pixels, frame number, 1-based),
total differing pixels, foreground pixels of A, and F of B against A (pooled over frames).
Needs `pip install opencv-python-headless numpy`."""
import glob, json, os, sys
import cv2
import numpy as np

a_dir, b_dir = sys.argv[1], sys.argv[2]
names = sorted(os.path.basename(p) for p in glob.glob(os.path.join(a_dir, "bin*.png")))
if not names:
    sys.exit(f"no masks in {a_dir}")
worst, worst_frame, total, fg_a, tp, fp, fn = 0, 0, 0, 0, 0, 0, 0
for n in names:
    a = cv2.imread(os.path.join(a_dir, n), cv2.IMREAD_GRAYSCALE)
    b = cv2.imread(os.path.join(b_dir, n), cv2.IMREAD_GRAYSCALE)
    if b is None or a.shape != b.shape:
        sys.exit(f"{n}: missing or of another size in {b_dir}")
    a, b = a > 0, b > 0
    d = int(np.count_nonzero(a != b))
    if d > worst:
        worst, worst_frame = d, int(n[3:9])
    total += d
    fg_a += int(a.sum())
    tp += int(np.count_nonzero(a & b))
    fp += int(np.count_nonzero(~a & b))
    fn += int(np.count_nonzero(a & ~b))
f = 2 * tp / (2 * tp + fp + fn) if tp + fp + fn else 1.0
print(json.dumps({"frames": len(names), "largest_frame_difference_px": worst,
                  "at_frame": worst_frame, "differing_px": total, "foreground_px_a": fg_a,
                  "f_of_b_against_a": round(f, 5), "frame_pixels": int(a.size)}))
