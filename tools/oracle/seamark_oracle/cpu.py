"""What of OpenCV's output depends on the CPU it runs on, and how the oracle keeps its goldens
independent of it.

Measured with tools/oracle/check.sh --all (tools/oracle/README.md): OpenCV 4.14's byte outputs
are the same on every dispatch path except one, `cv::normalize(NORM_MINMAX)` on 8-bit images
(the floating-point outputs that move are compared within bounds by compare.py). It ends in
`convertTo(dst, -1, scale, shift)`, whose loop (cvt_32f in core/src/convert_scale.simd.hpp)
evaluates `v * scale + shift` in float32 with `v_fma`: one rounding where OpenCV's dispatched
code has FMA3 (its AVX2 and AVX-512 paths), two roundings on the SSE2 .. SSE4.2 / AVX paths. A
pixel whose value lands on the other side of a rounding boundary changes by one grey level, and
the detections made on the image after it change too.

The goldens are OpenCV's output on an FMA CPU (what seamark reproduces, on every target). On a
CPU path without FMA, `normalize_minmax` returns that output, computed exactly from OpenCV's own
scale and shift, after checking that cv2.normalize on that path gives exactly the two-rounding
result: so the goldens do not change, and the difference is accounted for pixel by pixel, not
just tolerated. On an FMA path it checks that cv2.normalize equals the exact FMA result, which
proves the emulation on every regeneration.
"""

import functools
import math
from fractions import Fraction

import cv2
import numpy as np

# cv2.checkHardwareSupport ids (OpenCV's CPU_* enumeration, core/cvdef.h).
CPU_AVX2 = 11
CPU_FMA3 = 12

STATS = {"normalize_calls": 0, "normalize_differing_calls": 0, "normalize_differing_pixels": 0}


def opencv_uses_fma():
    """Whether OpenCV's dispatched code runs with fused multiply-add: its AVX2 path needs both
    AVX2 and FMA3 enabled (OPENCV_CPU_DISABLE can switch either off)."""
    return bool(cv2.checkHardwareSupport(CPU_AVX2) and cv2.checkHardwareSupport(CPU_FMA3))


def _round_f32(x):
    """The float32 nearest to the exact rational x, ties to even (kept as the reference the
    integer rounding below is tested against, tools/oracle/test_cpu.py)."""
    c = np.float32(float(x))
    cands = [np.nextafter(c, np.float32(-np.inf)), c, np.nextafter(c, np.float32(np.inf))]

    def key(f):
        return abs(Fraction(float(f)) - x), int(np.array(f).view(np.uint32)) & 1

    return min(cands, key=key)


def _round_f32_scaled(n, e):
    """The float32 nearest to the exact value n * 2**e (Python ints n, e), ties to even: n
    rounded at float32's last significant bit (24 bits, or 2**-149 in the subnormal range),
    which the result then holds exactly. The same as _round_f32(Fraction(n) * 2**e), without
    rational arithmetic: normalize_lut needs 256 of them per table, and the oracle makes
    1 000 tables per regeneration."""
    if n == 0:
        return np.float32(0.0)
    sign, m = (-1, -n) if n < 0 else (1, n)
    ulp = max(m.bit_length() - 1 + e - 23, -149)  # exponent of float32's last bit there
    shift = ulp - e
    if shift > 0:
        q, r = divmod(m, 1 << shift)
        half = 1 << (shift - 1)
        if r > half or (r == half and q & 1):
            q += 1
        m, e = q, ulp
    return np.float32(sign * math.ldexp(m, e))


def _f32_parts(f):
    """A finite float32 f as (n, e) with f == n * 2**e exactly (Python ints)."""
    num, den = float(f).as_integer_ratio()
    return num, -(den.bit_length() - 1)


def _saturate_u8(f):
    """saturate_cast<uchar>(float): round half to even (cvRound), then clamp to 0..255."""
    r = np.rint(np.float64(f))
    return int(min(max(r, 0.0), 255.0))


def normalize_scale_shift(smin, smax, alpha, beta):
    """cv::normalize(NORM_MINMAX)'s scale and shift (core/src/norm.dispatch.cpp), in double, as
    the float32 values convertTo's 8-bit loop multiplies and adds."""
    dmin, dmax = min(alpha, beta), max(alpha, beta)
    span = float(smax) - float(smin)
    scale = (dmax - dmin) * (1.0 / span if span > np.finfo(np.float64).eps else 0.0)
    shift = dmin - float(smin) * scale
    return np.float32(scale), np.float32(shift)


@functools.lru_cache(maxsize=None)
def normalize_lut(smin, smax, alpha, beta, fused):
    """The 256-entry table convertTo applies: saturate(round(v * scale + shift)) in float32, with
    one rounding (fused) or two."""
    a, b = normalize_scale_shift(smin, smax, alpha, beta)
    (na, ea), (nb, eb) = _f32_parts(a), _f32_parts(b)
    e = min(ea, eb)
    # v * a + b == (v * na * 2**(ea - e) + nb * 2**(eb - e)) * 2**e exactly.
    na, nb = na << (ea - e), nb << (eb - e)
    lut = np.zeros(256, np.uint8)
    for v in range(256):
        if fused:
            r = _round_f32_scaled(v * na + nb, e)
        else:
            # The product rounded first, then the sum, both exact before their rounding.
            pn, pe = _f32_parts(_round_f32_scaled(v * na, e))
            k = min(pe, e)
            r = _round_f32_scaled((pn << (pe - k)) + (nb << (e - k)), k)
        lut[v] = _saturate_u8(r) if math.isfinite(float(r)) else 0
    lut.flags.writeable = False  # shared by the cache
    return lut


def normalize_minmax(g, alpha, beta):
    """cv2.normalize(g, None, alpha, beta, NORM_MINMAX) for an 8-bit single-channel image, as
    OpenCV computes it on an FMA CPU (see the module comment)."""
    assert g.dtype == np.uint8 and g.ndim == 2
    out = cv2.normalize(g, None, alpha, beta, cv2.NORM_MINMAX)
    smin, smax = int(g.min()), int(g.max())
    fused = normalize_lut(smin, smax, float(alpha), float(beta), True)[g]
    STATS["normalize_calls"] += 1
    if opencv_uses_fma():
        assert np.array_equal(out, fused), "cv2.normalize differs from the exact FMA evaluation"
        return out
    unfused = normalize_lut(smin, smax, float(alpha), float(beta), False)[g]
    assert np.array_equal(out, unfused), "cv2.normalize (no FMA) differs from the two-rounding evaluation"
    differing = int(np.count_nonzero(out != fused))
    if differing:
        STATS["normalize_differing_calls"] += 1
        STATS["normalize_differing_pixels"] += differing
    return fused


def report():
    """One line for the oracle's log: what the CPU path changed."""
    path = "FMA" if opencv_uses_fma() else "no FMA"
    return (f"oracle: OpenCV's dispatch {path}: {STATS['normalize_calls']} normalize calls, "
            f"{STATS['normalize_differing_calls']} of them (with {STATS['normalize_differing_pixels']} pixels) "
            f"differ from the FMA result and were replaced by it")
