#!/usr/bin/env python3
"""OpenCV 4.14's contour finding on the images of benches/contours.rs, single thread, next to
criterion's estimates for seamark (run `cargo bench -p seamark-benches --bench contours` first, then this script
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
import os
import statistics
import time

import cv2

from benchlib import ROOT, criterion_or_none

IMAGES = ["uw_1080p_10_inv_at23", "uw_1080p_10_inv_noisy_at3", "uw_1080p_10_inv_noisy_at23"]


def times(fn, repeat):
    """(median, min) wall time of `repeat` calls."""
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), min(ts)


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
    print(f"OpenCV {cv2.__version__}, 1 thread, median / min of {args.repeat} runs; "
          "seamark: criterion median estimate / fastest sample (target/criterion)")
    print(f"{'image':27} {'contours':>8} {'OpenCV op':>12} {'OpenCV ms':>15} "
          f"{'seamark op':>15} {'seamark ms':>15} {'speed-up':>13}")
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
            cv_med, cv_min = times(fn, args.repeat)
            for label, group in ours:
                rs = criterion_or_none("contours", group, name)
                if rs:
                    ours_ms = f"{rs[0] * 1e3:7.3f}/{rs[1] * 1e3:7.3f}"
                    ratio = f"{cv_med / rs[0]:5.2f}x/{cv_min / rs[1]:5.2f}x"
                else:
                    ours_ms, ratio = f"{'n/a':>15}", f"{'n/a':>13}"
                print(f"{name:27} {len(contours):8d} {op:>12} {cv_med * 1e3:7.3f}/{cv_min * 1e3:7.3f} "
                      f"{label:>15} {ours_ms} {ratio}")


if __name__ == "__main__":
    main()
