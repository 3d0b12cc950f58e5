"""Shared helpers: paths, canonical JSON, hashing, the portable PRNG shared with the Rust tests."""

import hashlib
import json
import os

import numpy as np
import xxhash

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
FIXTURES = os.path.join(ROOT, "tests", "fixtures")
GOLDEN = os.path.join(FIXTURES, "golden")
DICTIONARIES = os.path.join(ROOT, "dictionaries")


def rel(path):
    """Path relative to the repository root, with forward slashes."""
    return os.path.relpath(path, ROOT).replace(os.sep, "/")


def write_bytes(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data)


def write_text(path, text):
    write_bytes(path, text.encode("utf-8"))


def canonical_json(obj, level=0):
    """Canonical JSON text: sorted keys, one mapping entry per line (one space of indent per
    level), lists of scalars on one line, Python's shortest round-trip floats."""
    pad = " " * (level + 1)
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = [f"{pad}{json.dumps(str(k))}: {canonical_json(obj[k], level + 1)}" for k in sorted(obj)]
        return "{\n" + ",\n".join(items) + "\n" + " " * level + "}"
    if isinstance(obj, (list, tuple)):
        if all(not isinstance(x, (dict, list, tuple)) for x in obj):
            return json.dumps(list(obj), allow_nan=False, separators=(",", ":"))
        if all(isinstance(x, (list, tuple)) and all(not isinstance(y, (dict, list, tuple)) for y in x) for x in obj):
            # a matrix / point list: one line
            return "[" + ",".join(json.dumps(list(x), allow_nan=False, separators=(",", ":")) for x in obj) + "]"
        items = [pad + canonical_json(x, level + 1) for x in obj]
        return "[\n" + ",\n".join(items) + "\n" + " " * level + "]"
    return json.dumps(obj, allow_nan=False)


def write_json(path, obj):
    """Writes canonical_json(obj) and a final newline."""
    write_text(path, canonical_json(obj) + "\n")


def sha256(data):
    if isinstance(data, np.ndarray):
        data = np.ascontiguousarray(data).tobytes()
    return hashlib.sha256(data).hexdigest()


def xxh3_128(data):
    """XXH3-128 of the bytes (or of an array's row-major bytes), as 32 lower-case hex digits (the
    canonical big-endian form; the Rust tests print the u128 of xxhash-rust's xxh3_128 with {:032x}).
    A digest for large outputs (the pre-processing goldens): not cryptographic, but like the
    truncated SHA-256 it replaces, 128 bits, and 20-30 times faster where the Rust suite runs
    emulated (qemu-user, Wasmtime)."""
    if isinstance(data, np.ndarray):
        data = np.ascontiguousarray(data).tobytes()
    return xxhash.xxh3_128_hexdigest(data)


def f32(v):
    """A float32 as the exact double it represents (prints as the shortest round-trip decimal)."""
    return float(np.float32(v))


# ---------------------------------------------------------------------------------------------
# SplitMix64, counter form: word i of stream `seed` is splitmix64(seed + (i + 1) * GOLDEN_GAMMA).
# tests/common/prng.rs implements the same function; the random-image parity tests depend on it.
GOLDEN_GAMMA = np.uint64(0x9E3779B97F4A7C15)


def splitmix64(seed, count, start=0):
    """`count` consecutive SplitMix64 outputs of stream `seed`, starting at word `start`."""
    with np.errstate(over="ignore"):
        i = np.arange(start + 1, start + count + 1, dtype=np.uint64)
        z = np.uint64(seed) + i * GOLDEN_GAMMA
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return z ^ (z >> np.uint64(31))
