#!/usr/bin/env python3
"""Whole runs on noisy 1080p frames: `seamark detect --jobs 1` against a Python loop over OpenCV
4.14 (cv2.imread + the same pre-processing + ArucoDetector.detectMarkers, one thread) on the same
PNG files, in the same run, per method; checks that both give identical markers on every frame
and prints the table of issue 18 (seamark, OpenCV, ratio, command) and seamark's peak memory.

The frames are the oracle's bench scenes (tools/oracle/seamark_oracle/scenes.py `bench_specs`:
ten markers of 140-300 px on a textured, unevenly lit, cluttered background, Gaussian noise of
sigma 6, three frames of printed markers and three of inverted 3D markers, DICT_4X4_50), rendered
once into target/bench-frames/noisy_1080p/ with their ground truth (truth.json).

Timing: wall clock of the whole seamark process (start-up, file reads, PNG decoding, output
included) against the OpenCV loop from the first imread to the last detection (Python start-up
and `import cv2` excluded), alternating the two sides for --rounds rounds; each side's best run
is reported. Memory: the seamark process's peak resident set (/usr/bin/time), in frame sizes
above a run on a 1x1 image (binary + start-up).

Usage: tools/oracle/.venv/bin/python tools/bench/noisy_vs_opencv.py [--rounds 3] [--cases a,b]
(builds target/release/seamark first)
"""

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time

import cv2
import numpy as np

from benchlib import ROOT

sys.path.insert(0, os.path.join(ROOT, "tools", "oracle"))
from seamark_oracle import scenes  # noqa: E402

FRAMES_DIR = os.path.join(ROOT, "target", "bench-frames", "noisy_1080p")
EXE = os.path.join(ROOT, "target", "release", "seamark")
DICT = "DICT_4X4_50"


def render_frames():
    """Renders the bench scenes unless the cached ones were made from the same specs."""
    specs = scenes.bench_specs()
    digest = hashlib.sha256((json.dumps(specs, sort_keys=True) +
                             open(scenes.__file__, "rb").read().hex()).encode()).hexdigest()
    stamp = os.path.join(FRAMES_DIR, "specs.sha256")
    if os.path.exists(stamp) and open(stamp).read() == digest:
        return sorted(os.path.join(FRAMES_DIR, f"{n}.png") for n in specs)
    os.makedirs(FRAMES_DIR, exist_ok=True)
    truth = {}
    for name, spec in sorted(specs.items()):
        print(f"rendering {name} ...", file=sys.stderr)
        img, t = scenes.render(spec)
        assert img.shape == (1080, 1920)
        cv2.imwrite(os.path.join(FRAMES_DIR, f"{name}.png"), img)
        truth[name] = t
    with open(os.path.join(FRAMES_DIR, "truth.json"), "w") as f:
        json.dump(truth, f, indent=1)
    with open(stamp, "w") as f:
        f.write(digest)
    return sorted(os.path.join(FRAMES_DIR, f"{n}.png") for n in specs)


def detector(inverted=False):
    p = cv2.aruco.DetectorParameters()
    p.detectInvertedMarker = inverted
    return cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, DICT)), p)


def markers(corners, ids):
    if ids is None:
        return []
    return [(int(i), np.asarray(c, dtype=np.float32).reshape(4, 2)) for i, c in zip(ids.reshape(-1), corners)]


def opencv_default(det):
    def run(g):
        corners, ids, _ = det.detectMarkers(g)
        return markers(corners, ids)
    return run


def opencv_clahe(det):
    clahe = cv2.createCLAHE(clipLimit=2.0, tileGridSize=(8, 8))

    def run(g):
        p = cv2.bitwise_not(clahe.apply(g))
        p = cv2.blur(cv2.normalize(p, None, 0, 255, cv2.NORM_MINMAX), (3, 3))
        corners, ids, _ = det.detectMarkers(p)
        return markers(corners, ids)
    return run


def opencv_normalize(det):
    def run(g):
        p = cv2.bitwise_not(cv2.normalize(g, None, 0, 255, cv2.NORM_MINMAX))
        corners, ids, _ = det.detectMarkers(p)
        return markers(corners, ids)
    return run


def opencv_iterative_first(det):
    """The seed paper's method as its authors' code does it: 52 detections, the first t with the
    most markers."""
    def run(g):
        best, best_m = -1, []
        for t in range(0, 256, 5):
            b = cv2.blur(cv2.threshold(g, t, 255, cv2.THRESH_BINARY_INV)[1], (3, 3))
            corners, ids, _ = det.detectMarkers(b)
            m = markers(corners, ids)
            if len(m) > best:
                best, best_m = len(m), m
        return best_m
    return run


