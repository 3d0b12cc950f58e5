#!/usr/bin/env python3
"""Where seamark's time goes on the noisy 1080p frames, by pipeline stage, for each case of
`noisy_vs_opencv.py` (the same commands, single thread).

For each case: `perf record -e cpu-clock` of the command (the six frames, repeated `--repeat`
times so that the short cases get enough samples; the iterative method's run, twenty times
longer, takes them once), then every sample's address resolved with
`addr2line -i` through the inlining chain to the innermost frame that is neither the standard
library nor `pulp`'s dispatch wrappers: its source file (and, in the contour finder, its
function) names the stage. That is what separates the generic `pulp` dispatch functions and
closures that `perf report` lumps together (`V3::vectorize::imp`, `call_mut`): the adaptive
threshold's kernel, CLAHE's blend, the sweep, `approxPolyDP`'s search all run inside such
functions.

Prints one table: the share of samples per stage and case (shares only: on a shared machine the
seconds under `perf` say little; take them from `noisy_vs_opencv.py`'s table). Needs `perf`
(Debian: linux-perf), binutils' `addr2line` and `nm`, and a release binary with debug
information (the workspace's release profile has it). Usage:

    tools/oracle/.venv/bin/python tools/bench/noisy_profile.py [--repeat 10] [--no-build]

(any Python 3 works; the frames are rendered by `noisy_vs_opencv.py` on first use, which needs
the oracle's venv.)
"""

import argparse
import collections
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
FRAMES = os.path.join(ROOT, "target", "bench-frames", "noisy_1080p")
BIN = os.path.join(ROOT, "target", "release", "seamark")
FREQ = 999

CASES = [
    ("default", []),
    ("inverted", ["--inverted"]),
    ("clahe", ["--method", "clahe"]),
    ("normalize", ["--method", "normalize"]),
    ("iterative", ["--method", "iterative", "--select", "first"]),
]

# Stages in the order printed; (stage, test on (file, function)).
CONTOUR_FUNCTIONS = [
    ("contour tracing", ("Tracer::trace",)),
    ("specks (window, fill, isolated pixels, short holes)",
     ("settle_in_window", "erase_if_small", "Tracer::isolated", "fill_if_short_hole")),
]
STAGES = [
    "PNG decoding",
    "CLAHE",
    "normalise / invert table",
    "3×3 blur",
    "sweep (threshold + blur)",
    "adaptive threshold",
    "contour tracing",
    "specks (window, fill, isolated pixels, short holes)",
    "contour scan (and the rest of the finder)",
    "approxPolyDP",
    "candidates, bits, refinement, pose",
    "allocation, memset, memcpy (libc)",
    "kernel",
    "other",
]

STD_PATH = re.compile(r"/rustc/[0-9a-f]+/library/|/library/(core|alloc|std)/src/")
CRATE_PATH = re.compile(r"/registry/src/[^/]+/([A-Za-z0-9_\-]+?)-\d+\.\d+\.\d+[^/]*/")


def stage_of_file(rel, func, frames):
    """The stage of seamark's source file `rel` (relative to src/), `func` the function of that
    frame, `frames` the whole chain (for the contour finder's functions)."""
    if rel.startswith("io/png") or rel.startswith("io/decode"):
        return "PNG decoding"
    if rel == "preprocess/clahe.rs":
        return "CLAHE"
    if rel in ("preprocess/normalize.rs", "preprocess/invert.rs"):
        return "normalise / invert table"
    if rel == "preprocess/blur.rs":
        return "3×3 blur"
    if rel == "preprocess/methods.rs":
        sweep = ("threshold_blur", "weep", "row_counts", "count_to_pixel", "terative")
        if any(n in f for f, _ in frames for n in sweep) or any(n in func for n in sweep):
            return "sweep (threshold + blur)"
        return "normalise / invert table"
    if rel.startswith("preprocess/adaptive") or rel == "preprocess/threshold.rs":
        return "adaptive threshold"
    if rel == "contours.rs":
        # The contour finder's helpers are inlined into its stages: the first named function
        # of the chain (innermost first) decides.
        for f, _ in frames:
            for stage, names in CONTOUR_FUNCTIONS:
                if any(n in f for n in names):
                    return stage
        return "contour scan (and the rest of the finder)"
    if rel == "polygon.rs":
        return "approxPolyDP"
    if rel.split("/")[0] in ("candidates.rs", "bits.rs", "warp.rs", "refine.rs", "detection.rs",
                             "dictionary.rs", "pose", "geometry.rs", "detector.rs"):
        return "candidates, bits, refinement, pose"
    return "other"


