"""seamark.aruco against cv2.aruco itself, in the oracle's environment (OpenCV 4.14 pinned by
tools/oracle/requirements.txt), on every fixture image: the drop-in claim of the README.

Run with `-m opencv` in that venv (.ci/run does); the marker keeps these tests out of the
fresh venv, which has no OpenCV. Without cv2 they fail: they are never skipped.
"""

import json

import numpy as np
import pytest

import seamark
from seamark import aruco

from conftest import GOLDEN, REPO

pytestmark = pytest.mark.opencv

import cv2  # noqa: E402  (an ImportError outside the oracle venv: a failure, not a skip)

FIXTURES = [
    f for f in json.loads((REPO / "tests/fixtures/manifest.json").read_text())["fixtures"]
]


def test_the_oracle_is_opencv_4_14():
    assert cv2.__version__.startswith("4.14."), cv2.__version__
    assert len(FIXTURES) >= 80


def same(what, a, b):
    (ca, ia, ra), (cb, ib, rb) = a, b
    assert (ia is None) == (ib is None), f"{what}: ids None"
    if ia is not None:
        assert ia.dtype == ib.dtype == np.int32 and ia.shape == ib.shape
        assert np.array_equal(ia, ib), f"{what}: ids"
    assert type(ca) is type(cb) is tuple and len(ca) == len(cb), f"{what}: corners"
    for x, y in zip(ca, cb):
        assert x.dtype == y.dtype == np.float32 and x.shape == y.shape == (1, 4, 2)
        assert np.array_equal(x.view(np.uint32), y.view(np.uint32)), f"{what}: corners bits"
    assert type(ra) is type(rb) is tuple and len(ra) == len(rb), f"{what}: rejected"
    for x, y in zip(ra, rb):
        assert x.shape == y.shape and np.array_equal(x.view(np.uint32), y.view(np.uint32))


@pytest.mark.parametrize("fixture", FIXTURES, ids=lambda f: f["name"])
def test_detect_markers_equals_cv2_aruco(fixture):
    # The same array into both: BGR as cv2.imread reads the file (the detector's own BGR→gray
    # conversion is part of what is compared), then its gray image.
    bgr = cv2.imread(str(REPO / fixture["file"]), cv2.IMREAD_COLOR)
    assert bgr is not None, fixture["file"]
    name = fixture.get("dictionary") or "DICT_4X4_50"
    cv2.setNumThreads(1)
    for inverted in (False, True):
        p_cv, p_sm = cv2.aruco.DetectorParameters(), aruco.DetectorParameters()
        p_cv.detectInvertedMarker = p_sm.detectInvertedMarker = inverted
        det_cv = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name)), p_cv)
        det_sm = aruco.ArucoDetector(aruco.getPredefinedDictionary(getattr(aruco, name)), p_sm)
        for what, img in (("bgr", bgr), ("gray", cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY))):
            same(f"{fixture['name']} {what} inverted={inverted}", det_sm.detectMarkers(img), det_cv.detectMarkers(img))


def test_detector_parameters_defaults_and_types_equal_cv2s():
    p_cv, p_sm = cv2.aruco.DetectorParameters(), aruco.DetectorParameters()
    for name in seamark.DetectorParameters.fields():
        a, b = getattr(p_sm, name), getattr(p_cv, name)
        assert a == b and type(a) is type(b), (name, a, b)


def test_dictionaries_equal_cv2s():
    for name, number in ((n, getattr(aruco, n)) for n in dir(aruco) if n.startswith("DICT_")):
        assert number == getattr(cv2.aruco, name), name
        a = aruco.getPredefinedDictionary(number)
        b = cv2.aruco.getPredefinedDictionary(number)
        assert a.markerSize == b.markerSize and a.maxCorrectionBits == b.maxCorrectionBits
        assert a.bytesList.shape == b.bytesList.shape and np.array_equal(a.bytesList, b.bytesList), name


