"""seamark's Python API against the oracle's goldens (OpenCV 4.14's own outputs, committed in
tests/fixtures/golden): the same comparisons as the Rust parity tests, through the wheel."""

import hashlib
import json
import struct

import numpy as np
import pytest
import xxhash

import seamark
from seamark import aruco

from conftest import FIXTURES, GOLDEN, REPO, params_from_golden

DETECT_GOLDENS = sorted((GOLDEN / "detect").glob("*.json"))


def sha256(b: bytes) -> str:
    return hashlib.sha256(b).hexdigest()


def xxh3_128(b: bytes) -> str:
    """The pre-processing goldens' digest (tests/fixtures/README.md)."""
    return xxhash.xxh3_128_hexdigest(b)


def pack(corners, ids=None) -> bytes:
    """Per marker: little-endian int32 id (when given), then 8 float32 coordinates."""
    out = b""
    for k, c in enumerate(corners):
        if ids is not None:
            out += struct.pack("<i", int(ids[k]))
        out += np.asarray(c, dtype="<f4").reshape(8).tobytes()
    return out


def test_every_detect_golden_is_found():
    assert len(DETECT_GOLDENS) >= 80


def check(what, corners, ids, rejected, want, tolerance=0.0):
    got_ids = [] if ids is None else [int(i) for i in ids.ravel()]
    assert got_ids == want["ids"], f"{what}: ids"
    assert len(corners) == len(want["corners"])
    for k, (c, w) in enumerate(zip(corners, want["corners"])):
        assert c.dtype == np.float32 and c.shape == (1, 4, 2), f"{what}: OpenCV's shape"
        w32 = np.asarray(w, dtype=np.float32).reshape(1, 4, 2)
        if tolerance == 0.0:
            assert np.array_equal(c.view(np.uint32), w32.view(np.uint32)), f"{what}: marker {k}"
        else:
            assert np.max(np.abs(c.astype(np.float64) - w32)) <= tolerance, f"{what}: marker {k}"
    assert len(rejected) == want["rejected"], f"{what}: rejected count"
    assert sha256(pack([r.reshape(4, 2) for r in rejected])) == want["rejected_sha256"], (
        f"{what}: rejected corners"
    )


@pytest.mark.parametrize("golden", DETECT_GOLDENS, ids=lambda p: p.stem)
def test_detect_markers_matches_opencv(golden, manifest):
    g = json.loads(golden.read_text())
    fixture = manifest[golden.stem]
    gray = seamark.imread(REPO / fixture["file"])
    gray_golden = json.loads((GOLDEN / "gray.json").read_text())[golden.stem]
    assert sha256(gray.tobytes()) == gray_golden["sha256"], "OpenCV's gray image"
    d = aruco.getPredefinedDictionary(getattr(aruco, g["dictionary"]))
    for name, want in g["sets"].items():
        what = f"{golden.stem}/{name}"
        params = params_from_golden(want.get("params", {}))
        detector = aruco.ArucoDetector(d, params)
        if "error" in want:
            with pytest.raises(seamark.SeamarkError):
                detector.detectMarkers(gray)
            continue
        corners, ids, rejected = detector.detectMarkers(gray)
        subpix = want["params"].get("cornerRefinementMethod") == "1" or want["params"].get(
            "useAruco3Detection"
        ) == "true"
        check(what, corners, ids, rejected, want, 1e-3 if subpix else 0.0)
        if ids is None:
            assert corners == ()


@pytest.mark.parametrize("golden", DETECT_GOLDENS, ids=lambda p: p.stem)
def test_methods_match_the_papers_pipeline_in_opencv(golden, manifest):
    g = json.loads(golden.read_text())
    gray = seamark.imread(REPO / manifest[golden.stem]["file"])
    for method in ("clahe", "normalize"):
        want = g["methods"][method]
        r = seamark.detect(gray, g["dictionary"], method=method)
        corners = [m.corners.reshape(1, 4, 2) for m in r.markers]
        ids = np.array([m.id for m in r.markers], dtype=np.int32) if r.markers else None
        check(f"{golden.stem}/{method}", corners, ids, r.rejected, want)
    it = g["methods"]["iterative"]
    for select, key in (("first", "at_first"), ("middle", "at_middle")):
        r = seamark.detect(gray, g["dictionary"], method="iterative", select=select)
        assert r.threshold == it[select], f"{golden.stem}/iterative {select}: threshold"
        want = it[key]
        assert [m.id for m in r.markers] == want["ids"]
        got = pack([m.corners for m in r.markers])
        assert got == pack(want["corners"]), f"{golden.stem}/iterative {select}: corners"