CASES = {
    "default": ("default parameters", [], lambda: opencv_default(detector())),
    "inverted": ("default + detectInvertedMarker", ["--inverted"], lambda: opencv_default(detector(True))),
    "clahe": ("`--method clahe`", ["--method", "clahe"], lambda: opencv_clahe(detector())),
    "normalize": ("`--method normalize`", ["--method", "normalize"], lambda: opencv_normalize(detector())),
    "iterative": ("`--method iterative` (52 thresholds, `--select first`)",
                  ["--method", "iterative", "--select", "first"], lambda: opencv_iterative_first(detector())),
}


def seamark_cmd(flags, files):
    return [EXE, "detect", "--dict", "4x4_50", "--jobs", "1", *flags, *files]


def run_seamark(flags, files):
    t0 = time.perf_counter()
    out = subprocess.run(seamark_cmd(flags, files), check=True, capture_output=True, text=True).stdout
    dt = time.perf_counter() - t0
    recs = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    recs = [r for r in recs if "path" in r and "markers" in r]
    assert len(recs) == len(files), (len(recs), out[-500:])
    res = {}
    for r in recs:
        res[r["path"]] = [(m["id"], np.asarray(m["corners"], dtype=np.float32)) for m in r["markers"]]
    return dt, res


def run_opencv(make, files):
    run = make()
    t0 = time.perf_counter()
    res = {}
    for f in files:
        g = cv2.imread(f, cv2.IMREAD_GRAYSCALE)
        res[f] = run(g)
    return time.perf_counter() - t0, res


def same(a, b):
    return len(a) == len(b) and all(i == j and np.array_equal(c, d) for (i, c), (j, d) in zip(a, b))


def peak_rss_kb(cmd):
    r = subprocess.run(["/usr/bin/time", "-f", "%M", *cmd], check=True, capture_output=True, text=True)
    return int(r.stderr.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds of each side (default 3)")
    ap.add_argument("--cases", default=",".join(CASES), help=f"comma-separated, of {','.join(CASES)}")
    ap.add_argument("--no-build", action="store_true", help="use target/release/seamark as it is")
    args = ap.parse_args()
    cases = args.cases.split(",")
    for c in cases:
        if c not in CASES:
            sys.exit(f"unknown case {c!r}; cases: {', '.join(CASES)}")
    if not args.no_build:
        subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)
    cv2.setNumThreads(1)
    files = render_frames()
    truth = json.load(open(os.path.join(FRAMES_DIR, "truth.json")))
    placed = sum(len(v) for v in truth.values())
    rel = [os.path.relpath(f, ROOT) for f in files]

    rows = []
    for c in cases:
        label, flags, make = CASES[c]
        ours, theirs = [], []
        for _ in range(max(1, args.rounds)):
            dt, ours_res = run_seamark(flags, files)
            ours.append(dt)
            dt, cv_res = run_opencv(make, files)
            theirs.append(dt)
        differ = [os.path.basename(f) for f in files if not same(ours_res[f], cv_res[f])]
        found = sum(len(v) for v in ours_res.values())
        rows.append((label, min(ours), min(theirs), found, differ, flags))
        print(f"{c}: seamark {min(ours):.3f} s, OpenCV {min(theirs):.3f} s, {found} markers, "
              f"differing frames: {differ or 'none'}", file=sys.stderr)

    # peak memory of one worker: a 1x1 image for the start-up, then the bench frames
    with tempfile.TemporaryDirectory() as d:
        tiny = os.path.join(d, "tiny.png")
        cv2.imwrite(tiny, np.zeros((1, 1), np.uint8))
        base = peak_rss_kb(seamark_cmd([], [tiny]))
    frame_kb = 1920 * 1080 / 1024

    print(f"{len(files)} frames of 1920x1080 PNG ({placed} markers placed), single thread, whole runs, "
          f"best of {args.rounds} alternating rounds; OpenCV {cv2.__version__}\n")
    print("| case | seamark (s) | OpenCV (s) | speed-up | markers | identical | seamark command |")
    print("| --- | ---: | ---: | ---: | ---: | --- | --- |")
    for label, o, t, found, differ, flags in rows:
        ident = "yes, every frame" if not differ else f"NO: {', '.join(differ)}"
        cmd = " ".join(["seamark", "detect", "--dict", "4x4_50", "--jobs", "1", *flags,
                        "target/bench-frames/noisy_1080p/*.png"])
        print(f"| {label} | {o:.3f} | {t:.3f} | {t / o:.1f}x | {found} | {ident} | `{cmd}` |")
    print()
    print("| case | seamark peak RSS (MB) | above start-up, in 1080p gray frames |")
    print("| --- | ---: | ---: |")
    for c in cases:
        label, flags, _ = CASES[c]
        kb = peak_rss_kb(seamark_cmd(flags, files))
        print(f"| {label} | {kb / 1024:.1f} | {(kb - base) / frame_kb:.1f} (start-up {base / 1024:.1f} MB) |")
    bad = [r for r in rows if r[4]]
    if bad:
        sys.exit("seamark and OpenCV differ: see the table")


if __name__ == "__main__":
    main()
