"""The README's notebook example: a cv2.aruco script, then the same script with seamark.aruco.

Run in an environment with OpenCV (the oracle's: .ci/run runs it there); it exits non-zero if
the two differ in any id or corner bit.
"""

import pathlib
import sys

import cv2
import numpy as np

repo = pathlib.Path(__file__).resolve().parents[2]
path = str(repo / "tests/fixtures/images/synthetic/uw_1080p_10_inv.jpg")
gray = cv2.imread(path, cv2.IMREAD_GRAYSCALE)

# --- as written for OpenCV ---------------------------------------------------------------
from cv2 import aruco

params = aruco.DetectorParameters()
params.detectInvertedMarker = True  # 3D markers: white code on a dark enclosure
detector = aruco.ArucoDetector(aruco.getPredefinedDictionary(aruco.DICT_4X4_50), params)
corners_cv, ids_cv, rejected_cv = detector.detectMarkers(gray)
print("cv2.aruco:    ", len(corners_cv), "markers, ids", ids_cv.ravel().tolist(), "first corner", corners_cv[0][0, 0])

# --- the same lines with one import changed ----------------------------------------------
from seamark import aruco  # noqa: E402,F811

params = aruco.DetectorParameters()
params.detectInvertedMarker = True
detector = aruco.ArucoDetector(aruco.getPredefinedDictionary(aruco.DICT_4X4_50), params)
corners_sm, ids_sm, rejected_sm = detector.detectMarkers(gray)
print("seamark.aruco:", len(corners_sm), "markers, ids", ids_sm.ravel().tolist(), "first corner", corners_sm[0][0, 0])

same = (
    np.array_equal(ids_cv, ids_sm)
    and ids_cv.dtype == ids_sm.dtype
    and len(corners_cv) == len(corners_sm)
    and all(a.shape == b.shape and np.array_equal(a.view(np.uint32), b.view(np.uint32)) for a, b in zip(corners_cv, corners_sm))
    and len(rejected_cv) == len(rejected_sm)
    and all(np.array_equal(a, b) for a, b in zip(rejected_cv, rejected_sm))
)
print("identical ids, corners (bit for bit) and rejected candidates:", same)
sys.exit(0 if same else 1)
