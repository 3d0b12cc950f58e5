"""Grid board images from OpenCV's cv2.aruco.GridBoard.generateImage (golden/boards.json, and
golden/board_ids.json for boards of listed ids).

Every predefined dictionary x two boards (shapes, marker lengths, separations and first ids
spread over the dictionary) x image widths x heights (wider and taller than the board, odd and
prime sizes) x margins 0, 5, 13 x border widths 1, 2. Per case the first 16 hex digits (64
bits) of the sha256 of the image's pixel bytes (row-major uint8), or null where OpenCV 4.14
refuses to draw: it scales x and y to the margin box separately and sizes every marker by the
x-scale, so where the image is wider than the board (relative to its height) the last row of
markers leaves the box and OpenCV fails its ROI assertion (-215); it also refuses markers
smaller than their cell count. seamark must produce the same bytes where OpenCV draws, and
refuse where it does not.

board_ids.json: the same boards with ids of one's choosing (OpenCV takes any ids, row by row
from the top-left): per dictionary, the first board with ids drawn at random from the whole
dictionary, the second with one id repeated (OpenCV draws it twice), and a third whose last id
is one past the dictionary's (OpenCV refuses to draw it); every width x height, one margin and
border width per board.
"""

import os

import cv2
import numpy as np

from .common import GOLDEN, sha256, write_json
from .dictionaries import NAMES, dictionary

WIDTHS = (97, 150, 251, 400, 613)
HEIGHTS = (101, 180, 300, 499, 700, 811)
MARGINS = (0, 5, 13)
BORDERS = (1, 2)


def boards_for(count, index):
    """Two boards per dictionary: shapes and lengths vary with the dictionary's index, and the
    first id is spread over the ids the board can start from."""
    shapes = [(2, 3), (3, 2), (4, 5), (5, 7), (1, 4), (3, 3), (6, 2), (1, 1)]
    lengths = [(0.04, 0.01), (0.05, 0.005), (0.1, 0.02), (0.033, 0.0125), (0.02, 0.02)]
    out = []
    for k in range(2):
        x, y = shapes[(2 * index + k) % len(shapes)]
        length, sep = lengths[(3 * index + k) % len(lengths)]
        room = count - x * y
        first = [0, room // 2, room][(index + k) % 3]
        out.append({"markers_x": x, "markers_y": y, "marker_length": length,
                    "separation": sep, "first_id": first})
    return out


def drawings(board, margin, border):
    """The board at every height x width: per height, per width the image's hash or None where
    OpenCV refuses; and the numbers drawn and refused."""
    hashes = []
    drawn = refused = 0
    for h in HEIGHTS:
        row = []
        for w in WIDTHS:
            try:
                img = board.generateImage((w, h), marginSize=margin, borderBits=border)
            except cv2.error:
                row.append(None)
                refused += 1
                continue
            assert img.shape == (h, w) and img.dtype == np.uint8
            row.append(sha256(np.ascontiguousarray(img).tobytes())[:16])
            drawn += 1
        hashes.append(row)
    return hashes, drawn, refused


def export():
    export_consecutive()
    export_listed()


def export_consecutive():
    cases = []
    drawn = refused = 0
    for index, name in enumerate(NAMES):
        d = dictionary(name)
        count = d.bytesList.shape[0]
        for spec in boards_for(count, index):
            n = spec["markers_x"] * spec["markers_y"]
            ids = np.arange(spec["first_id"], spec["first_id"] + n, dtype=np.int32)
            board = cv2.aruco.GridBoard((spec["markers_x"], spec["markers_y"]),
                                        spec["marker_length"], spec["separation"], d, ids)
            for margin in MARGINS:
                for border in BORDERS:
                    hashes, n_drawn, n_refused = drawings(board, margin, border)
                    drawn, refused = drawn + n_drawn, refused + n_refused
                    cases.append({"dictionary": name, **spec, "margin": margin,
                                  "border_bits": border, "sha256_64": hashes})
    write_json(os.path.join(GOLDEN, "boards.json"), {
        "source": "cv2.aruco.GridBoard(...).generateImage, opencv-contrib-python-headless 4.14.0.94",
        "widths": list(WIDTHS),
        "heights": list(HEIGHTS),
        "drawn": drawn,
        "refused": refused,
        "cases": cases,
    })


def listed_ids_for(count, index):
    """The boards of boards_for with ids of one's choosing (seeded per dictionary), and one with
    an id outside the dictionary."""
    rng = np.random.default_rng(1000 + index)
    out = []
    for k, spec in enumerate(boards_for(count, index)):
        n = spec["markers_x"] * spec["markers_y"]
        ids = [int(v) for v in rng.choice(count, size=n, replace=n > count)]
        if k == 1 and n > 1:
            ids[-1] = ids[0]
        out.append((spec, ids, (5, 1) if k == 0 else (0, 2)))
    spec, ids, style = out[0]
    out.append((spec, ids[:-1] + [count], style))
    return out


def export_listed():
    cases = []
    drawn = refused = 0
    for index, name in enumerate(NAMES):
        d = dictionary(name)
        count = d.bytesList.shape[0]
        for spec, ids, (margin, border) in listed_ids_for(count, index):
            board = cv2.aruco.GridBoard((spec["markers_x"], spec["markers_y"]),
                                        spec["marker_length"], spec["separation"], d,
                                        np.array(ids, dtype=np.int32))
            assert [int(v) for v in board.getIds().ravel()] == ids
            hashes, n_drawn, n_refused = drawings(board, margin, border)
            drawn, refused = drawn + n_drawn, refused + n_refused
            case = {k: v for k, v in spec.items() if k != "first_id"}
            cases.append({"dictionary": name, **case, "ids": ids, "margin": margin,
                          "border_bits": border, "sha256_64": hashes})
    write_json(os.path.join(GOLDEN, "board_ids.json"), {
        "source": "cv2.aruco.GridBoard(..., ids).generateImage, opencv-contrib-python-headless 4.14.0.94",
        "widths": list(WIDTHS),
        "heights": list(HEIGHTS),
        "drawn": drawn,
        "refused": refused,
        "cases": cases,
    })
