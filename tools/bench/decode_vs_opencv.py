#!/usr/bin/env python3
"""Times reading 1920x1080 JPEGs and gray PNGs in seamark (criterion, benches/decode.rs: file read + decode, both
reads) and in OpenCV 4.14 (cv2.imread with IMREAD_GRAYSCALE, and imread IMREAD_COLOR followed by
cvtColor BGR2GRAY) on the same files, in one run, single-threaded, and prints a table with the ratio.

Usage (needs the oracle's Python with cv2, e.g. tools/oracle/.venv):

    tools/oracle/.venv/bin/python tools/bench/decode_vs_opencv.py [--no-cargo] [--rounds N]

Same method as preprocess_vs_opencv.py: OpenCV first, then N rounds of (`cargo bench -p seamark-benches --bench
decode`, OpenCV); each side reports its lowest median and its best over its runs. libjpeg-turbo
uses its AVX2 code here (SIMD IDCT, upsampling and colour conversion); seamark's IDCT is compiled
for AVX2 through run-time dispatch, the rest is portable Rust.
"""

import argparse
import os
import re

import cv2

from benchlib import ROOT, cargo_bench, criterion, time_calls


def bench_files():
    """(name, path) of benches/decode.rs's FILES table, so both sides read the same files."""
    src = open(os.path.join(ROOT, "benches", "decode.rs")).read()
    return re.findall(r'\(\s*"([a-z0-9_]+)",\s*"([^"]+\.(?:jpg|png))",?\s*\)', src)


def opencv_reads(path):
    def gray():
        return cv2.imread(path, cv2.IMREAD_GRAYSCALE)

    def color():
        return cv2.cvtColor(cv2.imread(path, cv2.IMREAD_COLOR), cv2.COLOR_BGR2GRAY)

    return {"grayscale": gray, "color": color}


def time_opencv(files):
    out = {}
    for name, rel in files:
        for read, f in opencv_reads(os.path.join(ROOT, rel)).items():
            out[(name, read)] = time_calls(f, 0.6)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--no-cargo", action="store_true", help="use the last criterion results")
    ap.add_argument("--rounds", type=int, default=2,
                    help="rounds of (cargo bench, OpenCV) after a first OpenCV run (default 2)")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    files = bench_files()
    assert files, "no files parsed from benches/decode.rs"
    keys = [(name, read) for name, _ in files for read in ("grayscale", "color")]
    cv_runs = [time_opencv(files)]
    our_runs = []
    for _ in range(max(1, args.rounds) if not args.no_cargo else 1):
        if not args.no_cargo:
            cargo_bench("decode")
        our_runs.append({k: criterion("decode", f"{k[0]}_{k[1]}") for k in keys})
        cv_runs.append(time_opencv(files))
    print(f"OpenCV {cv2.__version__} imread vs seamark::decode, 1920x1080 JPEGs and PNGs, single thread; "
          f"{len(our_runs)} seamark and {len(cv_runs)} OpenCV runs, alternating; lowest median and "
          f"best of each side; ratio = seamark / OpenCV (< 1: seamark faster)\n")
    print("| file | read | seamark median (ms) | OpenCV median (ms) | ratio | seamark best (ms) | OpenCV best (ms) | ratio |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for k in keys:
        om = min(r[k][0] for r in our_runs)
        ob = min(r[k][1] for r in our_runs)
        cm = min(r[k][0] for r in cv_runs)
        cb = min(r[k][1] for r in cv_runs)
        print(f"| {k[0]} | {k[1]} | {om * 1e3:.2f} | {cm * 1e3:.2f} | {om / cm:.2f} "
              f"| {ob * 1e3:.2f} | {cb * 1e3:.2f} | {ob / cb:.2f} |")


if __name__ == "__main__":
    main()
