#!/usr/bin/env python3
"""Every detection method on a simulated underwater benchmark: renders a seeded set with
`seamark simulate` (ground truth included), runs `seamark detect` with each method, matches the
detections with the truth and prints the table: recall overall, per range, per fouling level and
per marker kind, false positives, mean corner error of the markers found, milliseconds per frame.

Matching (issue 12): same dictionary and id, mean corner distance <= 4 px under the best of the
four cyclic corner correspondences; every other detection is a false positive. "union" is a
marker found by any of OpenCV's methods (the rows above it), with all their false positives
(counted per method, so one false marker found by several methods counts several times).
"underwater" is seamark's own method (not in the union). Pose errors are those of the IPPE pose
of each marker found (`--camera` with the set's camera file; a marker length of 1 scaled by the
marker's true side): rotation angle to the true rotation, distance to the true position in % of
the range. Below the table: the corner error of the markers both underwater and each method find,
and underwater's time per frame against the iterative method's on the same frame.
False positives are split into wrong ids (no such marker in the image) and misplaced ones (the
right id, corners further than 4 px: e.g. OpenCV's inverted mode keeping the smaller outline).

Python standard library only; no OpenCV. A benchmark is its seed and options: nothing is stored.

Usage: python3 tools/eval/benchmark.py [--seed 1000] [--count 60] [--size 1280x720]
           [--kinds flat,3d] [--dict 4x4_50] [--out DIR] [--seamark target/release/seamark]
"""

import argparse
import hashlib
import json
import math
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))

# (row name, detect flags): the paper's methods, OpenCV's defaults, with and without inverted
# detection.
METHODS = [
    ("none", ["--method", "none"]),
    ("none --inverted", ["--method", "none", "--inverted"]),
    ("clahe", ["--method", "clahe"]),
    ("clahe --inverted", ["--method", "clahe", "--inverted"]),
    ("normalize", ["--method", "normalize"]),
    ("normalize --inverted", ["--method", "normalize", "--inverted"]),
    ("iterative first", ["--method", "iterative", "--select", "first"]),
    ("iterative first --inverted", ["--method", "iterative", "--select", "first", "--inverted"]),
    ("iterative middle", ["--method", "iterative", "--select", "middle"]),
    ("iterative middle --inverted", ["--method", "iterative", "--select", "middle", "--inverted"]),
]
# seamark's own method (not part of the union of OpenCV's methods).
UNDERWATER = ("underwater", ["--method", "underwater"])
TIMING_ROUNDS = 3
RANGE_BINS = [(0.0, 1.0), (1.0, 2.0), (2.0, 3.0), (3.0, 4.0), (4.0, 6.0)]
FOULING_BINS = [(0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.01)]
MATCH_PX = 4.0


def corner_error(found, truth):
    """Mean corner distance under the best cyclic correspondence."""
    return min(sum(math.dist(found[i], truth[(i + s) % 4]) for i in range(4)) / 4 for s in range(4))


def simulate(args, sim_dir):
    truth_path = os.path.join(sim_dir, "truth.json")
    # A set rendered by another build of seamark is rendered again (the renderer may have changed).
    with open(args.seamark, "rb") as f:
        build = hashlib.sha256(f.read()).hexdigest()
    want = {"seed": args.seed, "count": args.count, "size": args.size, "kinds": args.kinds, "dict": args.dict,
            "seamark_sha256": build}
    stamp = os.path.join(sim_dir, "benchmark.json")
    if os.path.exists(truth_path) and os.path.exists(stamp):
        with open(stamp) as f:
            if json.load(f) == want:
                print(f"benchmark: reusing {sim_dir}", file=sys.stderr)
                return
    cmd = [args.seamark, "simulate", "--seed", str(args.seed), "--count", str(args.count), "--size", args.size,
           "--kinds", args.kinds, "--dict", args.dict, "--overwrite", "--quiet", sim_dir]
    print("benchmark: " + " ".join(cmd), file=sys.stderr)
    subprocess.run(cmd, check=True)
    with open(stamp, "w") as f:
        json.dump(want, f)


