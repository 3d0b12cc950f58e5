#!/usr/bin/env python3
"""How much of the iterative method's work lies where its swept images are constant: for each
threshold t = 0, 5, ..., 255, the swept image blur3x3(threshold(gray, t)) is constant wherever
every grey level within `margin` pixels (default 13: the largest adaptive-threshold window's
half, 11, the blur, 1, and one more) lies on one side of t, and there the adaptive threshold
gives background. Prints, over the 52 thresholds, the share of 64x16 tiles that contain a pixel
whose neighbourhood straddles t ("active"), and the share of such pixels.

Usage: tools/oracle/.venv/bin/python tools/bench/sweep_tiles.py [FRAME.png ...]
(default: the six frames in target/bench-frames/noisy_1080p/, rendered by noisy_vs_opencv.py)
"""

import glob
import sys

import cv2
import numpy as np

TILE_W, TILE_H, MARGIN = 64, 16, 13


def main():
    paths = sys.argv[1:] or sorted(glob.glob("target/bench-frames/noisy_1080p/*.png"))
    if not paths:
        sys.exit("no frames (run tools/bench/noisy_vs_opencv.py once to render them)")
    kernel = np.ones((2 * MARGIN + 1, 2 * MARGIN + 1), np.uint8)
    for path in paths:
        gray = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
        if gray is None:
            sys.exit(f"{path}: cannot read")
        lo = cv2.erode(gray, kernel, borderType=cv2.BORDER_REPLICATE)
        hi = cv2.dilate(gray, kernel, borderType=cv2.BORDER_REPLICATE)
        h, w = gray.shape
        ty, tx = -(-h // TILE_H), -(-w // TILE_W)
        pad = ((0, ty * TILE_H - h), (0, tx * TILE_W - w))
        # Per tile: the lowest low and the highest high (padding never active).
        tile_lo = np.pad(lo, pad, constant_values=255).reshape(ty, TILE_H, tx, TILE_W).min(axis=(1, 3))
        tile_hi = np.pad(hi, pad, constant_values=0).reshape(ty, TILE_H, tx, TILE_W).max(axis=(1, 3))
        tiles = pixels = 0.0
        thresholds = range(0, 256, 5)
        for t in thresholds:
            tiles += ((tile_lo <= t) & (t < tile_hi)).mean()
            pixels += ((lo <= t) & (t < hi)).mean()
        n = len(thresholds)
        print(f"{path}: active tiles ({TILE_W}x{TILE_H}) {tiles / n:.1%}, active pixels {pixels / n:.1%}")


if __name__ == "__main__":
    main()
