#!/usr/bin/env python3
"""The holes the contour finder meets on a noisy bench frame: the 4-connected background
components enclosed in the foreground (not touching the image's edge) of the default detector's
three adaptive-threshold images (windows 3, 13 and 23, C = 7, THRESH_BINARY_INV), counted with
OpenCV's connectedComponentsWithStats by size. Holes of up to four pixels are the ones seamark's
contour finder may fill instead of tracing (`Tracer::fill_if_short_hole`). Prints one line per
window.

Usage: tools/oracle/.venv/bin/python tools/bench/noisy_holes.py [FRAME.png]
(default target/bench-frames/noisy_1080p/noisy_1080p_inverted_0.png, rendered by
noisy_vs_opencv.py)
"""

import sys

import cv2
import numpy as np


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "target/bench-frames/noisy_1080p/noisy_1080p_inverted_0.png"
    gray = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if gray is None:
        sys.exit(f"{path}: cannot read (run tools/bench/noisy_vs_opencv.py once to render the frames)")
    print(f"{path}: {gray.shape[1]}x{gray.shape[0]}")
    print("window   holes  1 px  2 px  3-4 px  5-12 px  >12 px  share of 1 px  share of <= 4 px")
    for window in (3, 13, 23):
        binary = cv2.adaptiveThreshold(gray, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, window, 7)
        background = (binary == 0).astype(np.uint8)
        _, _, stats, _ = cv2.connectedComponentsWithStats(background, connectivity=4)
        x, y, w, h, area = (stats[1:, i] for i in range(5))
        enclosed = (x > 0) & (y > 0) & (x + w < gray.shape[1]) & (y + h < gray.shape[0])
        a = area[enclosed]
        n = max(len(a), 1)
        counts = [(a == 1).sum(), (a == 2).sum(), ((a >= 3) & (a <= 4)).sum(), ((a >= 5) & (a <= 12)).sum(), (a > 12).sum()]
        print(f"{window:6d}  {len(a):6d}  {counts[0]:4d}  {counts[1]:4d}  {counts[2]:6d}  {counts[3]:7d}  {counts[4]:6d}"
              f"  {counts[0] / n:13.1%}  {sum(counts[:3]) / n:16.1%}")


if __name__ == "__main__":
    main()
