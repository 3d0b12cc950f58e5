#!/usr/bin/env python3
"""How much better the iterative method's corners are with `--select middle` than with the
paper's `--select first`: runs `seamark detect --method iterative` both ways on the synthetic
fixtures and the bundled sample (which have ground truth) and compares the corners of the
markers found with their true corners. Python standard library only; no OpenCV.

Usage: python3 tools/eval/select_accuracy.py [--seamark target/release/seamark]
"""

import argparse
import json
import math
import os
import statistics
import subprocess

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def truth_sets():
    """(path, dictionary, [ground-truth markers]) for every image with ground truth."""
    with open(os.path.join(ROOT, "tests", "fixtures", "manifest.json")) as f:
        for e in json.load(f)["fixtures"]:
            if e["kind"] == "synthetic" and e["markers"]:
                yield os.path.join(ROOT, e["file"]), e["dictionary"], e["markers"]
    with open(os.path.join(ROOT, "samples", "truth.json")) as f:
        s = json.load(f)
    for rel, markers in s["images"].items():
        if rel.endswith(".jpg"):
            yield os.path.join(ROOT, "samples", rel), s["dictionary"], markers


def corner_error(found, truth):
    """Mean distance between found and true corners, over the best cyclic correspondence."""
    best = math.inf
    for shift in range(4):
        d = sum(math.dist(found[i], truth[(i + shift) % 4]) for i in range(4)) / 4
        best = min(best, d)
    return best


def run(seamark, select, path, dictionary):
    out = subprocess.run(
        [seamark, "detect", "--dict", dictionary, "--method", "iterative", "--select", select, "-q", path],
        check=True, capture_output=True, text=True).stdout
    return json.loads(out.splitlines()[0])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seamark", default=os.path.join(ROOT, "target", "release", "seamark"))
    args = ap.parse_args()
    errors = {"first": [], "middle": []}
    both = []
    images = 0
    for path, dictionary, truth in truth_sets():
        images += 1
        found = {}
        for select in errors:
            rec = run(args.seamark, select, path, dictionary)
            found[select] = {m["id"]: m["corners"] for m in rec["markers"]}
        for t in truth:
            e = {}
            for select in errors:
                if t["id"] in found[select]:
                    e[select] = corner_error(found[select][t["id"]], t["corners"])
                    errors[select].append(e[select])
            if len(e) == 2:
                both.append((e["first"], e["middle"]))
    print(f"iterative method on {images} images with ground truth "
          f"({sum(1 for _ in both)} markers found with both rules)\n")
    print("| rule | markers found | mean corner error (px) | median (px) | 90th percentile (px) |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for select, es in errors.items():
        es = sorted(es)
        p90 = es[int(0.9 * (len(es) - 1))] if es else float("nan")
        print(f"| {select} | {len(es)} | {statistics.mean(es):.2f} | {statistics.median(es):.2f} | {p90:.2f} |")
    if both:
        f = statistics.mean(a for a, _ in both)
        m = statistics.mean(b for _, b in both)
        print(f"\nOn the markers both rules find: mean error {f:.2f} px (first) vs {m:.2f} px (middle), "
              f"{100 * (f - m) / f:.0f} % lower with middle.")


if __name__ == "__main__":
    main()