# When addr2line's inlining chain has no file of ours (its line tables put an inlined library
# call's location on the caller), the function name decides: module path -> source file.
MODULE_FILES = [
    ("seamark::contours::", "contours.rs"),
    ("seamark::polygon::", "polygon.rs"),
    ("seamark::preprocess::clahe", "preprocess/clahe.rs"),
    ("seamark::preprocess::normalize", "preprocess/normalize.rs"),
    ("seamark::preprocess::blur", "preprocess/blur.rs"),
    ("seamark::preprocess::methods", "preprocess/methods.rs"),
    ("seamark::preprocess::adaptive", "preprocess/adaptive_fast.rs"),
    ("seamark::io::png", "io/png_gray8.rs"),
    ("seamark::candidates", "candidates.rs"),
    ("seamark::bits", "bits.rs"),
    ("seamark::warp", "warp.rs"),
    ("seamark::refine", "refine.rs"),
]


def stage_of(frames, dso, sym):
    """The stage of one sample: `frames` is addr2line's inlining chain, innermost first, each
    (function, file)."""
    if dso == "[kernel.kallsyms]" or sym.startswith("[k]"):
        return "kernel"
    if "libc" in dso:
        return "allocation, memset, memcpy (libc)"
    for func, path in frames:
        if STD_PATH.search(path):
            continue
        m = CRATE_PATH.search(path)
        if m:
            crate = m.group(1)
            if crate == "pulp":
                continue
            if crate in ("fdeflate", "png", "crc32fast", "simd-adler32", "miniz_oxide"):
                return "PNG decoding"
            return "other"
        p = path.replace("\\", "/")
        if "/src/" not in p:
            continue
        rel = p.split("/src/", 1)[1]
        # Shared helpers (saturation, the dispatch) belong to their caller.
        if rel in ("preprocess/mod.rs", "simd.rs"):
            continue
        return stage_of_file(rel, func, frames)
    names = [f for f, _ in frames] + [sym]
    for name in names:
        for prefix, rel in MODULE_FILES:
            if prefix in name:
                return stage_of_file(rel, name, frames)
        if "fdeflate" in name or "crc32fast" in name:
            return "PNG decoding"
    return "other"


def record(args, repeat, data, freq):
    files = sorted(os.path.join(FRAMES, f) for f in os.listdir(FRAMES) if f.endswith(".png"))
    cmd = [BIN, "detect", "--dict", "4x4_50", "--jobs", "1", "-q", *args, *(files * repeat)]
    subprocess.run(["perf", "record", "-q", "-e", "cpu-clock", "-F", str(freq), "-o", data, "--", *cmd],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env={**os.environ, "RAYON_NUM_THREADS": "1"})
    return len(files) * repeat


def samples(data):
    """(address in the binary or None, dso, symbol) per sample."""
    out = subprocess.run(["perf", "script", "-i", data, "-F", "ip,sym,symoff,dso", "--no-demangle"],
                         check=True, capture_output=True, text=True).stdout
    rows = []
    for line in out.splitlines():
        line = line.strip()
        if not line:
            continue
        m = re.match(r"([0-9a-f]+)\s+(.*?)\+0x([0-9a-f]+)\s+\((.*)\)$", line)
        if m:
            rows.append((m.group(2), int(m.group(3), 16), m.group(4)))
        else:
            m = re.match(r"([0-9a-f]+)\s+(.*)\s+\((.*)\)$", line)
            rows.append((m.group(2) if m else line, None, m.group(3) if m else ""))
    return rows


