#!/usr/bin/env python3
"""What the contour finder meets on a noisy bench frame: the 8-connected components of the
default detector's three adaptive-threshold images (windows 3, 13 and 23, C = 7, THRESH_BINARY_INV,
as ArucoDetector thresholds them), counted with OpenCV's connectedComponentsWithStats and split
as seamark's contour finder handles them: single pixels (dropped from the scan,
`Tracer::isolated`), specks of 2..=14 pixels (erased by the fill at 1080p, `Tracer::erase_if_small`)
and larger components (traced). Prints one line per window and the frame's totals.

Then the borders the contour finder does trace (those of larger components, but holes of up to
four pixels, which it fills: `Tracer::fill_if_short_hole`), from OpenCV's findContours
(RETR_CCOMP, CHAIN_APPROX_NONE): how many have at least MIN_LEN points (minMarkerPerimeterRate
0.03 of 1920 px: 57.6, so 58) and so go on to approxPolyDP with every point, and how many turn
out shorter (outer borders and holes apart), with their points. The long ones bound the work:
their points must all be found, in OpenCV's order, whatever is skipped around them.

Usage: tools/oracle/.venv/bin/python tools/bench/noisy_components.py [FRAME.png]
(default target/bench-frames/noisy_1080p/noisy_1080p_normal_0.png, rendered by
noisy_vs_opencv.py)
"""

import sys

import cv2
import numpy as np

SPECK_MAX = 14  # floor((min contour length - 1) / 4) at 1080p: minMarkerPerimeterRate 0.03 -> 58
MIN_LEN = 58
HOLE_FILLED_MAX = 4  # holes of up to this many pixels are filled, not traced (their borders are short)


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
    print()
    print("borders traced (components > 14 pixels, holes > 4 pixels): contours / points")
    print("window  traced             long (>= 58 points)   short outer         short holes")
    sums = np.zeros(8, np.int64)
    for window in (3, 13, 23):
        binary = cv2.adaptiveThreshold(gray, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, window, 7)
        row = traced_borders(binary)
        sums += row
        print(f"{window:6d}  " + "  ".join(f"{row[2 * i]:6d} / {row[2 * i + 1]:8d}" for i in range(4)))
    print("frame   " + "  ".join(f"{sums[2 * i]:6d} / {sums[2 * i + 1]:8d}" for i in range(4)))
    if sums[1]:
        print(f"long borders: {100 * sums[3] / sums[1]:.1f} % of the traced points")


def traced_borders(binary):
    """[traced, long, short outer, short holes] as (contours, points) pairs."""
    _, fg_labels, fg_stats, _ = cv2.connectedComponentsWithStats(binary, connectivity=8)
    # Holes are 4-connected background; a padded frame makes everything outside one component.
    padded = cv2.copyMakeBorder(binary, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
    _, bg_labels, bg_stats, _ = cv2.connectedComponentsWithStats(
        (padded == 0).astype(np.uint8), connectivity=4
    )
    contours, hierarchy = cv2.findContours(binary, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    out = np.zeros(8, np.int64)
    for c, h in zip(contours, hierarchy[0]):
        x, y = c[0, 0]
        n = len(c)
        hole = h[3] >= 0
        if fg_stats[fg_labels[y, x], cv2.CC_STAT_AREA] <= SPECK_MAX:
            continue
        if hole:
            # A hole's border starts left of the hole's first pixel.
            if bg_stats[bg_labels[y + 1, x + 2], cv2.CC_STAT_AREA] <= HOLE_FILLED_MAX:
                continue
        out[0] += 1
        out[1] += n
        k = 2 if n >= MIN_LEN else (6 if hole else 4)
        out[k] += 1
        out[k + 1] += n
    return out


if __name__ == "__main__":
    main()
