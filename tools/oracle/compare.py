#!/usr/bin/env python3
"""Compare a regenerated set of golden files with the committed one.

Usage: compare.py REFERENCE_ROOT REGENERATED_ROOT [--json FILE] [--label NAME] [--without-ipp]

Both roots are checkouts of the repository; the files compared are everything the oracle writes
(`tests/fixtures/` except the unchanged real photographs, `dictionaries/`, `samples/`).

What is compared how:
- Every file that is not JSON (images, y4m clips, dictionary text) byte for byte.
- JSON structurally: the same keys, the same list lengths, equal strings, booleans, integers and
  digests, and equal numbers, except at the places listed in `RULES`: there OpenCV's own output
  is floating-point arithmetic whose operation order depends on the CPU it runs on (IPP's code
  path, OpenCV's dispatched SIMD, OpenBLAS's kernel), so those numbers are compared within the
  bound of the rule. The bounds are measured (tools/oracle/README.md, section "The golden
  check, and OpenCV across CPUs").
- The top-level `build` block (which IPP / OpenBLAS code path made the file) is recorded, not
  compared.

Exit status 0 when everything matches, 1 otherwise. The report lists, per file, how many values
were compared within a bound, how many of them moved, and the largest difference per rule.
"""

import argparse
import fnmatch
import json
import os
import sys

# Folders the oracle writes (relative to the repository root); `tests/fixtures/images/real` holds
# photographs that the oracle copies unchanged, compared byte for byte like everything else.
GOLDEN_DIRS = ["tests/fixtures", "dictionaries", "samples"]


def _params(parent):
    return parent.get("params", {}) if isinstance(parent, dict) else {}


def _subpix_set(parent):
    """A detector parameter set whose output corners pass through cornerSubPix, i.e. through IPP's
    sampler: CORNER_REFINE_SUBPIX (1), or Aruco3 (its pyramid refinement runs cornerSubPix)."""
    p = _params(parent)
    return p.get("cornerRefinementMethod") == "1" or p.get("useAruco3Detection") == "true"


def _contour_set(parent):
    """A detector parameter set with CORNER_REFINE_CONTOUR (2): the contour line fit, whose normal
    equations cv::gemm hands to OpenBLAS's sgemm."""
    return _params(parent).get("cornerRefinementMethod") == "2" and not _subpix_set(parent)


class Rule:
    """Numbers at `pattern` (a '/'-separated path; `*` is one key or index, `{a,b}` one of the
    names) in files matching `files` may differ by at most `bound`:
    - kind `abs`: absolute difference of each number (pixel coordinates, matrix entries);
    - kind `rel`: per array (or scalar), max |a - b| <= bound * max(|a|_inf, |b|_inf), the
      difference relative to the array's size (rotation matrix entries, a translation relative
      to its norm, a reprojection error relative to itself).
    `where(parent)` optionally restricts the rule by the object that holds the pattern's
    second-to-last component (for detector sets: their parameters)."""

    def __init__(self, name, files, pattern, kind, bound, why, where=None, where_depth=None, ipp=False):
        self.name, self.files, self.kind, self.bound, self.why = name, files, kind, bound, why
        self.ipp = ipp
        self.parts = pattern.split("/")
        self.where = where
        self.where_depth = where_depth

    def applies_to_file(self, rel):
        return fnmatch.fnmatch(rel, self.files)

    def matches(self, path, ancestors):
        if len(path) != len(self.parts):
            return False
        for want, got in zip(self.parts, path):
            if want == "*":
                continue
            if want.startswith("{"):
                if str(got) not in want[1:-1].split(","):
                    return False
            elif want != str(got):
                return False
        if self.where is not None:
            return self.where(ancestors[self.where_depth])
        return True


SOLUTIONS = "{ippe,ippe_square,iterative,iterative_guess}"
POSE = "tests/fixtures/golden/pose/*.json"
RIG = "tests/fixtures/golden/rig/*.json"
SUBPIX_WHY = "cornerSubPix: IPP's getRectSubPix sampler, per IPP CPU path"
CONTOUR_WHY = "contour line fit: cv::gemm -> OpenBLAS sgemm, whose summation order is per kernel"
PNP_WHY = "solvePnP: OpenCV's dispatched matrix code and OpenBLAS, and inputs that moved"
NUMPY_WHY = "the oracle's random poses and points: numpy's matrix products (OpenBLAS dgemm kernel)"