def test_preprocessing_functions_match_opencv(manifest):
    g = json.loads((GOLDEN / "preprocess.json").read_text())
    assert g["digest"] == "xxh3_128"
    digits = g["digest_hex_digits"]
    ops = g["ops"]
    fns = {"method_clahe": seamark.preprocess_clahe, "method_normalize": seamark.preprocess_normalize}
    for op in ops:
        if op.startswith("clahe:"):
            _, clip, grid = op.split(":")
            cols, rows = (int(v) for v in grid.split("x"))
            fns[op] = lambda img, c=float(clip), t=(cols, rows): seamark.clahe(img, c, t)
    checked = 0
    for name, want in g["images"].items():
        gray = seamark.imread(REPO / manifest[name]["file"])
        for i, op in enumerate(ops):
            if op in fns:
                out = fns[op](gray)
                assert out.shape == gray.shape and out.dtype == np.uint8
                assert xxh3_128(out.tobytes())[:digits] == want["out"][i], f"{name}: {op}"
                checked += 1
        for t, digest in zip(g["sweep_thresholds"][::5], want["sweep"][::5]):
            out = seamark.preprocess_threshold(gray, t)
            assert xxh3_128(out.tobytes())[:digits] == digest, f"{name}: sweep t={t}"
            checked += 1
    assert checked == len(g["images"]) * (22 + len(g["sweep_thresholds"][::5]))


def test_generated_markers_match_opencv():
    g = json.loads((GOLDEN / "markers.json").read_text())
    n = 0
    for case in g["cases"][::7]:
        d = aruco.getPredefinedDictionary(getattr(aruco, case["dictionary"]))
        for side, want in zip(case["sides"], case["sha256_64"]):
            img = aruco.generateImageMarker(d, case["id"], side, borderBits=case["border_bits"])
            assert img.shape == (side, side) and img.dtype == np.uint8
            assert sha256(img.tobytes())[:16] == want, f"{case} side {side}"
            n += 1
    assert n > 1000
    for r in g["refusals"]:
        d = aruco.getPredefinedDictionary(getattr(aruco, r["dictionary"]))
        if r["opencv"] == "refused":
            with pytest.raises(seamark.SeamarkError):
                aruco.generateImageMarker(d, r["id"], r["side"], borderBits=r["border_bits"])
        else:
            aruco.generateImageMarker(d, r["id"], r["side"], borderBits=r["border_bits"])


def board_drawings(board, case, g):
    """Draws `board` at every size of golden `g`'s `case`: the hashes where OpenCV drew, a
    SeamarkError where it refused. Returns the numbers drawn and refused."""
    drawn = refused = 0
    for hi, h in enumerate(g["heights"]):
        for wi, w in enumerate(g["widths"]):
            want = case["sha256_64"][hi][wi]
            draw = lambda: board.generateImage((w, h), marginSize=case["margin"], borderBits=case["border_bits"])  # noqa: E731
            if want is None:
                with pytest.raises(seamark.SeamarkError):
                    draw()
                refused += 1
            else:
                img = draw()
                assert img.shape == (h, w)
                assert sha256(img.tobytes())[:16] == want, f"{case['dictionary']} {w}x{h}"
                drawn += 1
    return drawn, refused


def test_grid_boards_match_opencv():
    g = json.loads((GOLDEN / "boards.json").read_text())
    drawn = refused = 0
    for case in g["cases"][::3]:
        d = aruco.getPredefinedDictionary(getattr(aruco, case["dictionary"]))
        n = case["markers_x"] * case["markers_y"]
        board = aruco.GridBoard(
            (case["markers_x"], case["markers_y"]),
            case["marker_length"],
            case["separation"],
            d,
            np.arange(case["first_id"], case["first_id"] + n, dtype=np.int32),
        )
        n_drawn, n_refused = board_drawings(board, case, g)
        drawn, refused = drawn + n_drawn, refused + n_refused
    assert drawn > 100 and refused > 100


