#!/usr/bin/env python3
"""Tests of seamark_oracle/corpus.py's `encode`: a PNG is the first smallest of zlib's four
strategies, and the `existing` shortcut (stop at the strategy that reproduces the file about to
be overwritten) returns exactly what the full rule returns, whether or not the file holds the
same pixels.

Run: tools/oracle/.venv/bin/python -m unittest discover -s tools/oracle -p 'test_*.py'
"""

import os
import tempfile
import unittest

import cv2
import numpy as np

from seamark_oracle import corpus


def images():
    rng = np.random.default_rng(7)
    noise = rng.integers(0, 256, (60, 80), dtype=np.uint8)
    flat = np.full((60, 80), 128, np.uint8)
    ramp = np.tile(np.arange(80, dtype=np.uint8) * 3, (60, 1))
    colour = rng.integers(0, 256, (40, 50, 3), dtype=np.uint8)
    return [noise, flat, ramp, colour]


def full_rule(image):
    """The smallest output over PNG_STRATEGIES, ties to the earlier strategy (no shortcut)."""
    best = None
    for strategy in corpus.PNG_STRATEGIES:
        ok, buf = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, 9, cv2.IMWRITE_PNG_STRATEGY, strategy])
        assert ok
        if best is None or len(buf) < len(best):
            best = buf.tobytes()
    return best


class EncodeTest(unittest.TestCase):
    def test_the_try_order_is_a_permutation_of_the_strategies(self):
        self.assertEqual(sorted(corpus.PNG_TRY_ORDER), list(range(len(corpus.PNG_STRATEGIES))))

    def test_without_a_file_the_smallest_strategy_wins(self):
        for image in images():
            self.assertEqual(corpus.encode(image, "png"), full_rule(image))

    def test_a_file_of_the_same_pixels_is_reproduced(self):
        with tempfile.TemporaryDirectory() as d:
            for k, image in enumerate(images()):
                path = os.path.join(d, f"{k}.png")
                with open(path, "wb") as f:
                    f.write(full_rule(image))
                self.assertEqual(corpus.encode(image, "png", existing=path), full_rule(image))

    def test_a_file_of_other_pixels_changes_nothing(self):
        with tempfile.TemporaryDirectory() as d:
            ims = images()
            for k, image in enumerate(ims):
                path = os.path.join(d, f"{k}.png")
                other = ims[(k + 1) % len(ims)]
                with open(path, "wb") as f:
                    f.write(full_rule(other))
                # Encoded with each strategy, the other image's file as `existing`: none matches.
                self.assertEqual(corpus.encode(image, "png", existing=path), full_rule(image))
            self.assertEqual(corpus.encode(ims[0], "png", existing=os.path.join(d, "absent.png")),
                             full_rule(ims[0]))


if __name__ == "__main__":
    unittest.main()
