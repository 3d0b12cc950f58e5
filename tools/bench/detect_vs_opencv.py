#!/usr/bin/env python3
"""Marker detection in seamark (criterion, benches/detect.rs) and OpenCV 4.14's
ArucoDetector.detectMarkers on the same 1920x1080 frames, single thread, in one run; and the
seed paper's iterative method against running OpenCV's detector 52 times (threshold t = 0, 5, ...,
255, inverse binary threshold, 3x3 blur, detect). Prints a table with the speed-ups.

Usage: tools/oracle/.venv/bin/python tools/bench/detect_vs_opencv.py [--rounds N] [--no-cargo]

That the chosen threshold and the markers are identical to OpenCV's on these frames is proven by
tests/detect_parity.rs (fixtures uw_1080p_1_inv, uw_1080p_10_inv, air_1080p_1, air_1080p_10).
"""

import argparse
import os

import cv2

from benchlib import ROOT, cargo_bench, criterion, time_calls

FRAMES = [("air_1080p_1", "DICT_6X6_250"), ("air_1080p_10", "DICT_6X6_250"),
          ("uw_1080p_1_inv", "DICT_4X4_50"), ("uw_1080p_10_inv", "DICT_4X4_50")]


def gray(name):
    p = os.path.join(ROOT, "tests", "fixtures", "gray", f"{name}.png")
    if not os.path.exists(p):
        p = os.path.join(ROOT, "tests", "fixtures", "images", "synthetic", f"{name}.png")
    g = cv2.imread(p, cv2.IMREAD_UNCHANGED)
    assert g is not None and g.shape == (1080, 1920), p
    return g


def detector(dict_name, inverted=False):
    p = cv2.aruco.DetectorParameters()
    p.detectInvertedMarker = inverted
    return cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dict_name)), p)


def opencv_iterative(det, g):
    counts = []
    for t in range(0, 256, 5):
        b = cv2.blur(cv2.threshold(g, t, 255, cv2.THRESH_BINARY_INV)[1], (3, 3))
        _, ids, _ = det.detectMarkers(b)
        counts.append(0 if ids is None else len(ids))
    return counts


def cases():
    for name, d in FRAMES:
        g = gray(name)
        det = detector(d)
        yield ("detect", f"default_{name}"), f"default parameters, {name}", lambda det=det, g=g: det.detectMarkers(g)
        if name.startswith("uw_"):
            inv = detector(d, True)
            yield ("detect", f"inverted_{name}"), f"detectInvertedMarker, {name}", lambda det=inv, g=g: det.detectMarkers(g)
    for name, d in FRAMES:
        if name.startswith("uw_"):
            g, det = gray(name), detector(d)
            yield ("iterative", name), f"iterative method (52 detections), {name}", lambda det=det, g=g: opencv_iterative(det, g)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--no-cargo", action="store_true", help="use the last criterion results")
    ap.add_argument("--rounds", type=int, default=2,
                    help="rounds of (OpenCV, cargo bench); each side reports its lowest median (default 2)")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    todo = list(cases())
    # Alternate the two sides so that a slow spell of the machine hits both; the lowest median
    # of each side over the rounds is reported.
    ours = {k: [] for k, _, _ in todo}
    cv = {k: [] for k, _, _ in todo}
    for _ in range(max(1, args.rounds)):
        for k, _, f in todo:
            cv[k].append(time_calls(f, budget=2.0, min_calls=3)[0])
        if not args.no_cargo:
            cargo_bench("detect")
        for k, _, _ in todo:
            ours[k].append(criterion(*k)[0])
    print(f"OpenCV {cv2.__version__} vs seamark, 1920x1080, single thread (RAYON_NUM_THREADS=1, "
          f"cv2.setNumThreads(1)); lowest median of {max(1, args.rounds)} alternating rounds; "
          "speed-up = OpenCV / seamark\n")
    print("| case | seamark (ms) | OpenCV (ms) | speed-up |")
    print("| --- | ---: | ---: | ---: |")
    for key, label, _ in todo:
        a, b = min(ours[key]), min(cv[key])
        print(f"| {label} | {a * 1e3:.1f} | {b * 1e3:.1f} | {b / a:.1f}x |")

if __name__ == "__main__":
    main()
