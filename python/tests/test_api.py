"""The Python API's own behaviour: shapes and dtypes as OpenCV's, BGR input, errors, threads,
the y4m reader, and detect_files giving the CLI's records."""

import json
import os
import pathlib
import subprocess
import threading
import time

import numpy as np
import pytest

import seamark
from seamark import aruco

from conftest import FIXTURES, REPO


def seamark_cli() -> pathlib.Path:
    """The CLI the records are compared with: $SEAMARK_BIN, else the release build."""
    path = pathlib.Path(os.environ.get("SEAMARK_BIN", REPO / "target" / "release" / "seamark"))
    assert path.exists(), f"{path}: build the CLI first (cargo build --release) or set SEAMARK_BIN"
    return path


def scene(ids=(3, 7), side=120, inverted=False):
    d = aruco.getPredefinedDictionary(aruco.DICT_4X4_50)
    img = np.full((300, 320 * len(ids)), 255, np.uint8)
    for k, i in enumerate(ids):
        m = aruco.generateImageMarker(d, i, side)
        img[90 : 90 + side, 60 + 320 * k : 60 + 320 * k + side] = m
    return 255 - img if inverted else img


def test_detect_markers_shapes_and_dtypes_are_opencvs():
    d = aruco.getPredefinedDictionary(aruco.DICT_4X4_50)
    corners, ids, rejected = aruco.ArucoDetector(d, aruco.DetectorParameters()).detectMarkers(scene())
    assert isinstance(corners, tuple) and len(corners) == 2
    for c in corners:
        assert c.shape == (1, 4, 2) and c.dtype == np.float32
    assert ids.shape == (2, 1) and ids.dtype == np.int32
    assert sorted(ids.ravel().tolist()) == [3, 7]
    assert isinstance(rejected, tuple)
    # No marker: OpenCV's () and None.
    corners, ids, rejected = aruco.ArucoDetector(d).detectMarkers(np.zeros((50, 60), np.uint8))
    assert corners == () and ids is None and rejected == ()


def test_bgr_gray_and_one_channel_inputs_agree():
    gray = scene()
    rng = np.random.default_rng(1)
    bgr = np.stack([gray, gray, gray], axis=2).astype(np.int16) + rng.integers(-3, 4, gray.shape + (3,))
    bgr = np.clip(bgr, 0, 255).astype(np.uint8)
    # cvtColor(BGR2GRAY) with OpenCV's fixed-point weights (R 0.299, G 0.587, B 0.114; 14 bits).
    b, g, r = (bgr[:, :, i].astype(np.int64) for i in range(3))
    expected_gray = ((b * 1868 + g * 9617 + r * 4899 + (1 << 13)) >> 14).astype(np.uint8)
    det = aruco.ArucoDetector(aruco.getPredefinedDictionary(0))
    a = det.detectMarkers(bgr)
    b_ = det.detectMarkers(expected_gray)
    c = det.detectMarkers(expected_gray[:, :, None])
    nc = det.detectMarkers(np.asfortranarray(expected_gray))
    for other in (b_, c, nc):
        assert np.array_equal(a[1], other[1])
        assert all(np.array_equal(x, y) for x, y in zip(a[0], other[0]))


def test_bad_images_raise_clear_errors():
    det = aruco.ArucoDetector(aruco.getPredefinedDictionary(0))
    with pytest.raises(TypeError, match="uint8"):
        det.detectMarkers(np.zeros((10, 10), np.float32))
    with pytest.raises(ValueError, match="shape"):
        det.detectMarkers(np.zeros((10, 10, 4), np.uint8))
    with pytest.raises(ValueError, match="empty"):
        det.detectMarkers(np.zeros((0, 10), np.uint8))
    with pytest.raises(seamark.SeamarkError, match="unknown predefined dictionary"):
        aruco.getPredefinedDictionary(99)
    with pytest.raises(seamark.SeamarkError, match="unknown method"):
        seamark.detect(scene(), 0, method="magic")
    with pytest.raises(seamark.SeamarkError):
        aruco.generateImageMarker(aruco.getPredefinedDictionary(0), 50, 100)
    with pytest.raises(OSError):
        seamark.imread(FIXTURES / "no-such-file.png")
    board = aruco.GridBoard((4, 3), 0.04, 0.01, aruco.getPredefinedDictionary(0), np.arange(40, 52))
    # Ids are checked when the board is drawn, as OpenCV checks them.
    with pytest.raises(seamark.SeamarkError, match="marker id 50 is not in DICT_4X4_50"):
        board.generateImage((500, 400))
    board = aruco.GridBoard((2, 1), 0.04, 0.01, aruco.getPredefinedDictionary(0), [3, -1])
    with pytest.raises(seamark.SeamarkError, match="marker id -1: ids are not negative"):
        board.generateImage((90, 40))
    with pytest.raises(seamark.SeamarkError, match="3 ids for a 2×1 board"):
        aruco.GridBoard((2, 1), 0.04, 0.01, aruco.getPredefinedDictionary(0), [1, 2, 3])


