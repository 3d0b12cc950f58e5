#!/usr/bin/env python3
"""OpenCV 4.14's contour finding on the images of benches/contours.rs, single thread, next to
criterion's estimates for seamark (run `cargo bench --bench contours` first, then this script
right after, on the same machine).

Usage: /tmp/ocv/bin/python tools/bench/contours_vs_opencv.py [--repeat N]

OpenCV timings (median of N runs):
- findContours: cv2.findContours(img, RETR_LIST, CHAIN_APPROX_NONE) from Python. Python always
  receives the hierarchy, so this runs the Suzuki scanner (contours_new.cpp), builds the
  hierarchy and converts every contour to a numpy array.
- blob_TRU: SimpleBlobDetector with a single threshold and every filter off, the only Python
  route into findTRUContours (the path the ArUco detector's C++ call takes); it adds a threshold,
  the moments of every contour and per-blob bookkeeping, so it bounds TRU's time from above.
- approx_quads: approxPolyDP(0.03 len) + isContourConvex on the contours in the detector's
  perimeter range (Python loop: includes Python call overhead per contour).
"""

import argparse
import json
import os
import statistics
import time

import cv2
import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
IMAGES = ["uw_1080p_10_inv_at23", "uw_1080p_10_inv_noisy_at3", "uw_1080p_10_inv_noisy_at23"]


def median_time(fn, repeat):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def criterion(group, name):
    path = os.path.join(ROOT, "target", "criterion", "contours", group, name, "new", "estimates.json")
    try:
        with open(path) as f:
            return json.load(f)["median"]["point_estimate"] / 1e9
    except OSError:
        return None


def blob_detector():
    p = cv2.SimpleBlobDetector_Params()
    p.minThreshold, p.maxThreshold, p.thresholdStep = 127, 128, 10
    p.minRepeatability = 1
    p.filterByArea = p.filterByCircularity = p.filterByInertia = False
    p.filterByConvexity = p.filterByColor = False
    p.collectContours = True
    return cv2.SimpleBlobDetector_create(p)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=15)
    args = ap.parse_args()
    cv2.setNumThreads(1)
    print(f"OpenCV {cv2.__version__}, 1 thread; seamark = criterion median (target/criterion)")
    print(f"{'image':28} {'contours':>9} {'OpenCV op':>13} {'OpenCV ms':>10} "
          f"{'seamark op':>16} {'seamark ms':>10} {'speed-up':>8}")
    for name in IMAGES:
        img = cv2.imread(os.path.join(ROOT, "tests/fixtures/golden/contours", f"{name}.png"),
                         cv2.IMREAD_GRAYSCALE)
        contours, _ = cv2.findContours(img, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
        side = max(img.shape)
        lo, hi = int(0.03 * side), int(4.0 * side)
        kept = [c for c in contours if lo <= len(c) <= hi]
        det = blob_detector()

        def quads():
            n = 0
            for c in kept:
                a = cv2.approxPolyDP(c, 0.03 * len(c), True)
                n += len(a) == 4 and cv2.isContourConvex(a)
            return n

        rows = [
            ("findContours", lambda: cv2.findContours(img, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE),
             [("finder_all", "finder_all"), ("find_contours", "find_contours")]),
            ("blob_TRU", lambda: det.detect(img), [("finder_all", "finder_all")]),
            ("approx_quads", quads, [("approx_quads", "approx_quads")]),
        ]
        for op, fn, ours in rows:
            t_cv = median_time(fn, args.repeat)
            for label, group in ours:
                t_rs = criterion(group, name)
                rs = f"{t_rs * 1e3:10.3f}" if t_rs else f"{'n/a':>10}"
                ratio = f"{t_cv / t_rs:7.2f}x" if t_rs else f"{'n/a':>8}"
                print(f"{name:28} {len(contours):9d} {op:>13} {t_cv * 1e3:10.3f} "
                      f"{label:>16} {rs} {ratio}")


if __name__ == "__main__":
    main()
