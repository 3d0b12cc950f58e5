"""Export OpenCV's predefined dictionaries (dictionaries/*.txt) and their full bytesList (golden)."""

import os

import cv2
import numpy as np

from .common import DICTIONARIES, GOLDEN, write_json, write_text

# OpenCV 4.14 cv::aruco::PredefinedDictionaryType, in id order, with the C++ spelling of the names.
NAMES = [
    "DICT_4X4_50", "DICT_4X4_100", "DICT_4X4_250", "DICT_4X4_1000",
    "DICT_5X5_50", "DICT_5X5_100", "DICT_5X5_250", "DICT_5X5_1000",
    "DICT_6X6_50", "DICT_6X6_100", "DICT_6X6_250", "DICT_6X6_1000",
    "DICT_7X7_50", "DICT_7X7_100", "DICT_7X7_250", "DICT_7X7_1000",
    "DICT_ARUCO_ORIGINAL",
    "DICT_APRILTAG_16h5", "DICT_APRILTAG_25h9", "DICT_APRILTAG_36h10", "DICT_APRILTAG_36h11",
    "DICT_ARUCO_MIP_36h12",
]


def dictionary(name):
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))


def marker_bits(d, marker_id):
    """The marker's bits (rotation 0) as an n x n 0/1 array, read back by OpenCV itself."""
    n = d.markerSize
    row = d.bytesList[marker_id : marker_id + 1]
    bits = cv2.aruco.Dictionary.getBitsFromByteList(row, n)
    return np.asarray(bits, dtype=np.uint8).reshape(n, n)


def export():
    golden = {}
    for opencv_id, name in enumerate(NAMES):
        assert getattr(cv2.aruco, name) == opencv_id, name
        d = dictionary(name)
        n = d.markerSize
        bl = np.ascontiguousarray(d.bytesList)
        count = bl.shape[0]
        lines = [
            f"# {name}: OpenCV 4.14.0 predefined dictionary (cv::aruco::PredefinedDictionaryType {opencv_id}).",
            "# Data exported from OpenCV by tools/oracle (opencv-contrib-python-headless 4.14.0.94).",
            "# Licence: Apache-2.0, Copyright (C) OpenCV team and contributors. Format: dictionaries/README.md.",
            f"name {name}",
            f"opencv_id {opencv_id}",
            f"marker_size {n}",
            f"max_correction_bits {d.maxCorrectionBits}",
            f"markers {count}",
        ]
        for m in range(count):
            bits = marker_bits(d, m)
            rows = " ".join("".join(str(int(b)) for b in r) for r in bits)
            lines.append(f"{m} {rows}")
        write_text(os.path.join(DICTIONARIES, f"{name}.txt"), "\n".join(lines) + "\n")
        # The whole row of OpenCV's bytesList per marker: 4 rotations of ceil(n*n/8) bytes each,
        # rotation r at byte offset r * nbytes (the memory layout Dictionary::identify reads).
        golden[name] = {
            "marker_size": n,
            "max_correction_bits": int(d.maxCorrectionBits),
            "nbytes": int(bl.shape[1]),
            "bytes_list": [bl[m].tobytes().hex() for m in range(count)],
        }
    write_json(os.path.join(GOLDEN, "dictionaries.json"), golden)