def test_detector_parameters_have_opencvs_names_types_and_checks():
    p = aruco.DetectorParameters()
    assert p.adaptiveThreshWinSizeMin == 3 and isinstance(p.adaptiveThreshWinSizeMin, int)
    assert p.adaptiveThreshConstant == 7.0 and isinstance(p.adaptiveThreshConstant, float)
    assert p.minGroupDistance == float(np.float32(0.21))
    assert p.detectInvertedMarker is False
    assert p.cornerRefinementMethod == aruco.CORNER_REFINE_NONE
    assert len(seamark.DetectorParameters.fields()) == 35
    p.cornerRefinementMethod = aruco.CORNER_REFINE_SUBPIX
    p.detectInvertedMarker = True
    p.minGroupDistance = 0.3
    assert p.minGroupDistance == float(np.float32(0.3))
    assert p != aruco.DetectorParameters()
    with pytest.raises(AttributeError, match="no field `adaptiveThreshWinSize`"):
        p.adaptiveThreshWinSize = 3
    with pytest.raises(AttributeError):
        _ = p.notAField
    with pytest.raises(seamark.SeamarkError, match="integer"):
        p.markerBorderBits = 1.5
    with pytest.raises(TypeError):
        p.markerBorderBits = "one"
    q = seamark.DetectorParameters(adaptiveThreshWinSizeMin=3, adaptiveThreshWinSizeMax=2)
    with pytest.raises(seamark.SeamarkError):
        q.validate()
    with pytest.raises(seamark.SeamarkError):
        seamark.detect(scene(), 0, parameters=q)


def test_inverted_markers_and_the_methods():
    white_on_black = scene(inverted=True)
    assert seamark.detect(white_on_black, "4x4_50").markers == []
    r = seamark.detect(white_on_black, "4x4_50", inverted=True)
    assert sorted(m.id for m in r.markers) == [3, 7]
    for method in seamark.METHODS:
        r = seamark.detect(white_on_black, "4x4_50", method=method, select="middle", inverted=True)
        assert sorted(m.id for m in r.markers) == [3, 7], method
        assert (r.threshold is not None) == (method == "iterative")
        for m in r.markers:
            assert m.corners.shape == (4, 2) and m.corners.dtype == np.float32


def test_detection_releases_the_gil():
    # While a long detection runs in a thread, the main thread keeps running Python: its ticks
    # cover the detection's whole duration with no long gap. A detection holding the GIL would
    # leave one gap as long as itself.
    img = np.tile(scene(), (5, 3))
    noise = np.random.default_rng(7).integers(0, 40, img.shape)
    img = np.clip(img.astype(np.int64) - noise + 20, 0, 255).astype(np.uint8)
    window = {}

    def work():
        window["start"] = time.perf_counter()
        window["result"] = seamark.detect(img, 0, method="iterative")
        window["end"] = time.perf_counter()

    ticks = []
    t = threading.Thread(target=work)
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.0005)
    t.join()
    start, end = window["start"], window["end"]
    assert end - start > 0.1, "the detection is too short to tell"
    inside = [start] + [x for x in ticks if start < x < end] + [end]
    largest_gap = max(b - a for a, b in zip(inside, inside[1:]))
    assert largest_gap < 0.5 * (end - start), (largest_gap, end - start)
    # Threads give the same results as one after another.
    results = []
    threads = [threading.Thread(target=lambda: results.append(seamark.detect(img, 0))) for _ in range(3)]
    for x in threads:
        x.start()
    for x in threads:
        x.join()
    want = seamark.detect(img, 0)
    for r in results:
        assert [m.id for m in r.markers] == [m.id for m in want.markers]
        assert all(np.array_equal(a.corners, b.corners) for a, b in zip(r.markers, want.markers))


def test_draw_detected_markers_in_place():
    img = scene()
    corners, ids, _ = aruco.ArucoDetector(aruco.getPredefinedDictionary(0)).detectMarkers(img)
    bgr = np.stack([img] * 3, axis=2)
    out = aruco.drawDetectedMarkers(bgr, corners, ids)
    assert out is bgr
    c = corners[0][0]
    # The outline's first side is green (BGR (0, 255, 0)); the first corner's square red.
    mid = ((c[0] + c[1]) / 2).round().astype(int)
    assert tuple(bgr[mid[1], mid[0]]) == (0, 255, 0)
    x, y = c[0].round().astype(int)
    assert tuple(bgr[y - 3, x]) == (0, 0, 255)
    gray = img.copy()
    aruco.drawDetectedMarkers(gray, corners, None, (200, 0, 0))
    assert gray[mid[1], mid[0]] == 200
    with pytest.raises(ValueError):
        aruco.drawDetectedMarkers(bgr, corners, ids[:1])


