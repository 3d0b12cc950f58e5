#!/usr/bin/env python3
"""OpenCV 4.14's per-candidate cost of bit extraction, for comparison with `cargo bench -p seamark-benches --bench bits`.

Times, single-threaded, on the detector candidates of the 1080p fixtures recorded in
tests/fixtures/golden/bits.json (the same quads benches/bits.rs uses):

  seq   getPerspectiveTransform + warpPerspective(INTER_NEAREST) + meanStdDev + threshold(OTSU),
        the calls `_extractCellPixelRatio` makes before counting cells (Python-call overhead
        included);
  call  the same four calls on a 1 x 1 "canonical image" (almost no work): an estimate of the
        Python-binding overhead, so seq - call approximates OpenCV's native cost of the sequence.

  warp  warpPerspective(INTER_NEAREST) alone to a 1024 x 1024 image from the same quad, in ns per
        output pixel (call overhead negligible): compare with benches/bits.rs
        `warp_perspective_nearest/1024`.

  identify  Dictionary.identify(ratios, 0.6, 0.49) on a code that matches no marker (a full scan
        of the dictionary; one binding call of ~1 us overhead): compare with benches/bits.rs
        `identify_full_scan/<dictionary>` (same pseudo-random code).

Per-cell countNonZero is left out: from Python they would cost one call
per cell. Usage: /tmp/ocv/bin/python tools/bench/bits.py  (run next to the Rust bench, same load).
"""

import json
import os
import sys
import time

import cv2
import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools", "oracle"))
from seamark_oracle.corpus import opencv_gray  # noqa: E402


def sequence(gray, quads, side):
    dst = np.array([[0, 0], [side - 1, 0], [side - 1, side - 1], [0, side - 1]], np.float32)
    c = max(side // 2 - 1, 0)
    for q in quads:
        m = cv2.getPerspectiveTransform(q, dst)
        canonical = cv2.warpPerspective(gray, m, (side, side), flags=cv2.INTER_NEAREST)
        cv2.meanStdDev(canonical[c:side - c, c:side - c] if c else canonical)
        cv2.threshold(canonical, 125, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)


def best_of(f, repeat=30):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    cv2.setNumThreads(1)
    golden = json.load(open(os.path.join(ROOT, "tests", "fixtures", "golden", "bits.json")))
    manifest = {f["name"]: f for f in
                json.load(open(os.path.join(ROOT, "tests", "fixtures", "manifest.json")))["fixtures"]}
    for name in ("air_1080p_10", "uw_1080p_10_inv"):
        gray, _ = opencv_gray(os.path.join(ROOT, manifest[name]["file"]))
        quads = [np.array([float(v) for v in q["corners"].split()], np.float32).reshape(4, 2)
                 for q in golden["quads"]
                 if q["image"] == name and q["origin"] in ("candidate", "rejected")]
        n = cv2.aruco.getPredefinedDictionary(
            getattr(cv2.aruco, golden["images"][name]["dictionary"])).markerSize
        side = (n + 2) * 4
        seq = best_of(lambda: sequence(gray, quads, side)) / len(quads)
        call = best_of(lambda: sequence(gray, quads, 1)) / len(quads)
        print(f"{name}: {len(quads)} candidates, {side}x{side} canonical: "
              f"seq {seq * 1e6:.2f} us, call overhead {call * 1e6:.2f} us, "
              f"native estimate {(seq - call) * 1e6:.2f} us per candidate")
        big = 1024
        dst = np.array([[0, 0], [big - 1, 0], [big - 1, big - 1], [0, big - 1]], np.float32)
        m = cv2.getPerspectiveTransform(quads[0], dst)
        warp = best_of(lambda: cv2.warpPerspective(gray, m, (big, big), flags=cv2.INTER_NEAREST), 20)
        print(f"{name}: warpPerspective INTER_NEAREST {big}x{big} from candidate 0: "
              f"{warp * 1e3:.2f} ms, {warp / big / big * 1e9:.2f} ns per pixel")


def no_match_code(n):
    """The pseudo-random 0/1 code benches/bits.rs uses (an LCG), as float32 ratios."""
    z, bits = 0x9E3779B97F4A7C15, []
    for _ in range(n * n):
        z = (z * 6364136223846793005 + 1) % 2**64
        bits.append(float(z >> 63))
    return np.array(bits, np.float32).reshape(n, n)


def identify_scans():
    for name in ("DICT_4X4_50", "DICT_6X6_250", "DICT_APRILTAG_36h10"):
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
        code = no_match_code(d.markerSize)
        found = d.identify(code, 0.6, 0.49)[0]
        t = best_of(lambda: [d.identify(code, 0.6, 0.49) for _ in range(100)]) / 100
        print(f"Dictionary.identify {name} ({d.bytesList.shape[0]} markers, "
              f"{'match' if found else 'full scan'}): {t * 1e6:.2f} us")


if __name__ == "__main__":
    identify_scans()
    main()
