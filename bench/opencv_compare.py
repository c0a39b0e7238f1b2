#!/usr/bin/env python3
"""OpenCV's equivalent of vpf's image front end on the frames `vpf bench estimator` wrote.

Usage:
    pip install opencv-python-headless numpy
    vpf bench estimator --out DIR
    python3 bench/opencv_compare.py DIR

Per consecutive frame pair: goodFeaturesToTrack (300 corners, quality 0.01, 10 px apart),
calcOpticalFlowPyrLK (with its pyramids) forward and backward (21 px window, 4 levels, 0.7 px
round trip), findEssentialMat with RANSAC (threshold 2 px). Prints the medians of both sides
(ours from DIR/ours.json; our pyramid and tracking medians added) and their ratio.
"""
import json
import os
import statistics
import sys
import time

import cv2
import numpy as np


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    d = sys.argv[1]
    cam = json.load(open(os.path.join(d, "camera.json")))
    ours = json.load(open(os.path.join(d, "ours.json")))
    K = np.array([[cam["fx"], 0, cam["cx"]], [0, cam["fy"], cam["cy"]], [0, 0, 1]], dtype=np.float64)
    names = sorted(f for f in os.listdir(d) if f.startswith("frame_") and f.endswith(".png"))
    frames = [cv2.imread(os.path.join(d, f), cv2.IMREAD_GRAYSCALE) for f in names]
    cv2.setNumThreads(1)
    lk = dict(winSize=(21, 21), maxLevel=3,
              criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01))
    stages = {"corners": [], "pyramid+tracking": [], "ransac": [], "total": []}
    tracked = []
    for rep in range(2):
        for a, b in zip(frames, frames[1:]):
            t0 = time.perf_counter()
            p0 = cv2.goodFeaturesToTrack(a, maxCorners=300, qualityLevel=0.01, minDistance=10)
            t1 = time.perf_counter()
            # calcOpticalFlowPyrLK builds its pyramids itself (OpenCV 5's Python binding no longer
            # takes prebuilt ones), so its pyramid time is inside "pyramid+tracking".
            t2 = t1
            p1, st1, _ = cv2.calcOpticalFlowPyrLK(a, b, p0, None, **lk)
            p0r, st2, _ = cv2.calcOpticalFlowPyrLK(b, a, p1, None, **lk)
            fb = np.linalg.norm((p0 - p0r).reshape(-1, 2), axis=1)
            good = (st1.ravel() == 1) & (st2.ravel() == 1) & (fb < 0.7)
            t3 = time.perf_counter()
            E, _ = cv2.findEssentialMat(p0[good], p1[good], K, method=cv2.RANSAC, prob=0.99, threshold=2.0)
            t4 = time.perf_counter()
            if rep == 1:
                ms = lambda x, y: (y - x) * 1e3
                stages["corners"].append(ms(t0, t1))
                stages["pyramid+tracking"].append(ms(t1, t3))
                stages["ransac"].append(ms(t3, t4))
                stages["total"].append(ms(t0, t4))
                tracked.append(int(good.sum()))
    ours_by = {s["name"]: s["median_ms"] for s in ours["stages"]}
    ours_by["pyramid+tracking"] = ours_by["pyramid"] + ours_by["tracking"]
    print(f"OpenCV {cv2.__version__} (1 thread), {len(tracked)} pairs, tracked points median {int(statistics.median(tracked))}")
    print(f"vpf: tracked points median {ours['median_tracked_points']}")
    print(f"{'stage':<10} {'vpf ms':>10} {'OpenCV ms':>10} {'ratio':>8}")
    for name, v in stages.items():
        cv_med = statistics.median(v)
        us = ours_by[name]
        print(f"{name:<10} {us:>10.3f} {cv_med:>10.3f} {us / cv_med:>8.2f}")


if __name__ == "__main__":
    main()
