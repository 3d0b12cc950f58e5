"""Shared by the tools/bench scripts: criterion's results, OpenCV call timing, cargo bench."""

import json
import os
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
CRITERION = os.path.join(ROOT, "target", "criterion")


def criterion(*path):
    """(median, best) seconds per iteration of criterion benchmark target/criterion/<path...>:
    criterion's median estimate and its fastest sample."""
    base = os.path.join(CRITERION, *path, "new")
    with open(os.path.join(base, "estimates.json")) as f:
        median = json.load(f)["median"]["point_estimate"] / 1e9
    with open(os.path.join(base, "sample.json")) as f:
        s = json.load(f)
    best = min(t / n for t, n in zip(s["times"], s["iters"])) / 1e9
    return median, best


def criterion_or_none(*path):
    """criterion(*path), or None when that benchmark has not been run."""
    try:
        return criterion(*path)
    except OSError:
        return None


def time_calls(f, budget=1.0, min_calls=5):
    """(median, best) seconds of `f()` over about `budget` seconds of calls, after one warm-up."""
    f()
    ts = []
    end = time.perf_counter() + budget
    while time.perf_counter() < end or len(ts) < min_calls:
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), float(np.min(ts))


def cargo_bench(name, threads=1):
    """Runs `cargo bench -p seamark-benches --bench <name>` with RAYON_NUM_THREADS=<threads>; output on stderr."""
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    subprocess.run(["cargo", "bench", "-p", "seamark-benches", "--bench", name], cwd=ROOT, env=env, check=True, stdout=sys.stderr)