def detect(args, flags, images_dir):
    # Poses for a marker length of 1: the truth's tvec is this one times the marker's side.
    camera = os.path.join(os.path.dirname(images_dir), "camera.yml")
    cmd = [args.seamark, "detect", "--dict", args.dict, "--jobs", "1", "--quiet", "--camera", camera,
           "--marker-length", "1", *flags, images_dir]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    records = {}
    for line in out.splitlines():
        r = json.loads(line)
        if "path" in r and "markers" in r:
            records[os.path.basename(r["path"])] = r
    return records


def evaluate(truth, records):
    """Per truth marker: (marker truth, corner error or None); false positives as (wrong ids,
    right id but more than MATCH_PX away); ms per frame."""
    found, wrong_id, misplaced, ms = [], 0, 0, []
    for im in truth["images"]:
        rec = records.get(os.path.basename(im["file"]))
        dets = list(rec["markers"]) if rec else []
        if rec:
            ms.append(rec.get("elapsed_ms", 0.0))
        used = set()
        for m in im["markers"]:
            best = None
            for k, d in enumerate(dets):
                if k in used or d["id"] != m["id"]:
                    continue
                e = corner_error(d["corners"], m["corners"])
                if e <= MATCH_PX and (best is None or e < best[1]):
                    best = (k, e)
            if best:
                used.add(best[0])
                m = dict(m, _pose_error=pose_error(dets[best[0]], m), _image=im["file"])
            found.append((m, best[1] if best else None))
        ids = {m["id"] for m in im["markers"]}
        for k, d in enumerate(dets):
            if k not in used:
                if d["id"] in ids:
                    misplaced += 1
                else:
                    wrong_id += 1
    return found, (wrong_id, misplaced), ms


