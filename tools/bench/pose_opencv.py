#!/usr/bin/env python3
"""Times OpenCV 4.14's solvePnP (SOLVEPNP_IPPE_SQUARE, SOLVEPNP_ITERATIVE) on the inputs of
seamark's pose benchmark (the 120 marker cases of tests/fixtures/golden/pose/markers.json),
single-threaded, and prints a table against seamark's criterion results.

Usage:
    cargo bench -p seamark-benches --bench pose                      # seamark, writes target/criterion/pose/...
    /path/to/venv/bin/python tools/bench/pose_opencv.py

The OpenCV times are per call from Python (cv2.solvePnP with float64 object points, float32
corners, as the oracle calls it), so they include the binding's argument conversion (~1 us).
"""

import json
import os
import statistics
import sys
import time

import cv2
import numpy as np

from benchlib import criterion_or_none

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
CASES = os.path.join(ROOT, "tests", "fixtures", "golden", "pose", "markers.json")


def load_cases():
    with open(CASES) as f:
        cases = json.load(f)
    out = []
    for c in cases:
        cam = c["camera"]
        k = np.array([[cam["fx"], 0, cam["cx"]], [0, cam["fy"], cam["cy"]], [0, 0, 1]], dtype=np.float64)
        d = np.array(cam["dist"], dtype=np.float64) if cam["dist"] else None
        h = c["marker_length"] / 2
        obj = np.array([[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]], dtype=np.float64)
        img = np.array(c["corners"], dtype=np.float32).reshape(4, 1, 2)
        out.append((obj, img, k, d))
    return out


def time_opencv(cases, flags, repeats=30):
    """Median over `repeats` runs of the mean time per marker (seconds)."""
    per_marker = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for obj, img, k, d in cases:
            cv2.solvePnP(obj, img, k, d, flags=flags)
        per_marker.append((time.perf_counter() - t0) / len(cases))
    return statistics.median(per_marker)


def seamark_time(name, n):
    r = criterion_or_none("pose", name)
    return None if r is None else r[0] / n


def main():
    cv2.setNumThreads(1)
    cases = load_cases()
    n = len(cases)
    rows = [
        ("IPPE_SQUARE", cv2.SOLVEPNP_IPPE_SQUARE, "ippe_square_120_markers"),
        ("ITERATIVE", cv2.SOLVEPNP_ITERATIVE, "iterative_120_markers"),
    ]
    print(f"OpenCV {cv2.__version__}, {n} markers, cv2.setNumThreads(1); times per marker")
    print(f"{'method':<12} {'OpenCV (µs)':>12} {'seamark (µs)':>13} {'OpenCV / seamark':>17}")
    for label, flags, bench in rows:
        time_opencv(cases, flags, repeats=3)  # warm-up
        ocv = time_opencv(cases, flags)
        sm = seamark_time(bench, n)
        if sm is None:
            print(f"{label:<12} {ocv * 1e6:>12.2f} {'(run cargo bench -p seamark-benches --bench pose)':>31}")
        else:
            print(f"{label:<12} {ocv * 1e6:>12.2f} {sm * 1e6:>13.2f} {ocv / sm:>16.1f}x")


if __name__ == "__main__":
    sys.exit(main())
