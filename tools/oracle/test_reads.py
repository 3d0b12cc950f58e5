#!/usr/bin/env python3
"""Tests of the `reads` stage's file writers and parsers (seamark_oracle/pngfile.py, jpegfile.py,
jpegwrite.py): what they write is what OpenCV reads back, and what they parse is what was written.

Run: tools/oracle/.venv/bin/python -m unittest discover -s tools/oracle -p 'test_*.py'
"""

import unittest

import cv2
import numpy as np

from seamark_oracle import jpegwrite, pngfile
from seamark_oracle.jpegfile import parse_jpeg


def decode(data, flags=cv2.IMREAD_UNCHANGED):
    return cv2.imdecode(np.frombuffer(data, np.uint8), flags)


def rng(seed):
    return np.random.Generator(np.random.PCG64(seed))


class PngFileTest(unittest.TestCase):
    def test_every_colour_type_and_depth_round_trips(self):
        r = rng(1)
        for ct, depths in ((0, (1, 2, 4, 8, 16)), (2, (8, 16)), (4, (8, 16)), (6, (8, 16))):
            ch = pngfile.CHANNELS[ct]
            for bd in depths:
                for interlace in (False, True):
                    for h, w in ((1, 1), (5, 3), (13, 17)):
                        s = r.integers(0, 1 << bd, (h, w, ch), dtype=np.uint32)
                        data = pngfile.png_bytes(s, ct, bd, interlace=interlace, filter_base=h)
                        got = decode(data)
                        want = s[..., [2, 1, 0, 3][:ch]] if ch >= 3 else s  # OpenCV gives BGR(A)
                        if ct == 4:
                            continue  # OpenCV reads gray+alpha as BGRA; checked below
                        if bd < 8:
                            want = want * (255 // ((1 << bd) - 1))  # libpng expands to 8 bits
                        self.assertIsNotNone(got, (ct, bd, interlace, h, w))
                        np.testing.assert_array_equal(got.reshape(want.shape), want, err_msg=str((ct, bd, interlace)))

    def test_gray_alpha_and_palette(self):
        r = rng(2)
        ga = r.integers(0, 256, (9, 11, 2), dtype=np.uint32)
        got = decode(pngfile.png_bytes(ga, 4, 8))
        np.testing.assert_array_equal(got[..., 0], ga[..., 0])
        np.testing.assert_array_equal(got[..., 3], ga[..., 1])
        pal = [tuple(int(v) for v in c) for c in r.integers(0, 256, (16, 3))]
        idx = r.integers(0, 16, (7, 9))
        got = decode(pngfile.png_bytes(idx, 3, 4, palette=pal), cv2.IMREAD_COLOR)
        np.testing.assert_array_equal(got, np.array(pal, np.uint8)[idx][..., ::-1])

    def test_parse(self):
        data = pngfile.png_bytes(np.zeros((2, 3, 3)), 2, 8, gama=45455, srgb=0, trns=b"\0\1\0\2\0\3")
        info = pngfile.parse_png(data)
        self.assertEqual((info["width"], info["height"], info["colour_type"], info["bit_depth"]), (3, 2, 2, 8))
        self.assertEqual(info["chunks"], ["IHDR", "gAMA", "sRGB", "tRNS", "IDAT", "IEND"])
        self.assertEqual(info["ancillary"], ["gAMA", "sRGB", "tRNS"])
        self.assertEqual(info["gama"], 45455)


class JpegFileTest(unittest.TestCase):
    def test_parse_cv2_output(self):
        img = rng(3).integers(0, 256, (21, 35, 3), dtype=np.uint8)
        ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_PROGRESSIVE, 1, cv2.IMWRITE_JPEG_RST_INTERVAL, 2,
                                             cv2.IMWRITE_JPEG_SAMPLING_FACTOR, cv2.IMWRITE_JPEG_SAMPLING_FACTOR_422])
        h = parse_jpeg(buf.tobytes())
        self.assertEqual((h["sof"], h["width"], h["height"], h["subsampling"]), ("SOF2", 35, 21, "422"))
        self.assertTrue(h["progressive"] and h["eoi"] and not h["truncated"])
        self.assertEqual(h["restart_interval"], 2)
        self.assertGreater(h["scans"], 1)
        self.assertGreater(h["restart_markers"], 0)
        t = parse_jpeg(buf.tobytes()[: len(buf) // 2])
        self.assertTrue(t["truncated"])


class JpegWriteTest(unittest.TestCase):
    def test_arithmetic_and_extended_decode_like_baseline(self):
        img = rng(4).integers(0, 256, (19, 37, 3), dtype=np.uint8)
        img = cv2.GaussianBlur(img, (5, 5), 0)
        y, cb, cr = jpegwrite.ycbcr(img)
        q = {0: jpegwrite.qtable(3, 1), 1: jpegwrite.qtable(5, 2)}
        for samp in ([(2, 2), (1, 1), (1, 1)], [(1, 2), (1, 1), (1, 1)], [(4, 1), (1, 1), (1, 1)]):
            frame = jpegwrite.Frame(37, 19, [y, cb, cr], samp, q, [0, 1, 1])
            base = decode(jpegwrite.dct_jpeg(frame, 0xC0, app=jpegwrite.jfif()), cv2.IMREAD_COLOR)
            self.assertIsNotNone(base)
            for data in (jpegwrite.dct_jpeg(frame, 0xC1, app=jpegwrite.jfif()),
                         jpegwrite.dct_jpeg(frame, 0xC0, restart=3, app=jpegwrite.jfif()),
                         jpegwrite.dct_jpeg(frame, 0xC9, app=jpegwrite.jfif(), coding="arith"),
                         jpegwrite.dct_jpeg(frame, 0xC9, restart=1, app=jpegwrite.jfif(), coding="arith"),
                         jpegwrite.dct_jpeg(frame, 0xCA, app=jpegwrite.jfif(), coding="arith",
                                            progressive_bands=[(1, 2), (3, 63)])):
                np.testing.assert_array_equal(decode(data, cv2.IMREAD_COLOR), base, err_msg=str(samp))

    def test_lossless_is_exact(self):
        plane = rng(5).integers(0, 256, (9, 13))
        for predictor in range(1, 8):
            got = decode(jpegwrite.lossless_jpeg([plane], 8, predictor), cv2.IMREAD_GRAYSCALE)
            np.testing.assert_array_equal(got, plane.astype(np.uint8), err_msg=f"predictor {predictor}")


if __name__ == "__main__":
    unittest.main()
