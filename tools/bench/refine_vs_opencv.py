#!/usr/bin/env python3
"""Times OpenCV (single thread) on the inputs of benches/refine.rs and prints the ratio against
criterion's estimates (target/criterion/<bench>/new/estimates.json, median).

Usage: cargo bench -p seamark-benches --bench refine && /tmp/ocv/bin/python tools/bench/refine_vs_opencv.py
"""

import json
import os
import timeit

import cv2
import numpy as np

from benchlib import ROOT, criterion_or_none


def median_seconds(fn, number):
    runs = timeit.repeat(fn, number=number, repeat=15)
    return float(np.median(runs)) / number


def criterion_median(name):
    r = criterion_or_none(name)
    return None if r is None else r[0]


def main():
    cv2.setNumThreads(1)
    img = cv2.imread(os.path.join(ROOT, "tests/fixtures/gray/air_1080p_1.png"), cv2.IMREAD_UNCHANGED)
    det = next(d for d in json.load(open(os.path.join(ROOT, "tests/fixtures/golden/refine_detect.json")))["detections"]
               if d["image"] == "air_1080p_1")
    corners = np.array(det["none"]["corners"][0], np.float32).reshape(-1, 1, 2)
    crit = (cv2.TERM_CRITERIA_MAX_ITER | cv2.TERM_CRITERIA_EPS, 30, 0.1)
    h, w = img.shape
    fxfy = np.float32(32) / (np.float32(32) + np.float32(max(w, h)) * np.float32(0.02))
    size = (int(np.rint(np.float32(fxfy * w))), int(np.rint(np.float32(fxfy * h))))
    cases = [
        ("corner_sub_pix_marker_win5", lambda: cv2.cornerSubPix(img, corners.copy(), (5, 5), (-1, -1), crit), 2000),
        ("resize_1080p_aruco3_0.02", lambda: cv2.resize(img, size, interpolation=cv2.INTER_LINEAR), 200),
        ("pyr_down_1080p", lambda: cv2.pyrDown(img), 100),
    ]
    print(f"{'bench':34} {'OpenCV':>12} {'seamark':>12} {'OpenCV/seamark':>15}")
    for name, fn, number in cases:
        t_cv = median_seconds(fn, number)
        t_rs = criterion_median(name)
        rs = f"{t_rs * 1e6:10.1f}us" if t_rs else "     (none)"
        ratio = f"{t_cv / t_rs:14.2f}x" if t_rs else ""
        print(f"{name:34} {t_cv * 1e6:10.1f}us {rs} {ratio}")
    t_rs = criterion_median("refine_candidate_lines_longest")
    if t_rs:
        print(f"{'refine_candidate_lines_longest':34} {'(no OpenCV API)':>12} {t_rs * 1e6:10.1f}us")


if __name__ == "__main__":
    main()
