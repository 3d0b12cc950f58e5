#!/usr/bin/env python3
"""Tests of compare.py (the golden check's comparison rules) and of cpu.py's normalize arithmetic.

Run: tools/oracle/.venv/bin/python -m unittest discover -s tools/oracle -p 'test_*.py'
(.ci/run does, before the check itself).
"""

import json
import os
import tempfile
import unittest

import compare


def write(root, rel, obj):
    path = os.path.join(root, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        if isinstance(obj, (bytes, str)):
            f.write(obj if isinstance(obj, str) else obj.decode())
        else:
            json.dump(obj, f)


DETECT = "tests/fixtures/golden/detect/x.json"
CONTOUR = "tests/fixtures/golden/refine_contour.json"
SUBPIX = "tests/fixtures/golden/refine_subpix.json"
POSE = "tests/fixtures/golden/pose/planar.json"


def detect_golden(contour_corner=10.0, default_corner=10.0, subpix_corner=10.0, rejected=3):
    return {
        "build": {"ipp": "x"},
        "sets": {
            "default": {"params": {}, "corners": [[[default_corner, 1.0]] * 4], "ids": [1], "rejected": rejected},
            "contour": {"params": {"cornerRefinementMethod": "2"}, "corners": [[[contour_corner, 1.0]] * 4],
                        "ids": [1], "rejected": rejected},
            "subpix": {"params": {"cornerRefinementMethod": "1"}, "corners": [[[subpix_corner, 1.0]] * 4],
                       "ids": [1], "rejected": rejected},
        },
    }


class CompareTest(unittest.TestCase):
    def run_pair(self, files_a, files_b, without_ipp=False):
        with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
            for rel, obj in files_a.items():
                write(a, rel, obj)
            for rel, obj in files_b.items():
                write(b, rel, obj)
            return {r.rel: r for r in compare.compare_trees(a, b, without_ipp)}

    def errors(self, reports):
        return {k: r.errors for k, r in reports.items() if r.error_count}

    def test_identical_trees_pass(self):
        g = {DETECT: detect_golden(), "tests/fixtures/images/a.png": "PNG"}
        self.assertEqual(self.errors(self.run_pair(g, g)), {})

    def test_build_block_is_recorded_not_compared(self):
        b = detect_golden()
        b["build"] = {"ipp": "other CPU path"}
        self.assertEqual(self.errors(self.run_pair({DETECT: detect_golden()}, {DETECT: b})), {})

    def test_refined_corners_move_within_their_bound(self):
        r = self.run_pair({DETECT: detect_golden()}, {DETECT: detect_golden(contour_corner=10.02)})
        self.assertEqual(self.errors(r), {})
        n, moved, largest, where = r[DETECT].tolerant["detector CONTOUR corners"]
        self.assertEqual((n, moved, where), (8, 4, "sets/contour/corners"))
        self.assertAlmostEqual(largest, 0.02, places=12)

    def test_refined_corners_beyond_the_bound_fail(self):
        r = self.run_pair({DETECT: detect_golden()}, {DETECT: detect_golden(contour_corner=11.0)})
        self.assertIn(DETECT, self.errors(r))

    def test_unrefined_corners_and_counts_are_exact(self):
        for kw in ({"default_corner": 10.0000001}, {"rejected": 4}):
            r = self.run_pair({DETECT: detect_golden()}, {DETECT: detect_golden(**kw)})
            self.assertIn(DETECT, self.errors(r), kw)

    def test_ipp_values_are_unbounded_only_without_ipp(self):
        a, b = {DETECT: detect_golden()}, {DETECT: detect_golden(subpix_corner=12.0)}
        self.assertIn(DETECT, self.errors(self.run_pair(a, b)))
        r = self.run_pair(a, b, without_ipp=True)
        self.assertEqual(self.errors(r), {})
        self.assertEqual(r[DETECT].tolerant["detector SUBPIX / Aruco3 corners"][2], 2.0)
        # IPP being off does not loosen the values IPP does not compute.
        b = {DETECT: detect_golden(subpix_corner=12.0, contour_corner=11.0)}
        self.assertIn(DETECT, self.errors(self.run_pair(a, b, without_ipp=True)))

    def test_shapes_must_match_even_within_rules(self):
        c = {"images": [{"cases": [{"refined": [[1.0, 2.0]] * 4}]}]}
        d = {"images": [{"cases": [{"refined": [[1.0, 2.0]] * 3}]}]}
        self.assertIn(CONTOUR, self.errors(self.run_pair({CONTOUR: c}, {CONTOUR: d})))

    def test_relative_bound_is_relative_to_the_array(self):
        sol = {"rvec": [1e6, 0.0, 0.0], "tvec": [0.0, 0.0, 1.0], "rotation": [[1.0, 0.0, 0.0]] * 3,
               "reprojection_error": 1e-5}
        moved = dict(sol, rvec=[1e6 + 1e-4, 1e-6, 0.0])  # 1e-10 of the array's size
        r = self.run_pair({POSE: [{"ippe": [sol]}]}, {POSE: [{"ippe": [moved]}]})
        self.assertEqual(self.errors(r), {})
        worse = dict(sol, tvec=[0.0, 1e-6, 1.0])  # 1e-6 of the array's size
        self.assertIn(POSE, self.errors(self.run_pair({POSE: [{"ippe": [sol]}]}, {POSE: [{"ippe": [worse]}]})))

    def test_missing_extra_and_binary_files_fail(self):
        self.assertIn(SUBPIX, self.errors(self.run_pair({SUBPIX: {"cases": []}}, {})))
        self.assertIn(SUBPIX, self.errors(self.run_pair({}, {SUBPIX: {"cases": []}})))
        png = "tests/fixtures/images/a.png"
        self.assertIn(png, self.errors(self.run_pair({png: "PNG1"}, {png: "PNG2"})))

    def test_strings_and_digests_are_exact(self):
        a = {"tests/fixtures/golden/preprocess.json": {"images": {"x": {"out": ["abc"]}}}}
        b = {"tests/fixtures/golden/preprocess.json": {"images": {"x": {"out": ["abd"]}}}}
        self.assertIn("tests/fixtures/golden/preprocess.json", self.errors(self.run_pair(a, b)))


class NormalizeArithmeticTest(unittest.TestCase):
    """cpu.py's exact float32 evaluation of convertTo's v * scale + shift."""

    def test_fused_and_unfused_differ_by_one_level_where_the_rounding_does(self):
        from seamark_oracle import cpu
        differing = 0
        for smin in range(0, 120, 17):
            for smax in range(smin + 1, 256, 23):
                fused = cpu.normalize_lut(smin, smax, 0.0, 255.0, True)
                unfused = cpu.normalize_lut(smin, smax, 0.0, 255.0, False)
                self.assertEqual((int(fused[smin]), int(fused[smax])), (0, 255))
                d = [v for v in range(smin, smax + 1) if fused[v] != unfused[v]]
                self.assertTrue(all(abs(int(fused[v]) - int(unfused[v])) == 1 for v in d))
                differing += bool(d)
        # Some tables put a value exactly on a rounding boundary only without the fused rounding.
        self.assertGreater(differing, 0)

    def test_constant_image_and_reversed_range(self):
        from seamark_oracle import cpu
        self.assertTrue((cpu.normalize_lut(40, 40, 100.0, 100.0, True) == 100).all())
        lut = cpu.normalize_lut(0, 255, 255.0, 0.0, True)  # alpha > beta: the same as 0..255
        self.assertEqual(list(lut), list(range(256)))


if __name__ == "__main__":
    unittest.main()
