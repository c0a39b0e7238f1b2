#!/usr/bin/env python3
"""OpenCV's equivalent of vpf's image front end, timed beside vpf's on the same frames.

Usage:
    pip install opencv-python-headless numpy
    python3 bench/opencv_compare.py [--vpf BIN] [--rounds N] DIR

With --vpf (the vpf binary, e.g. target/release/vpf), both sides are measured in this one
invocation, interleaved round by round (the machine is shared: load drifts over minutes, so only
figures taken together compare): each round runs `BIN bench estimator --out DIR --json` (which
renders the frames, writes them and DIR/ours.json), then OpenCV on those frames. The medians over
the rounds of both are printed side by side with their ratio. Without --vpf, DIR/ours.json from an
earlier `vpf bench estimator --out DIR` is read instead (one round of OpenCV).

Per consecutive frame pair: goodFeaturesToTrack (300 corners, quality 0.01, 10 px apart),
calcOpticalFlowPyrLK (with its pyramids) forward and backward (21 px window, 4 levels, 0.7 px
round trip), findEssentialMat with RANSAC (threshold 2 px).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import cv2
import numpy as np


def opencv_pass(d):
    """Medians of OpenCV's stages over the frame pairs in d [ms], and the tracked points."""
    cam = json.load(open(os.path.join(d, "camera.json")))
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
    return {k: statistics.median(v) for k, v in stages.items()}, int(statistics.median(tracked))


def ours_of(d):
    """vpf's stage medians from d/ours.json [ms], and its tracked points."""
    ours = json.load(open(os.path.join(d, "ours.json")))
    by = {s["name"]: s["median_ms"] for s in ours["stages"]}
    by["pyramid+tracking"] = by["pyramid"] + by["tracking"]
    return by, ours["median_tracked_points"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--vpf", help="the vpf binary: measure both sides in this invocation")
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds with --vpf")
    args = ap.parse_args()
    rounds = max(1, args.rounds) if args.vpf else 1
    ours_rounds, cv_rounds = [], []
    for _ in range(rounds):
        if args.vpf:
            subprocess.run([args.vpf, "bench", "estimator", "--out", args.dir, "--json"],
                           check=True, stdout=subprocess.DEVNULL)
        ours_rounds.append(ours_of(args.dir))
        cv_rounds.append(opencv_pass(args.dir))
    names = ["corners", "pyramid+tracking", "ransac", "total"]
    med = lambda rs, k: statistics.median(r[0][k] for r in rs)
    print(f"OpenCV {cv2.__version__} (1 thread) beside vpf, {rounds} interleaved round(s); "
          f"tracked points median: vpf {ours_rounds[-1][1]}, OpenCV {cv_rounds[-1][1]}")
    print(f"{'stage':<17} {'vpf ms':>8} {'OpenCV ms':>10} {'ratio':>7}")
    for name in names:
        us, cv = med(ours_rounds, name), med(cv_rounds, name)
        print(f"{name:<17} {us:>8.3f} {cv:>10.3f} {us / cv:>7.2f}")
    ratios = [o[0]["total"] / c[0]["total"] for o, c in zip(ours_rounds, cv_rounds)]
    print("total ratio per round: " + ", ".join(f"{r:.2f}" for r in ratios) + " (goal: at most 0.50)")


if __name__ == "__main__":
    main()