def test_pose_gives_both_ippe_solutions():
    d = aruco.getPredefinedDictionary(0)
    corners, _, _ = aruco.ArucoDetector(d).detectMarkers(scene())
    K = np.array([[800.0, 0, 320], [0, 800, 150], [0, 0, 1]])
    poses = seamark.estimate_pose(corners[0], 0.1, K, np.zeros(5))
    assert len(poses) == 2
    assert poses[0].reprojection_error <= poses[1].reprojection_error
    assert poses[0].rvec.shape == (3, 1) and poses[0].tvec.shape == (3, 1)
    assert 0.5 < poses[0].tvec[2, 0] < 1.0  # 120 px for 0.1 m at f = 800: ~0.67 m
    it = seamark.estimate_pose(corners[0], 0.1, K, None, method="iterative")
    assert len(it) == 1
    assert np.allclose(it[0].tvec, poses[0].tvec, atol=1e-3)
    with pytest.raises(seamark.SeamarkError, match="marker length"):
        seamark.estimate_pose(corners[0], -1.0, K)


def test_y4m_reader_gives_every_frame():
    path = REPO / "samples" / "clip.y4m"
    r = seamark.Y4mReader(path)
    assert (r.width, r.height, r.fps) == (320, 240, 15.0)
    frames = list(r)
    assert [f[0] for f in frames] == list(range(len(frames))) and len(frames) == 16
    assert all(f[2].shape == (240, 320) and f[2].dtype == np.uint8 for f in frames)
    assert frames[3][1] == pytest.approx(3 / 15)
    assert seamark.Y4mReader(path).frame_count_estimate() == 16
    r2 = seamark.Y4mReader(path)
    assert r2.skip(5) == 5
    idx, _, luma = next(r2)
    assert idx == 5 and np.array_equal(luma, frames[5][2])
    end = seamark.Y4mReader(path)
    assert end.skip(100) == 16 and list(end) == []
    with pytest.raises(seamark.SeamarkError):
        seamark.Y4mReader(REPO / "samples" / "truth.json")


def cli_records(args, expect_code=0):
    run = subprocess.run([str(seamark_cli()), "detect", "-q", *args], capture_output=True, text=True)
    assert run.returncode == expect_code, run.stderr
    out = run.stdout
    recs = [json.loads(line) for line in out.splitlines() if line.strip()]
    for r in recs:
        r.pop("elapsed_ms", None)
    return [r for r in recs if "path" in r]


def without_time(records):
    for r in records:
        r.pop("elapsed_ms", None)
    return records


def test_detect_files_gives_the_clis_records(tmp_path):
    files = sorted(str(p.relative_to(REPO)) for p in (REPO / "samples" / "frames").iterdir())
    files.append("samples/clip.y4m")
    broken = tmp_path / "broken.png"
    broken.write_bytes(b"not a png")
    files.append(str(broken))
    cwd = os.getcwd()
    os.chdir(REPO)
    try:
        for method, select in (("iterative", "first"), ("none", "first"), ("clahe", "first")):
            want = cli_records(["--dict", "4x4_50", "--method", method, "--select", select, *files], 2)
            assert "error" in want[-1]
            got = without_time(seamark.detect_files(files, "4x4_50", method=method, select=select, jobs=2))
            assert len(got) == 4 + 16 + 1
            assert got == want, method
        some = without_time(seamark.detect_files(["samples/clip.y4m"], "4x4_50", method="iterative", frames=(3, 9)))
        assert [r["frame"] for r in some] == list(range(3, 9))
        allf = without_time(seamark.detect_files(["samples/clip.y4m"], "4x4_50", method="iterative", jobs=1))
        assert some == allf[3:9]
    finally:
        os.chdir(cwd)
    assert sum(len(r["markers"]) for r in allf) > 0
    with pytest.raises(seamark.SeamarkError, match="a directory"):
        seamark.detect_files([REPO / "samples"], 0)
    with pytest.raises(seamark.SeamarkError, match="jobs"):
        seamark.detect_files([], 0, jobs=0)
    with pytest.raises(seamark.SeamarkError, match="reversed"):
        seamark.detect_files([], 0, frames=(5, 2))
