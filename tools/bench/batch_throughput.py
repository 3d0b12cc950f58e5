#!/usr/bin/env python3
"""Batch throughput on 1080p frames: `seamark detect` with 1 and 2 threads against a Python loop
over OpenCV 4.14 (cv2.imread + ArucoDetector.detectMarkers) on the same PNG files, with default
parameters (+ detectInvertedMarker) and with the iterative method (52 detections per frame).
Wall-clock time of the whole batch, best of --rounds runs; decoding included on both sides.

Usage: tools/oracle/.venv/bin/python tools/bench/batch_throughput.py [--frames 24] [--rounds 3]
(builds target/release/seamark first if needed)
"""

import argparse
import os
import shutil
import subprocess
import tempfile
import time

import cv2

from benchlib import ROOT

SOURCES = ["uw_1080p_10_inv", "uw_1080p_1_inv"]


def make_batch(n):
    d = tempfile.mkdtemp(prefix="seamark-batch-")
    for i in range(n):
        src = os.path.join(ROOT, "tests", "fixtures", "gray", f"{SOURCES[i % len(SOURCES)]}.png")
        shutil.copy(src, os.path.join(d, f"frame_{i:04d}.png"))
    return d


def best_of(rounds, f):
    best = float("inf")
    for _ in range(rounds):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def opencv_loop(files, iterative, threads):
    cv2.setNumThreads(threads)
    p = cv2.aruco.DetectorParameters()
    p.detectInvertedMarker = not iterative
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), p)
    for f in files:
        g = cv2.imread(f, cv2.IMREAD_GRAYSCALE)
        if iterative:
            for t in range(0, 256, 5):
                det.detectMarkers(cv2.blur(cv2.threshold(g, t, 255, cv2.THRESH_BINARY_INV)[1], (3, 3)))
        else:
            det.detectMarkers(g)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=24)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)
    exe = os.path.join(ROOT, "target", "release", "seamark")
    d = make_batch(args.frames)
    files = sorted(os.path.join(d, f) for f in os.listdir(d))
    try:
        print(f"{args.frames} frames of 1920x1080 (PNG), best of {args.rounds} runs, frames per second "
              f"(higher is better); OpenCV {cv2.__version__}\n")
        print("| method | seamark --jobs 1 | seamark --jobs 2 | 2 threads / 1 | OpenCV loop, 1 thread | OpenCV loop, 2 threads | seamark 2 threads / OpenCV 2 threads |")
        print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
        for label, flags, iterative in [("default + detectInvertedMarker", ["--inverted"], False),
                                        ("iterative (52 thresholds)", ["--method", "iterative"], True)]:
            def ours(jobs):
                return lambda: subprocess.run([exe, "detect", "--dict", "4x4_50", *flags, "-q", "--jobs", str(jobs), d],
                                              check=True, stdout=subprocess.DEVNULL)
            r1 = args.frames / best_of(args.rounds, ours(1))
            r2 = args.frames / best_of(args.rounds, ours(2))
            o1 = args.frames / best_of(args.rounds, lambda: opencv_loop(files, iterative, 1))
            o2 = args.frames / best_of(args.rounds, lambda: opencv_loop(files, iterative, 2))
            print(f"| {label} | {r1:.1f} | {r2:.1f} | {r2 / r1:.2f}x | {o1:.1f} | {o2:.1f} | {r2 / o2:.1f}x |")
    finally:
        shutil.rmtree(d)


if __name__ == "__main__":
    main()
