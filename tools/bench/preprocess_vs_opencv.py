#!/usr/bin/env python3
"""Times every pre-processing operation in seamark (criterion, benches/preprocess.rs) and in
OpenCV 4.14 on the same 1920x1080 frame (OpenCV's gray image of the uw_1080p_10_inv fixture), in
one run, both single-threaded, and prints a table with the ratio.

Usage (from anywhere; needs the oracle's Python with cv2, e.g. tools/oracle/.venv after
tools/oracle/regen.sh has created it):

    tools/oracle/.venv/bin/python tools/bench/preprocess_vs_opencv.py [--no-cargo] [--rounds N]

--no-cargo reads the last criterion results instead of running `cargo bench`. seamark runs with
RAYON_NUM_THREADS=1 and OpenCV with cv2.setNumThreads(1). Two statistics per side: the median
(criterion's median estimate; OpenCV's median over about a second of calls) and the best (fastest
criterion sample per iteration; fastest single OpenCV call), which is the steadier number on a
shared, loaded host. The sides alternate: OpenCV, then N rounds of (`cargo bench`, OpenCV), and
each side reports its lowest median and its best over its runs (OpenCV gets one run more). A
shared virtual machine drifts by 10-20 % over minutes; alternating keeps that drift from
favouring either side.
"""

import argparse
import os

import cv2
import numpy as np

from benchlib import ROOT, cargo_bench, criterion, time_calls

FRAME = os.path.join(ROOT, "tests", "fixtures", "gray", "uw_1080p_10_inv.png")
COLOUR = os.path.join(ROOT, "tests", "fixtures", "images", "synthetic", "uw_1080p_10_inv.jpg")


def opencv_ops(g, bgr):
    clahe = cv2.createCLAHE(2.0, (8, 8))

    def method_clahe():
        c = clahe.apply(g)
        n = cv2.normalize(cv2.bitwise_not(c), None, 0, 255, cv2.NORM_MINMAX)
        return cv2.blur(n, (3, 3))

    def sweep():
        for t in range(0, 256, 5):
            b = cv2.threshold(g, t, 255, cv2.THRESH_BINARY_INV)[1]
            cv2.blur(b, (3, 3))

    return {
        "gray": ("cvtColor BGR2GRAY", lambda: cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)),
        "clahe": ("CLAHE clip 2, 8x8", lambda: clahe.apply(g)),
        "normalize": ("normalize MINMAX 0..255", lambda: cv2.normalize(g, None, 0, 255, cv2.NORM_MINMAX)),
        "invert": ("bitwise_not", lambda: cv2.bitwise_not(g)),
        "blur3": ("blur 3x3", lambda: cv2.blur(g, (3, 3))),
        "blur7": ("blur 7x7", lambda: cv2.blur(g, (7, 7))),
        "threshold": ("threshold 127 BINARY", lambda: cv2.threshold(g, 127, 255, cv2.THRESH_BINARY)),
        "otsu": ("threshold OTSU", lambda: cv2.threshold(g, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)),
        "adaptive3": ("adaptiveThreshold MEAN_C 3, 7, INV", lambda: cv2.adaptiveThreshold(
            g, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, 3, 7)),
        "adaptive13": ("adaptiveThreshold MEAN_C 13, 7, INV", lambda: cv2.adaptiveThreshold(
            g, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, 13, 7)),
        "adaptive23": ("adaptiveThreshold MEAN_C 23, 7, INV", lambda: cv2.adaptiveThreshold(
            g, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, 23, 7)),
        "method_clahe": ("method-clahe pipeline", method_clahe),
        "method_normalize": ("method-normalize pipeline", lambda: cv2.bitwise_not(
            cv2.normalize(g, None, 0, 255, cv2.NORM_MINMAX))),
        "sweep": ("iterative sweep, 52 x (threshold + blur)", sweep),
    }


def time_opencv(ops, budget=1.0):
    return {key: time_calls(f, budget) for key, (_, f) in ops.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--no-cargo", action="store_true", help="use the last criterion results")
    ap.add_argument("--rounds", type=int, default=2,
                    help="rounds of (cargo bench, OpenCV) after a first OpenCV run (default 2)")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    g = cv2.imread(FRAME, cv2.IMREAD_UNCHANGED)
    bgr = cv2.imread(COLOUR, cv2.IMREAD_COLOR)
    assert g is not None and g.shape == (1080, 1920) and g.dtype == np.uint8, FRAME
    ops = opencv_ops(g, bgr)
    rounds = max(1, args.rounds)
    cv_runs = [time_opencv(ops)]
    our_runs = []
    for _ in range(rounds if not args.no_cargo else 1):
        if not args.no_cargo:
            cargo_bench("preprocess")
        our_runs.append({key: criterion("preprocess", key) for key in ops})
        cv_runs.append(time_opencv(ops))
    print(f"OpenCV {cv2.__version__}, 1920x1080 (uw_1080p_10_inv), single thread; {len(our_runs)} "
          f"seamark and {len(cv_runs)} OpenCV runs, alternating; lowest median and best of each side; "
          f"ratio = seamark / OpenCV (< 1: seamark faster)\n")
    print("| operation | seamark median (ms) | OpenCV median (ms) | ratio | seamark best (ms) | OpenCV best (ms) | ratio |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for key, (label, _) in ops.items():
        ours_med = min(run[key][0] for run in our_runs)
        ours_best = min(run[key][1] for run in our_runs)
        cv_med = min(run[key][0] for run in cv_runs)
        cv_best = min(run[key][1] for run in cv_runs)
        print(f"| {label} | {ours_med * 1e3:.3f} | {cv_med * 1e3:.3f} | {ours_med / cv_med:.2f} "
              f"| {ours_best * 1e3:.3f} | {cv_best * 1e3:.3f} | {ours_best / cv_best:.2f} |")


if __name__ == "__main__":
    main()
