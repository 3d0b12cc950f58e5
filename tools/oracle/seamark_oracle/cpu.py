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
    """The float32 nearest to the exact rational x, ties to even."""
    c = np.float32(float(x))
    cands = [np.nextafter(c, np.float32(-np.inf)), c, np.nextafter(c, np.float32(np.inf))]

    def key(f):
        return abs(Fraction(float(f)) - x), int(np.array(f).view(np.uint32)) & 1

    return min(cands, key=key)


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
    fa, fb = Fraction(float(a)), Fraction(float(b))
    lut = np.zeros(256, np.uint8)
    for v in range(256):
        if fused:
            r = _round_f32(fa * v + fb)
        else:
            r = _round_f32(Fraction(float(_round_f32(fa * v))) + fb)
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