def symbol_addresses():
    out = subprocess.run(["nm", "--defined-only", BIN], check=True, capture_output=True, text=True).stdout
    addr = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3:
            addr.setdefault(parts[2], int(parts[0], 16))
    return addr


def resolve(addresses):
    """addr2line's inlining chain for each address: {addr: [(function, file), ...]}."""
    addresses = sorted(addresses)
    if not addresses:
        return {}
    # -a: each answer starts with the address asked for, then (function, file:line) pairs.
    out = subprocess.run(["addr2line", "-e", BIN, "-a", "-f", "-i", "-C"],
                         input="".join(f"{a:x}\n" for a in addresses), check=True,
                         capture_output=True, text=True).stdout.splitlines()
    chains, cur, i = {}, None, 0
    while i < len(out):
        line = out[i]
        if line.startswith("0x") and (i + 1 >= len(out) or not out[i + 1].startswith("0x")) \
                and re.fullmatch(r"0x[0-9a-f]+", line):
            cur = chains.setdefault(int(line, 16), [])
            i += 1
            continue
        if cur is not None and i + 1 < len(out):
            cur.append((line, out[i + 1].rsplit(":", 1)[0]))
        i += 2
    return chains


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=10, help="times the six frames are given (default 10)")
    ap.add_argument("--no-build", action="store_true", help="profile target/release/seamark as it is")
    ap.add_argument("--cases", default=",".join(c for c, _ in CASES),
                    help="comma-separated subset of " + ", ".join(c for c, _ in CASES))
    ap.add_argument("--explain", action="store_true", help="list what the 'other' row holds")
    ap.add_argument("--frequency", type=int, default=FREQ, help=f"samples per second (default {FREQ})")
    a = ap.parse_args()
    if not os.path.isdir(FRAMES):
        sys.exit(f"no frames in {FRAMES}: run tools/bench/noisy_vs_opencv.py once first")
    if not a.no_build:
        subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    wanted = a.cases.split(",")
    syms = symbol_addresses()
    table = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, args in CASES:
            if name not in wanted:
                continue
            data = os.path.join(tmp, name + ".data")
            repeat = 1 if name == "iterative" else a.repeat
            frames = record(args, repeat, data, a.frequency)
            rows = samples(data)
            addrs = {syms[s] + off for s, off, dso in rows if off is not None and s in syms and "seamark" in dso}
            chains = resolve(addrs)
            counts, unplaced = collections.Counter(), collections.Counter()
            for s, off, dso in rows:
                frames_of = chains.get(syms.get(s, -1) + off, []) if off is not None and s in syms else []
                st = stage_of(frames_of, dso, s)
                counts[st] += 1
                if st == "other":
                    inner = next(((f, p) for f, p in frames_of if not STD_PATH.search(p)), None)
                    unplaced[inner or s] += 1
            total = sum(counts.values())
            table[name] = {st: 100.0 * counts[st] / total for st in STAGES}
            print(f"{name}: {total} samples over {frames} frames", file=sys.stderr)
            if a.explain:
                for what, n in unplaced.most_common(8):
                    print(f"  other: {100.0 * n / total:.2f} % {what}", file=sys.stderr)
    names = [n for n, _ in CASES if n in table]
    print("| stage | " + " | ".join(names) + " |")
    print("| --- | " + " | ".join("---:" for _ in names) + " |")
    for st in STAGES:
        if all(table[n][st] < 0.05 for n in names):
            continue
        print(f"| {st} | " + " | ".join(f"{table[n][st]:.1f} %" for n in names) + " |")


if __name__ == "__main__":
    main()
