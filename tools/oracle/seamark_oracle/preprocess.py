"""Pre-processing goldens (issue 3): OpenCV 4.14's output of every operation, for every fixture's
gray image and every random image, over a spread of parameters.

An operation is named by a spec string that the Rust tests parse (tests/preprocess_parity.rs):

    clahe:CLIP:COLSxROWS     cv2.createCLAHE(CLIP, (COLS, ROWS)).apply(g)
    normalize:ALPHA:BETA     cv2.normalize(g, None, ALPHA, BETA, NORM_MINMAX)  (as on an FMA CPU: cpu.py)
    invert                   cv2.bitwise_not(g)
    blur:WxH                 cv2.blur(g, (W, H))            (BORDER_REFLECT_101)
    threshold:T              cv2.threshold(g, T, 255, THRESH_BINARY)
    threshold_inv:T          cv2.threshold(g, T, 255, THRESH_BINARY_INV)
    otsu / otsu_inv          cv2.threshold(g, 0, 255, THRESH_BINARY[_INV] | THRESH_OTSU)
    adaptive:BLOCK:C         cv2.adaptiveThreshold(g, 255, MEAN_C, THRESH_BINARY, BLOCK, C)
    adaptive_inv:BLOCK:C     ... THRESH_BINARY_INV
    method_clahe             blur(normalize(bitwise_not(clahe(2.0, 8x8)), 0, 255), 3x3)
    method_normalize         bitwise_not(normalize(g, 0, 255))

The iterative-threshold sweep (t = 0, 5, ..., 255: THRESH_BINARY_INV at t, then blur 3x3) is
stored per fixture. Digests are the XXH3-128 of the output's row-major pixels (32 hex digits,
common.xxh3_128; the files name it in "digest"): 7 GB of outputs are hashed per run of the
Rust parity tests, and SHA-256 took 75-120 s of that under qemu-user. Outputs of at most SMALL
pixels are also stored in full (hex). The format is
documented in tests/fixtures/README.md.
"""

import os

import cv2
import numpy as np

from . import random_images
from .common import FIXTURES, GOLDEN, ROOT, sha256, write_json, xxh3_128
from .corpus import opencv_gray
from .cpu import normalize_minmax

SMALL = 256
DIGEST = 32
DIGEST_NAME = "xxh3_128"

CLIPS = ["0", "1", "2", "40", "1e12"]
GRIDS = ["1x1", "8x8", "4x6", "16x16"]
NORMALIZE = [("0", "255"), ("10", "200"), ("255", "0"), ("-50", "300"), ("0", "1"), ("100", "100")]
KERNELS = ["1x1", "3x3", "5x5", "7x7", "3x5", "2x1", "1x2", "2x2", "4x6", "1x9", "17x16", "31x31"]
THRESHOLDS = ["0", "5", "127", "250", "255", "-1", "127.5"]
BLOCKS = ["3", "13", "23", "51"]
EXTRA_C = [("13", "-3"), ("13", "2.5"), ("13", "0"), ("3", "-2.5")]
SWEEP = list(range(0, 256, 5))


def op_specs():
    ops = []
    ops += [f"clahe:{c}:{g}" for c in CLIPS for g in GRIDS]
    ops += [f"normalize:{a}:{b}" for a, b in NORMALIZE]
    ops += ["invert"]
    ops += [f"blur:{k}" for k in KERNELS]
    ops += [f"threshold:{t}" for t in THRESHOLDS] + [f"threshold_inv:{t}" for t in THRESHOLDS]
    ops += ["otsu", "otsu_inv"]
    blocks = [(b, "7") for b in BLOCKS] + EXTRA_C
    ops += [f"adaptive:{b}:{c}" for b, c in blocks] + [f"adaptive_inv:{b}:{c}" for b, c in blocks]
    ops += ["method_clahe", "method_normalize"]
    return ops


def wh(s):
    w, h = s.split("x")
    return int(w), int(h)


def run(spec, g):
    name, *args = spec.split(":")
    if name == "clahe":
        return cv2.createCLAHE(float(args[0]), wh(args[1])).apply(g)
    if name == "normalize":
        return normalize_minmax(g, float(args[0]), float(args[1]))
    if name == "invert":
        return cv2.bitwise_not(g)
    if name == "blur":
        return cv2.blur(g, wh(args[0]))
    if name in ("threshold", "threshold_inv"):
        kind = cv2.THRESH_BINARY if name == "threshold" else cv2.THRESH_BINARY_INV
        return cv2.threshold(g, float(args[0]), 255, kind)[1]
    if name in ("otsu", "otsu_inv"):
        kind = cv2.THRESH_BINARY if name == "otsu" else cv2.THRESH_BINARY_INV
        return cv2.threshold(g, 0, 255, kind | cv2.THRESH_OTSU)[1]
    if name in ("adaptive", "adaptive_inv"):
        kind = cv2.THRESH_BINARY if name == "adaptive" else cv2.THRESH_BINARY_INV
        return cv2.adaptiveThreshold(g, 255, cv2.ADAPTIVE_THRESH_MEAN_C, kind, int(args[0]), float(args[1]))
    if name == "method_clahe":
        c = cv2.createCLAHE(2.0, (8, 8)).apply(g)
        n = normalize_minmax(cv2.bitwise_not(c), 0, 255)
        return cv2.blur(n, (3, 3))
    if name == "method_normalize":
        return cv2.bitwise_not(normalize_minmax(g, 0, 255))
    raise ValueError(spec)


def sweep(g):
    out = []
    for t in SWEEP:
        b = cv2.threshold(g, t, 255, cv2.THRESH_BINARY_INV)[1]
        out.append(cv2.blur(b, (3, 3)))
    return out


def digest(img):
    assert img.dtype == np.uint8 and img.ndim == 2
    return xxh3_128(img)[:DIGEST]


def record(g, ops, with_sweep):
    h, w = g.shape
    outs = [run(op, g) for op in ops]
    for o in outs:
        assert o.shape == g.shape, (o.shape, g.shape)
    rec = {
        "width": int(w),
        "height": int(h),
        "min": int(g.min()),
        "max": int(g.max()),
        "otsu": int(cv2.threshold(g, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)[0]),
        "out": [digest(o) for o in outs],
    }
    if g.size <= SMALL:
        rec["pixels"] = [np.ascontiguousarray(o).tobytes().hex() for o in outs]
    if with_sweep:
        rec["sweep"] = [digest(o) for o in sweep(g)]
    return rec


def export():
    cv2.setNumThreads(1)
    ops = op_specs()
    import json

    with open(os.path.join(FIXTURES, "manifest.json")) as f:
        fixtures = json.load(f)["fixtures"]
    with open(os.path.join(GOLDEN, "gray.json")) as f:
        gray = json.load(f)
    fx = {}
    for e in fixtures:
        g, _ = opencv_gray(os.path.join(ROOT, e["file"]))
        assert sha256(g) == gray[e["name"]]["sha256"], e["name"]
        fx[e["name"]] = record(g, ops, True)
    write_json(
        os.path.join(GOLDEN, "preprocess.json"),
        {"digest": DIGEST_NAME, "digest_hex_digits": DIGEST, "small": SMALL, "ops": ops, "sweep_thresholds": SWEEP, "images": fx},
    )
    rnd = {}
    for i, img, _kind in random_images.images():
        rnd[str(i)] = record(img, ops, False)
    write_json(
        os.path.join(GOLDEN, "preprocess_random.json"),
        {"digest": DIGEST_NAME, "digest_hex_digits": DIGEST, "small": SMALL, "ops": ops, "count": random_images.COUNT, "images": rnd},
    )