def rodrigues(r):
    theta = math.sqrt(sum(v * v for v in r))
    if theta < 1e-12:
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    k = [v / theta for v in r]
    c, s, t = math.cos(theta), math.sin(theta), 1 - math.cos(theta)
    x, y, z = k
    return [[c + x * x * t, x * y * t - z * s, x * z * t + y * s],
            [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
            [z * x * t - y * s, z * y * t + x * s, c + z * z * t]]


def pose_error(found, truth):
    """(rotation error in degrees, position error in % of range) of a detection's pose (marker
    length 1, scaled by the truth's side) against the truth pose; None without a pose."""
    pose = found.get("pose")
    if not pose:
        return None
    a, b = rodrigues(pose["rvec"]), rodrigues(truth["rvec"])
    trace = sum(a[k][i] * b[k][i] for i in range(3) for k in range(3))
    angle = math.degrees(math.acos(max(-1.0, min(1.0, (trace - 1) / 2))))
    t = [v * truth["side_m"] for v in pose["tvec"]]
    dist = math.dist(t, truth["tvec"]) / math.sqrt(sum(v * v for v in truth["tvec"]))
    return angle, 100.0 * dist


def pct(part, whole):
    return f"{100.0 * part / whole:.0f} %" if whole else "–"


def row(name, found, false_pos, ms):
    n = len(found)
    hits = [e for _, e in found if e is not None]
    cells = [name, f"{100.0 * len(hits) / n:.1f} % ({len(hits)})" if n else "–"]
    for lo, hi in RANGE_BINS:
        sel = [e for m, e in found if lo <= m["range_m"] < hi]
        cells.append(pct(sum(e is not None for e in sel), len(sel)))
    for lo, hi in FOULING_BINS:
        sel = [e for m, e in found if lo <= m["fouling"] < hi]
        cells.append(pct(sum(e is not None for e in sel), len(sel)))
    for kind in ("flat", "3d"):
        sel = [e for m, e in found if m["kind"] == kind]
        cells.append(pct(sum(e is not None for e in sel), len(sel)))
    cells.append(f"{false_pos[0]} / {false_pos[1]}")
    cells.append(f"{sum(hits) / len(hits):.2f}" if hits else "–")
    poses = [m.get("_pose_error") for m, e in found if e is not None and m.get("_pose_error")]
    if poses:
        rot = sorted(p[0] for p in poses)
        pos = sorted(p[1] for p in poses)
        cells.append(f"{sum(rot) / len(rot):.1f} ({rot[len(rot) // 2]:.1f})")
        cells.append(f"{sum(pos) / len(pos):.1f} ({pos[len(pos) // 2]:.1f})")
    else:
        cells += ["–", "–"]
    cells.append(f"{sorted(ms)[len(ms) // 2]:.0f}" if ms else "–")
    return "| " + " | ".join(cells) + " |"


def corner_comparison(name, found, uw_found):
    both = [(a, b) for (_, a), (_, b) in zip(found, uw_found) if a is not None and b is not None]
    if not both:
        return f"{name}: –"
    return (f"{name} {sum(b for _, b in both) / len(both):.2f} vs {sum(a for a, _ in both) / len(both):.2f}"
            f" ({len(both)})")


def timing_line(args, images_dir):
    """Per-frame time of underwater against iterative (first) on the same frame: alternating
    rounds, each frame's fastest run per method (the machine may be shared)."""
    best = {"iterative": {}, "underwater": {}}
    flags = {"iterative": ["--method", "iterative", "--select", "first"], "underwater": UNDERWATER[1]}
    for _ in range(TIMING_ROUNDS):
        for method in ("iterative", "underwater"):
            for f, r in detect(args, flags[method], images_dir).items():
                ms = r.get("elapsed_ms", 0.0)
                best[method][f] = min(ms, best[method].get(f, ms))
    ratios = sorted(best["underwater"][f] / best["iterative"][f] for f in best["iterative"]
                    if best["iterative"][f] > 0 and f in best["underwater"])
    if not ratios:
        return ""
    within = sum(r <= 1.0 for r in ratios)
    return (f"Time per frame, underwater / iterative (first) on the same frame, single thread, fastest of "
            f"{TIMING_ROUNDS} alternating rounds: median {ratios[len(ratios) // 2]:.2f}, largest {ratios[-1]:.2f}; "
            f"{within} of {len(ratios)} frames no slower.")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--count", type=int, default=60)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--kinds", default="flat,3d")
    ap.add_argument("--dict", default="4x4_50")
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "benchmark"))
    ap.add_argument("--seamark", default=os.path.join(ROOT, "target", "release", "seamark"))
    args = ap.parse_args()
    if not os.path.exists(args.seamark):
        subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)
    sim_dir = os.path.join(args.out, f"seed{args.seed}")
    simulate(args, sim_dir)
    with open(os.path.join(sim_dir, "truth.json")) as f:
        truth = json.load(f)
    n = sum(len(im["markers"]) for im in truth["images"])
    images_dir = os.path.join(sim_dir, "images")
    head = (["method", "recall"] + [f"{lo:g}–{hi:g} m" for lo, hi in RANGE_BINS]
            + [f"fouling {lo:g}–{min(hi, 1):g}" for lo, hi in FOULING_BINS]
            + ["flat", "3D", "false pos. (wrong id / misplaced)", "corner err. (px)",
               "rotation err. (°) mean (median)", "position err. (% of range) mean (median)", "ms / frame"])
    lines = [f"Benchmark: `seamark simulate --seed {args.seed} --count {args.count} --size {args.size} "
             f"--kinds {args.kinds} --dict {args.dict}`: {n} markers in {args.count} images.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    union_found = None
    union_fp = [0, 0]
    per_method = []
    for name, flags in METHODS:
        found, fp, ms = evaluate(truth, detect(args, flags, images_dir))
        per_method.append((name, found))
        print(f"benchmark: {name}: {sum(e is not None for _, e in found)}/{n}", file=sys.stderr)
        lines.append(row(name, found, fp, ms))
        union_fp = [union_fp[0] + fp[0], union_fp[1] + fp[1]]
        if union_found is None:
            union_found = found
        else:
            union_found = [(m, a if a is not None else b) for (m, a), (_, b) in zip(union_found, found)]
    lines.append(row("union of the above", union_found, union_fp, []))
    uw_records = detect(args, UNDERWATER[1], images_dir)
    uw_found, uw_fp, uw_ms = evaluate(truth, uw_records)
    print(f"benchmark: underwater: {sum(e is not None for _, e in uw_found)}/{n}", file=sys.stderr)
    lines.append(row("**underwater**", uw_found, uw_fp, uw_ms))
    lines.append("")
    # Corners of the markers both find, per OpenCV method.
    lines.append("Corner error on the markers that both find (px), underwater vs each method: "
                 + "; ".join(corner_comparison(name, f, uw_found) for name, f in per_method) + ".")
    lines.append("")
    lines.append(timing_line(args, images_dir))
    text = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, f"table_seed{args.seed}.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