# The bounds: the next step of 1-2-5 at or above four times the largest difference measured across
# the CPU settings of check.sh (the measurements: tools/oracle/README.md). `ipp` rules hold values
# that IPP computes; without IPP (setting noipp) they are compared for shape only and reported.
RULES = [
    Rule("cornerSubPix", "tests/fixtures/golden/refine_subpix.json", "cases/*/runs/*/refined",
         "abs", 0.02, SUBPIX_WHY, ipp=True),
    Rule("detector SUBPIX / Aruco3 corners", "tests/fixtures/golden/detect/*.json", "sets/*/corners",
         "abs", 0.02, SUBPIX_WHY, where=_subpix_set, where_depth=2, ipp=True),
    Rule("detectMarkers SUBPIX / Aruco3 corners", "tests/fixtures/golden/refine_detect.json",
         "detections/*/{subpix,aruco3_0.02}/corners", "abs", 0.02, SUBPIX_WHY, ipp=True),
    Rule("Aruco3 chain corners", "tests/fixtures/golden/refine_detect.json",
         "detections/*/aruco3_chain/markers/*/corners", "abs", 0.02, SUBPIX_WHY, ipp=True),
    Rule("contour line fit", "tests/fixtures/golden/refine_contour.json", "images/*/cases/*/refined",
         "abs", 0.1, CONTOUR_WHY),
    Rule("detector CONTOUR corners", "tests/fixtures/golden/detect/*.json", "sets/*/corners",
         "abs", 0.1, CONTOUR_WHY, where=_contour_set, where_depth=2),
    Rule("detectMarkers CONTOUR corners", "tests/fixtures/golden/refine_detect.json",
         "detections/*/contour/corners", "abs", 0.1, CONTOUR_WHY),
    Rule("pose rotation matrices", POSE, f"*/{SOLUTIONS}/*/rotation", "abs", 1e-8, PNP_WHY),
    Rule("pose rvec / tvec", POSE, f"*/{SOLUTIONS}/*/{{rvec,tvec}}", "rel", 1e-8, PNP_WHY),
    Rule("pose reprojection errors (px)", POSE, f"*/{SOLUTIONS}/*/reprojection_error", "abs", 1e-8, PNP_WHY),
    Rule("Rodrigues", POSE, "{to_matrix,to_vector}/*/{matrix,jacobian,rvec}", "abs", 2e-11,
         "cv::Rodrigues: its Jacobian's matrix products (OpenCV's dispatched code)"),
    Rule("pose case inputs", POSE, "*/{truth,guess}/{rvec,tvec}", "rel", 1e-12, NUMPY_WHY),
    Rule("object point inputs", POSE, "*/object_points", "rel", 1e-12, NUMPY_WHY),
    Rule("projected case inputs", POSE, "*/image_points", "rel", 1e-12,
         "cv2.projectPoints of the moved object points"),
    Rule("rig pose rotation matrices", RIG, "cases/*/opencv/rotation", "abs", 1e-8, PNP_WHY),
    Rule("rig pose rvec / tvec", RIG, "cases/*/opencv/{rvec,tvec}", "rel", 1e-8, PNP_WHY),
    Rule("rig pose reprojection errors (px)", RIG, "cases/*/opencv/reprojection_error", "abs", 1e-8, PNP_WHY),
    Rule("rig case truth", RIG, "cases/*/truth/{rvec,tvec}", "rel", 1e-12, NUMPY_WHY),
]


def golden_files(root):
    out = set()
    for d in GOLDEN_DIRS:
        base = os.path.join(root, d)
        for dirpath, _, files in os.walk(base):
            for f in files:
                out.add(os.path.relpath(os.path.join(dirpath, f), root).replace(os.sep, "/"))
    return out


def is_number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def flat_numbers(x):
    """The numbers of a scalar or nested list, or None if it holds anything else."""
    if is_number(x):
        return [x]
    if isinstance(x, list):
        out = []
        for y in x:
            f = flat_numbers(y)
            if f is None:
                return None
            out.extend(f)
        return out
    return None


class FileReport:
    def __init__(self, rel):
        self.rel = rel
        self.errors = []  # exact mismatches and out-of-bound differences (first few)
        self.error_count = 0
        self.tolerant = {}  # rule name -> [values compared, values moved, largest difference, where]

    def error(self, msg):
        self.error_count += 1
        if len(self.errors) < 8:
            self.errors.append(msg)


def shape_equal(a, b):
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(shape_equal(x, y) for x, y in zip(a, b))
    return is_number(a) and is_number(b)


def compare_tolerant(rule, a, b, where, rep, without_ipp):
    fa, fb = flat_numbers(a), flat_numbers(b)
    if fa is None or fb is None or not shape_equal(a, b):
        rep.error(f"{where}: shapes differ ({json.dumps(a)[:80]} vs {json.dumps(b)[:80]})")
        return
    stats = rep.tolerant.setdefault(rule.name, [0, 0, 0.0, ""])
    diffs = [abs(x - y) for x, y in zip(fa, fb)]
    largest = max(diffs, default=0.0)
    if rule.kind == "rel":
        scale = max([abs(x) for x in fa + fb] + [0.0])
        largest = largest / scale if scale > 0 else largest
    stats[0] += len(fa)
    stats[1] += sum(1 for d in diffs if d != 0)
    if largest > stats[2]:
        stats[2], stats[3] = largest, where
    if largest > rule.bound and not (rule.ipp and without_ipp):
        rep.error(f"{where}: differs by {largest:.3g} ({rule.kind}), beyond {rule.name}'s bound "
                  f"{rule.bound:g}")