def test_generated_markers_and_boards_equal_cv2s():
    for number in (0, 7, 10, 17, 20):
        a, b = aruco.getPredefinedDictionary(number), cv2.aruco.getPredefinedDictionary(number)
        for side, border in ((57, 1), (200, 2), (333, 1)):
            for i in (0, 5):
                assert np.array_equal(
                    aruco.generateImageMarker(a, i, side, borderBits=border),
                    cv2.aruco.generateImageMarker(b, i, side, borderBits=border),
                )
        ga = aruco.GridBoard((3, 2), 0.04, 0.01, a)
        gb = cv2.aruco.GridBoard((3, 2), 0.04, 0.01, b)
        assert np.array_equal(ga.getIds(), gb.getIds())
        assert all(np.array_equal(x, y) for x, y in zip(ga.getObjPoints(), gb.getObjPoints()))
        assert np.array_equal(ga.generateImage((600, 420), marginSize=10), gb.generateImage((600, 420), marginSize=10))
        # Listed ids, as OpenCV takes them: any order, repeats, an (N, 1) or float array.
        for ids in ([5, 0, 3, 3, 1, 2], np.array([[4], [2], [0], [1], [5], [3]]), np.array([1.0, 0, 2, 5, 4, 3])):
            ga = aruco.GridBoard((3, 2), 0.04, 0.01, a, ids)
            gb = cv2.aruco.GridBoard((3, 2), 0.04, 0.01, b, np.asarray(ids))
            assert np.array_equal(ga.getIds(), gb.getIds())
            assert np.array_equal(ga.generateImage((600, 420), marginSize=10), gb.generateImage((600, 420), marginSize=10))


def test_drawn_outlines_equal_cv2s_without_ids():
    # The outlines are OpenCV's pixel for pixel. Not compared: the id text (seamark's bitmap
    # font, not Hershey) and the first corner's 7×7 square, which OpenCV draws anti-aliased
    # (LINE_AA) and seamark plainly — compared only outside a 13×13 box around each first corner.
    for f in FIXTURES:
        bgr = cv2.imread(str(REPO / f["file"]), cv2.IMREAD_COLOR)
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, f.get("dictionary") or "DICT_4X4_50"))
        corners, ids, rejected = cv2.aruco.ArucoDetector(d).detectMarkers(bgr)
        if len(corners) >= 2:
            break
    assert len(corners) >= 2
    for color in ((0, 255, 0), (255, 0, 100)):
        a = aruco.drawDetectedMarkers(bgr.copy(), corners, None, color)
        b = cv2.aruco.drawDetectedMarkers(bgr.copy(), corners, None, color)
        changed = np.any(b != bgr, axis=2)
        outside = np.ones(changed.shape, bool)
        for c in corners:
            x, y = np.round(c[0, 0]).astype(int)
            outside[max(y - 6, 0) : y + 7, max(x - 6, 0) : x + 7] = False
        assert (changed & outside).sum() > 500  # the outlines are there
        assert np.array_equal(a[outside], b[outside]), color
        # Inside the boxes seamark draws the plain square in the corner colour.
        x, y = np.round(corners[0][0, 0]).astype(int)
        assert tuple(a[y - 3, x]) == (color[0], color[2], color[1])


def test_marker_poses_equal_cv2_solvepnp_ippe_square():
    k = np.array([[900.0, 0, 640], [0, 905.0, 360], [0, 0, 1]])
    dist = np.array([0.05, -0.1, 0.001, -0.002, 0.02])
    half = 0.05
    obj = np.array([[-half, half, 0], [half, half, 0], [half, -half, 0], [-half, -half, 0]], np.float64)
    checked = 0
    for f in FIXTURES[:40]:
        bgr = cv2.imread(str(REPO / f["file"]), cv2.IMREAD_COLOR)
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, f.get("dictionary") or "DICT_4X4_50"))
        corners, ids, _ = cv2.aruco.ArucoDetector(d).detectMarkers(bgr)
        for c in corners:
            n, rvecs, tvecs, errs = cv2.solvePnPGeneric(obj, c.reshape(4, 2), k, dist, flags=cv2.SOLVEPNP_IPPE_SQUARE)
            ours = seamark.estimate_pose(c, 2 * half, k, dist)
            assert n == len(ours) == 2
            for o, rv, tv, e in zip(ours, rvecs, tvecs, errs):
                ra, _ = cv2.Rodrigues(o.rvec)
                rb, _ = cv2.Rodrigues(rv)
                assert np.max(np.abs(ra - rb)) < 1e-6
                assert np.linalg.norm(o.tvec - tv) <= 1e-6 * np.linalg.norm(tv)
                assert abs(o.reprojection_error - float(e[0])) < 1e-6
            checked += 1
    assert checked >= 20
