#!/usr/bin/env python3
"""Tests of seamark_oracle/cpu.py's exact float32 arithmetic: the integer rounding that builds
cv::normalize's tables is the rational one it replaced (the slow reference, `_round_f32`), and
each table is the one the rational arithmetic gives, with one rounding (FMA) and with two.

Run: tools/oracle/.venv/bin/python -m unittest discover -s tools/oracle -p 'test_*.py'
"""

import math
import random
import unittest
from fractions import Fraction

import numpy as np

from seamark_oracle import cpu


def rational_lut(smin, smax, alpha, beta, fused):
    """normalize_lut computed through Fractions and `_round_f32` (the reference)."""
    a, b = cpu.normalize_scale_shift(smin, smax, alpha, beta)
    fa, fb = Fraction(float(a)), Fraction(float(b))
    lut = np.zeros(256, np.uint8)
    for v in range(256):
        if fused:
            r = cpu._round_f32(fa * v + fb)
        else:
            r = cpu._round_f32(Fraction(float(cpu._round_f32(fa * v))) + fb)
        lut[v] = cpu._saturate_u8(r) if math.isfinite(float(r)) else 0
    return lut


class RoundF32Test(unittest.TestCase):
    def test_integer_rounding_is_the_rational_one(self):
        rng = random.Random(0x5EA)
        for _ in range(20000):
            # Mantissas of up to 60 bits at exponents from far in the subnormal range (2**-220
            # rounds to zero) to far above 255; ties come from short mantissas at low exponents.
            n = rng.randrange(-(1 << rng.choice((3, 26, 60))), 1 << rng.choice((3, 26, 60)))
            e = rng.randrange(-220, 60)
            x = Fraction(n) * Fraction(2) ** e
            if abs(x) > 3e38:
                continue
            want, got = cpu._round_f32(x), cpu._round_f32_scaled(n, e)
            if want == 0:
                self.assertEqual(got, 0, (n, e))
            else:
                self.assertEqual(want.tobytes(), got.tobytes(), (n, e))

    def test_exact_halves_round_to_even(self):
        # 2**24 + 1 and 2**24 + 3 lie halfway between float32 neighbours.
        self.assertEqual(cpu._round_f32_scaled((1 << 24) + 1, 0), np.float32(1 << 24))
        self.assertEqual(cpu._round_f32_scaled((1 << 24) + 3, 0), np.float32((1 << 24) + 4))
        self.assertEqual(cpu._round_f32_scaled(1, -150), np.float32(0.0))  # half of 2**-149
        self.assertEqual(cpu._round_f32_scaled(3, -150), np.float32(2.0**-148))


class NormalizeLutTest(unittest.TestCase):
    def test_tables_are_the_rational_ones(self):
        rng = random.Random(0x70B)
        for _ in range(150):
            smin = rng.randrange(0, 255)
            smax = rng.randrange(smin, 256)
            alpha = rng.choice([0.0, 255.0, rng.uniform(-300, 300), float(rng.randrange(256))])
            beta = rng.choice([0.0, 255.0, rng.uniform(-300, 300), float(rng.randrange(256))])
            for fused in (True, False):
                want = rational_lut(smin, smax, alpha, beta, fused)
                got = cpu.normalize_lut.__wrapped__(smin, smax, alpha, beta, fused)
                self.assertTrue(np.array_equal(want, got), (smin, smax, alpha, beta, fused))


if __name__ == "__main__":
    unittest.main()
