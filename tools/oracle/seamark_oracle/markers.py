"""Marker images from OpenCV's cv2.aruco.generateImageMarker (golden/markers.json).

Every predefined dictionary x ids spread over the dictionary x border widths 1-4 x sides: the
one-pixel-per-cell size, sizes just above it, sizes not divisible by the cell count (primes,
odd) and large ones. Per dictionary, border and id, the sides and for each the first 16 hex
digits (64 bits) of the sha256 of the image's pixel bytes (row-major, side x side uint8); seamark
must produce the same bytes. The arguments OpenCV refuses (an id outside the
dictionary, border 0, a side below the cell count) are recorded with OpenCV's refusal, so that
seamark is checked to refuse them too.
"""

import os

import cv2
import numpy as np

from .common import GOLDEN, sha256, write_json
from .dictionaries import NAMES, dictionary

BORDERS = (1, 2, 3, 4)


def ids_for(count):
    """First, second, last and three spread between."""
    return sorted({0, 1, count - 1, count // 3, count // 2, (2 * count) // 3})


def sides_for(cells):
    """The cell count itself, just above, odd and prime sizes, multiples and large sides."""
    sides = {cells, cells + 1, cells + 2, 2 * cells - 1, 2 * cells, 3 * cells + 1,
             31, 34, 50, 97, 100, 101, 127, 199, 200, 257, 333, 499, 500, 1000, 1001}
    return sorted(s for s in sides if s >= cells)


def export():
    cases = []
    refused = []
    for name in NAMES:
        d = dictionary(name)
        n = d.markerSize
        count = d.bytesList.shape[0]
        for border in BORDERS:
            cells = n + 2 * border
            for marker_id in ids_for(count):
                sides = sides_for(cells)
                hashes = []
                for side in sides:
                    img = cv2.aruco.generateImageMarker(d, marker_id, side, borderBits=border)
                    assert img.shape == (side, side) and img.dtype == np.uint8
                    hashes.append(sha256(np.ascontiguousarray(img).tobytes())[:16])
                cases.append({"dictionary": name, "id": marker_id, "border_bits": border,
                              "sides": sides, "sha256_64": hashes})
        # What OpenCV refuses, for seamark's errors.
        for marker_id, side, border in [(count, 100, 1), (0, 100, 0), (0, n + 1, 1), (0, n + 3, 2)]:
            try:
                cv2.aruco.generateImageMarker(d, marker_id, side, borderBits=border)
                outcome = "accepted"
            except cv2.error:
                outcome = "refused"
            refused.append({"dictionary": name, "id": marker_id, "border_bits": border,
                            "side": side, "opencv": outcome})
    write_json(os.path.join(GOLDEN, "markers.json"), {
        "source": "cv2.aruco.generateImageMarker, opencv-contrib-python-headless 4.14.0.94",
        "image_count": sum(len(c["sides"]) for c in cases),
        "cases": cases,
        "refusals": refused,
    })
