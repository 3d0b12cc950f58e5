#!/usr/bin/env python3
"""What the contour finder meets on a noisy bench frame: the 8-connected components of the
default detector's three adaptive-threshold images (windows 3, 13 and 23, C = 7, THRESH_BINARY_INV,
as ArucoDetector thresholds them), counted with OpenCV's connectedComponentsWithStats and split
as seamark's contour finder handles them: single pixels (dropped from the scan,
`Tracer::isolated`), specks of 2..=14 pixels (erased by the fill at 1080p, `Tracer::erase_if_small`)
and larger components (traced). Prints one line per window and the frame's totals.

Usage: tools/oracle/.venv/bin/python tools/bench/noisy_components.py [FRAME.png]
(default target/bench-frames/noisy_1080p/noisy_1080p_normal_0.png, rendered by
noisy_vs_opencv.py)
"""

import sys

import cv2
import numpy as np

SPECK_MAX = 14  # floor((min contour length - 1) / 4) at 1080p: minMarkerPerimeterRate 0.03 -> 58


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "target/bench-frames/noisy_1080p/noisy_1080p_normal_0.png"
    gray = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if gray is None:
        sys.exit(f"{path}: cannot read (run tools/bench/noisy_vs_opencv.py once to render the frames)")
    totals = np.zeros(5, np.int64)
    print(f"{path}: {gray.shape[1]}x{gray.shape[0]}")
    print("window  components  single  specks(2..14)  speck-pixels  larger  larger-pixels")
    for window in (3, 13, 23):
        binary = cv2.adaptiveThreshold(gray, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, window, 7)
        n, _, stats, _ = cv2.connectedComponentsWithStats(binary, connectivity=8)
        area = stats[1:, cv2.CC_STAT_AREA]
        speck = (area >= 2) & (area <= SPECK_MAX)
        row = np.array([n - 1, (area == 1).sum(), speck.sum(), area[speck].sum(), (area > SPECK_MAX).sum()])
        totals += row
        print(f"{window:6d}  {row[0]:10d}  {row[1]:6d}  {row[2]:13d}  {row[3]:12d}  {row[4]:6d}  {area[area > SPECK_MAX].sum():13d}")
    print(f"frame   {totals[0]:10d}  {totals[1]:6d}  {totals[2]:13d}  {totals[3]:12d}  {totals[4]:6d}")


if __name__ == "__main__":
    main()
