"""Random test images, reproduced bit for bit by tests/common/random_images.rs (no image is stored).

Image i uses SplitMix64 stream SEED_BASE + i for its header words and stream
(SEED_BASE + i) ^ PIXEL_STREAM for one word per pixel (row-major). All arithmetic is on
unsigned integers, so both languages agree exactly.
"""

import os

import numpy as np

from .common import GOLDEN, sha256, splitmix64, write_json

COUNT = 240
SEED_BASE = 0x5EA3A4C000000000
PIXEL_STREAM = 0x00000000A5A5A5A5
BLOCK_STREAM = 0x000000005A5A5A5A
KINDS = ["uniform", "narrow", "gradient", "blocks", "binary", "constant", "two_level"]


def header(i):
    return [int(v) for v in splitmix64(SEED_BASE + i, 6)]


def size(i):
    r = header(i)
    if r[1] % 100 < 15:
        return 1 + r[2] % 8, 1 + r[3] % 8
    return 1 + r[2] % 1000, 1 + r[3] % 700


def generate(i):
    """Image i as a (h, w) uint8 array, and its kind."""
    r = header(i)
    kind = KINDS[r[0] % len(KINDS)]
    w, h = size(i)
    seed = SEED_BASE + i
    p = splitmix64(seed ^ PIXEL_STREAM, w * h).reshape(h, w)
    x = np.arange(w, dtype=np.uint64)[None, :]
    y = np.arange(h, dtype=np.uint64)[:, None]
    u64 = np.uint64
    if kind == "uniform":
        v = p & u64(255)
    elif kind == "narrow":
        lo, span = u64(r[4] % 256), u64(r[5] % 32)
        v = np.minimum(lo + p % (span + u64(1)), u64(255))
    elif kind == "gradient":
        gx, gy = u64(r[4] % 512), u64(r[5] % 512)
        v = np.minimum(((x * gx + y * gy) >> u64(6)) + (p & u64(15)), u64(255))
    elif kind in ("blocks", "two_level"):
        bs = 1 + r[4] % 64
        bw = (w + bs - 1) // bs
        bh = (h + bs - 1) // bs
        table = splitmix64(seed ^ BLOCK_STREAM, bw * bh).reshape(bh, bw)
        blocks = table[(y // u64(bs)).astype(np.int64)[:, 0]][:, (x // u64(bs)).astype(np.int64)[0]]
        if kind == "blocks":
            v = blocks & u64(255)
        else:
            lo = u64(r[5] % 128)
            hi = lo + u64(64) + u64((r[5] >> 8) % 64)
            level = np.where((blocks & u64(1)) == u64(1), hi, lo)
            # level + noise in [-16, 15], clamped to 0..255
            noisy = level + (p & u64(31))
            v = np.clip(noisy.astype(np.int64) - 16, 0, 255).astype(np.uint64)
    elif kind == "binary":
        density = u64(r[4] % 8)
        v = np.where((p & u64(7)) < density, u64(255), u64(0))
    else:  # constant
        v = np.full((h, w), u64(r[4] & 255))
    return np.ascontiguousarray(v.astype(np.uint8)), kind


def images():
    for i in range(COUNT):
        img, kind = generate(i)
        yield i, img, kind


def export():
    out = {}
    for i, img, kind in images():
        h, w = img.shape
        out[str(i)] = {"width": int(w), "height": int(h), "kind": kind, "sha256": sha256(img)}
    write_json(os.path.join(GOLDEN, "random_images.json"), {"count": COUNT, "images": out})
