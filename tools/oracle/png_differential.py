"""A random differential of seamark's PNG reads against OpenCV's (not a golden stage: a search).

Writes PNG files of every colour type with 0-3 random ancillary chunks (malformed half of the
time; before the palette position, before the data and after it), reads each with
`cv2.imread` (IMREAD_GRAYSCALE, and IMREAD_COLOR then cvtColor) and with `seamark preprocess
gray --read grayscale|color`, and prints every read where the two differ:

* `pixels differ` or `seamark refuses, OpenCV reads`: a parity bug (exit status 1);
* `OpenCV refuses, seamark reads`: OpenCV 4.14's own chunk walk refuses a few files that
  seamark reads (a bKGD of other than 1, 2 or 6 bytes before the data, an acTL of other than
  8 bytes or of no frames, an fcTL with a dispose operation above 2; `io::png_benign`), counted
  and listed by chunk kind, not an error.

Run from the repository root after `cargo build --release`:
    tools/oracle/.venv/bin/python tools/oracle/png_differential.py [--seed N] [--count K]
Found the gamma rules of `io::png_gray::file_gamma` and the chunks of `io::png_benign`.
"""

import argparse
import os
import struct
import subprocess
import sys
import tempfile
import zlib

import cv2
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from seamark_oracle import pngfile  # noqa: E402

KINDS = [b"gAMA", b"sRGB", b"cHRM", b"pHYs", b"sBIT", b"bKGD", b"tIME", b"tEXt", b"eXIf", b"cICP",
         b"mDCV", b"cLLI", b"hIST", b"sPLT", b"prVt", b"iCCP", b"zTXt", b"iTXt", b"oFFs", b"sCAL",
         b"tRNS", b"acTL", b"fcTL"]
FIXED = {b"gAMA": 4, b"sRGB": 1, b"cHRM": 32, b"pHYs": 9, b"cICP": 4, b"mDCV": 24, b"cLLI": 8,
         b"tIME": 7, b"acTL": 8, b"fcTL": 26}


def chunk_body(r, kind, w, h):
    """Random bytes; half of the time of the kind's length, or a well-formed compressed body."""
    data = bytes(int(v) for v in r.integers(0, 256, int(r.integers(0, 40))))
    if r.integers(0, 2) == 0:
        if kind in FIXED:
            data = bytes(int(v) for v in r.integers(0, 256, FIXED[kind]))
        if kind == b"gAMA":
            data = struct.pack(">I", int(r.choice([0, 1, 15, 45455, 100000, 220000, 2**31 - 1, 2**31])))
        if kind == b"sRGB":
            data = bytes([int(r.integers(0, 6))])
        if kind == b"fcTL":
            data = struct.pack(">IIIIIHHBB", int(r.integers(0, 3)), w, h, 0, 0, 1, 10,
                               int(r.integers(0, 3)), int(r.integers(0, 2)))
        if kind == b"acTL":
            data = struct.pack(">II", int(r.integers(1, 3)), 0)
        if kind in (b"iCCP", b"zTXt"):
            data = b"k\x00\x00" + zlib.compress(data)
    return data


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--count", type=int, default=300, help="files (two reads each)")
    ap.add_argument("--seamark", default="target/release/seamark")
    ap.add_argument("--keep", metavar="DIR", help="write the files here (default: a temporary directory)")
    args = ap.parse_args()
    r = np.random.default_rng(args.seed)
    bugs, refused_by_opencv = [], {}
    with tempfile.TemporaryDirectory() as scratch:
        tmp = args.keep or scratch
        os.makedirs(tmp, exist_ok=True)
        for i in range(args.count):
            ct = [0, 2, 3, 4, 6][int(r.integers(0, 5))]
            bd = 8 if ct in (2, 6) or r.integers(0, 2) else (16 if ct != 3 else 4)
            h, w = int(r.integers(1, 12)), int(r.integers(1, 12))
            ch = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[ct]
            top = {8: 256, 16: 65536, 4: 16}[bd]
            samples = r.integers(0, top, (h, w, ch), dtype=np.int64)
            palette = [tuple(int(v) for v in r.integers(0, 256, 3)) for _ in range(16)] if ct == 3 else None
            places = ([], [], [])  # before the palette's place, before the data, after it
            for _ in range(int(r.integers(0, 4))):
                kind = KINDS[int(r.integers(0, len(KINDS)))]
                places[int(r.integers(0, 3))].append((kind, chunk_body(r, kind, w, h)))
            data = pngfile.png_bytes(samples if ch > 1 else samples[:, :, 0], ct, bd, palette=palette,
                                     before_plte=places[0], after_plte=places[1], after_idat=places[2])
            path = os.path.join(tmp, f"c{i}.png")
            with open(path, "wb") as f:
                f.write(data)
            desc = " | ".join(",".join(k.decode() for k, _ in p) or "-" for p in places)
            for mode, flag in (("grayscale", cv2.IMREAD_GRAYSCALE), ("color", cv2.IMREAD_COLOR)):
                cv = cv2.imread(path, flag)
                if cv is not None and mode == "color":
                    cv = cv2.cvtColor(cv, cv2.COLOR_BGR2GRAY)
                out = os.path.join(tmp, "out.png")
                run = subprocess.run([args.seamark, "preprocess", "gray", "--read", mode, path, out],
                                     capture_output=True, text=True)
                ours = cv2.imread(out, cv2.IMREAD_UNCHANGED) if run.returncode == 0 else None
                line = f"file {i} (colour type {ct}, {bd}-bit; chunks {desc}) {mode} read"
                if cv is None and ours is not None:
                    for k in {k for p in places[:2] for k, _ in p}:
                        refused_by_opencv[k.decode()] = refused_by_opencv.get(k.decode(), 0) + 1
                elif cv is not None and ours is None:
                    bugs.append(f"{line}: seamark refuses, OpenCV reads: {run.stderr.strip()[:120]}")
                elif cv is not None and not np.array_equal(cv, ours):
                    bugs.append(f"{line}: pixels differ")
    for b in bugs:
        print(b)
    print(f"{2 * args.count} reads: {len(bugs)} differences; OpenCV refuses and seamark reads "
          f"files with (chunk kind: reads) {dict(sorted(refused_by_opencv.items()))}")
    sys.exit(1 if bugs else 0)


if __name__ == "__main__":
    main()