def compare_json(a, b, path, ancestors, rules, rep, without_ipp):
    for rule in rules:
        if rule.matches(path, ancestors):
            compare_tolerant(rule, a, b, "/".join(map(str, path)), rep, without_ipp)
            return
    where = "/".join(map(str, path)) or "(top)"
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if not path and k == "build":
                continue
            if k not in a or k not in b:
                rep.error(f"{where}: key {k!r} only in the {'regenerated' if k in b else 'committed'} file")
                continue
            compare_json(a[k], b[k], path + [k], ancestors + [a], rules, rep, without_ipp)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            rep.error(f"{where}: {len(a)} entries committed, {len(b)} regenerated")
            return
        for i, (x, y) in enumerate(zip(a, b)):
            compare_json(x, y, path + [i], ancestors + [a], rules, rep, without_ipp)
    elif a != b or type(a) is not type(b) and not (is_number(a) and is_number(b)):
        rep.error(f"{where}: {json.dumps(a)[:80]} committed, {json.dumps(b)[:80]} regenerated")


def compare_trees(ref_root, new_root, without_ipp=False):
    ref, new = golden_files(ref_root), golden_files(new_root)
    reports = []
    for rel in sorted(ref | new):
        rep = FileReport(rel)
        if rel not in new:
            rep.error("not regenerated")
        elif rel not in ref:
            rep.error("regenerated, but not committed")
        else:
            with open(os.path.join(ref_root, rel), "rb") as f:
                ra = f.read()
            with open(os.path.join(new_root, rel), "rb") as f:
                rb = f.read()
            if ra != rb:
                if rel.endswith(".json"):
                    rules = [r for r in RULES if r.applies_to_file(rel)]
                    try:
                        ja, jb = json.loads(ra), json.loads(rb)
                    except ValueError as e:
                        rep.error(f"not JSON: {e}")
                    else:
                        compare_json(ja, jb, [], [], rules, rep, without_ipp)
                else:
                    rep.error(f"bytes differ ({len(ra)} committed, {len(rb)} regenerated)")
        reports.append(rep)
    return reports


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("reference")
    ap.add_argument("regenerated")
    ap.add_argument("--json", help="write the per-file statistics as JSON to this file")
    ap.add_argument("--label", default="", help="name of the CPU setting, for the report")
    ap.add_argument("--without-ipp", action="store_true",
                    help="regenerated without IPP: values IPP computes are compared for shape only")
    args = ap.parse_args(argv)
    reports = compare_trees(args.reference, args.regenerated, args.without_ipp)
    failed = [r for r in reports if r.error_count]
    moved = [r for r in reports if any(s[1] for s in r.tolerant.values())]
    label = f"[{args.label}] " if args.label else ""
    for rule in RULES:
        stats = [(r.rel, r.tolerant[rule.name]) for r in reports if rule.name in r.tolerant]
        stats = [(rel, st) for rel, st in stats if st[1]]
        if not stats:
            continue
        rel, worst = max(stats, key=lambda x: x[1][2])
        bound = "not bounded: IPP is off" if rule.ipp and args.without_ipp else f"bound {rule.bound:g}"
        print(f"{label}{rule.name}: {sum(st[1] for _, st in stats)} of {sum(st[0] for _, st in stats)} values "
              f"moved in {len(stats)} file(s); largest {worst[2]:.3g} ({rule.kind}, {bound}) at "
              f"{rel.replace('tests/fixtures/golden/', '')}:{worst[3]}")
    for r in failed:
        print(f"{label}{r.rel}: {r.error_count} difference(s) beyond what OpenCV's CPU paths explain:")
        for e in r.errors:
            print(f"{label}    {e}")
    if args.json:
        out = {r.rel: {"errors": r.error_count, "first_errors": r.errors,
                       "tolerant": {k: {"values": v[0], "moved": v[1], "largest": v[2], "at": v[3]}
                                    for k, v in sorted(r.tolerant.items())}}
               for r in reports if r.error_count or r.tolerant}
        with open(args.json, "w") as f:
            json.dump({"label": args.label, "files": len(reports), "failed": len(failed), "report": out},
                      f, indent=1, sort_keys=True)
    if failed:
        print(f"{label}oracle check FAILED: {len(failed)} of {len(reports)} files differ")
        return 1
    print(f"{label}oracle check: {len(reports)} files regenerated; {len(moved)} with OpenCV floating-point "
          f"outputs that moved within their bounds, everything else identical")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