def test_grid_boards_of_listed_ids_match_opencv():
    g = json.loads((GOLDEN / "board_ids.json").read_text())
    drawn = refused = 0
    for case in g["cases"]:
        d = aruco.getPredefinedDictionary(getattr(aruco, case["dictionary"]))
        board = aruco.GridBoard(
            (case["markers_x"], case["markers_y"]),
            case["marker_length"],
            case["separation"],
            d,
            case["ids"],
        )
        assert board.getIds().tolist() == case["ids"]
        n_drawn, n_refused = board_drawings(board, case, g)
        drawn, refused = drawn + n_drawn, refused + n_refused
    assert (drawn, refused) == (g["drawn"], g["refused"])


def test_dictionaries_match_opencv():
    g = json.loads((GOLDEN / "dictionaries.json").read_text())
    for name, want in g.items():
        if not name.startswith("DICT_"):
            continue
        d = aruco.getPredefinedDictionary(getattr(aruco, name))
        assert d.markerSize == want["marker_size"]
        assert d.maxCorrectionBits == want["max_correction_bits"]
        assert d.bytesList.shape == (len(want["bytes_list"]), want["nbytes"], 4)
        got = [d.bytesList[m].tobytes().hex() for m in range(len(d))]
        assert got == want["bytes_list"], name


def test_parameter_files_read_as_opencv_reads_them():
    g = json.loads((GOLDEN / "detect_params.json").read_text())
    for file, want in g.items():
        path = FIXTURES / "params" / file
        p = seamark.DetectorParameters.read(path)
        text = path.read_text()
        # writeDetectorParameters writes 25 of the 35 fields: the others keep their defaults.
        held = {n for n in seamark.DetectorParameters.fields() if f"{n}:" in text or f'"{n}"' in text}
        assert len(held) == 25, file
        for name in seamark.DetectorParameters.fields():
            if name not in held or name not in want:
                assert getattr(p, name) == getattr(seamark.DetectorParameters(), name), f"{file}: {name}"
        for name, value in want.items():
            if name not in held:
                continue
            got = getattr(p, name)
            if isinstance(got, bool):
                assert got == bool(value), f"{file}: {name}"
            elif isinstance(got, float):
                assert got == float(np.float32(value)) or got == value, f"{file}: {name}"
            else:
                assert got == value, f"{file}: {name}"


def rodrigues(rvec):
    r = np.asarray(rvec, dtype=np.float64).ravel()
    theta = np.linalg.norm(r)
    if theta < 1e-300:
        return np.eye(3)
    k = r / theta
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * K @ K


def test_marker_poses_match_opencv_ippe_square_and_iterative():
    cases = json.loads((GOLDEN / "pose" / "markers.json").read_text())
    checked = 0
    for c in cases:
        cam = c["camera"]
        K = [[cam["fx"], 0, cam["cx"]], [0, cam["fy"], cam["cy"]], [0, 0, 1]]
        corners = np.array(c["corners"], dtype=np.float32)
        for method, key, tol in (("ippe", "ippe_square", 1e-6), ("iterative", "iterative", 1e-5)):
            want = c.get(key)
            if not want:
                continue
            got = seamark.estimate_pose(corners, c["marker_length"], K, cam["dist"] or None, method)
            assert len(got) == len(want), f"{c['name']}: {method} solutions"
            for g_, w in zip(got, want):
                dr = np.max(np.abs(rodrigues(g_.rvec) - np.array(w["rotation"])))
                t = np.array(w["tvec"])
                dt = np.linalg.norm(g_.tvec.ravel() - t) / np.linalg.norm(t)
                de = abs(g_.reprojection_error - w["reprojection_error"])
                assert dr <= tol and dt <= tol and de <= tol, (c["name"], method, dr, dt, de)
                checked += 1
    assert checked > 100


def test_camera_files_read():
    for path in sorted((FIXTURES / "cameras" / "opencv").glob("*")):
        if path.suffix not in (".yml", ".yaml", ".json"):
            continue
        k, d, size = seamark.read_camera(path)
        assert k.shape == (3, 3) and k[2, 2] == 1.0 and k[0, 0] > 0
        assert d.ndim == 2 and d.shape[0] == 1
    bad = sorted((FIXTURES / "cameras" / "malformed").glob("*"))
    assert bad
    for path in bad:
        with pytest.raises((seamark.SeamarkError, OSError)):
            seamark.read_camera(path)
