"""Golden detections: cv2.aruco.ArucoDetector.detectMarkers on every fixture's gray image, for
parameter sets covering every refinement method, inverted markers, Aruco3 and other fields,
and the seed paper's pre-processing methods (CLAHE, normalisation, iterative threshold).

Per fixture, tests/fixtures/golden/detect/<name>.json (format: tests/fixtures/README.md).
"""

import os

import cv2
import numpy as np

from .common import GOLDEN, ROOT, f32, sha256, write_json
from .corpus import opencv_gray
from .cpu import normalize_minmax

OUT = os.path.join(GOLDEN, "detect")
FALLBACK_DICTIONARY = "DICT_4X4_50"

# Parameter sets: DetectorParameters field overrides, OpenCV's names.
PARAM_SETS = {
    "default": {},
    "inverted": {"detectInvertedMarker": True},
    "subpix": {"cornerRefinementMethod": cv2.aruco.CORNER_REFINE_SUBPIX},
    "contour": {"cornerRefinementMethod": cv2.aruco.CORNER_REFINE_CONTOUR},
    "inverted_subpix": {"detectInvertedMarker": True, "cornerRefinementMethod": cv2.aruco.CORNER_REFINE_SUBPIX},
    "inverted_contour": {"detectInvertedMarker": True, "cornerRefinementMethod": cv2.aruco.CORNER_REFINE_CONTOUR},
    "aruco3": {"useAruco3Detection": True},
    "aruco3_ratio002": {"useAruco3Detection": True, "minMarkerLengthRatioOriginalImg": 0.02},
    "aruco3_ratio005_side16": {
        "useAruco3Detection": True, "minMarkerLengthRatioOriginalImg": 0.05, "minSideLengthCanonicalImg": 16,
    },
    "scales_misc": {
        "adaptiveThreshWinSizeMin": 5, "adaptiveThreshWinSizeMax": 41, "adaptiveThreshWinSizeStep": 6,
        "adaptiveThreshConstant": 10.0, "minMarkerPerimeterRate": 0.02, "maxMarkerPerimeterRate": 2.0,
        "polygonalApproxAccuracyRate": 0.05, "minCornerDistanceRate": 0.1, "minDistanceToBorder": 1,
    },
    "grouping_misc": {
        "minMarkerDistanceRate": 0.05, "minGroupDistance": 0.5, "detectInvertedMarker": True,
        "minDistanceToBorder": 0,
    },
    "bits_misc": {
        "perspectiveRemovePixelPerCell": 8, "perspectiveRemoveIgnoredMarginPerCell": 0.2,
        "maxErroneousBitsInBorderRate": 0.5, "minOtsuStdDev": 2.0, "errorCorrectionRate": 1.0,
        "validBitIdThreshold": 0.4,
    },
    "border2": {"markerBorderBits": 2, "errorCorrectionRate": 0.3},
    "subpix_misc": {
        "cornerRefinementMethod": cv2.aruco.CORNER_REFINE_SUBPIX, "cornerRefinementWinSize": 3,
        "relativeCornerRefinmentWinSize": 0.5, "cornerRefinementMaxIterations": 10,
        "cornerRefinementMinAccuracy": 0.01,
    },
}

# The seed paper's methods run the detector with default parameters on the pre-processed image.
ITERATIVE_THRESHOLDS = list(range(0, 256, 5))


def detector(dict_name, overrides):
    p = cv2.aruco.DetectorParameters()
    for k, v in overrides.items():
        assert hasattr(p, k), k
        setattr(p, k, v)
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dict_name))
    return cv2.aruco.ArucoDetector(d, p)


def pack(ids, corners):
    """Canonical bytes of a detection list: per marker i32 id (or nothing if ids is None) and
    the 8 float32 corner coordinates, little-endian (same as tests/detect_parity.rs)."""
    out = bytearray()
    for i, c in enumerate(corners):
        if ids is not None:
            out += np.int32(ids[i]).tobytes()
        out += np.ascontiguousarray(np.asarray(c, dtype="<f4").reshape(4, 2)).tobytes()
    return bytes(out)


def result(det, gray):
    corners, ids, rejected = det.detectMarkers(gray)
    ids = [] if ids is None else [int(i) for i in np.asarray(ids).reshape(-1)]
    corners = [np.asarray(c, dtype=np.float32).reshape(4, 2) for c in corners]
    rejected = [np.asarray(c, dtype=np.float32).reshape(4, 2) for c in rejected]
    return {
        "ids": ids,
        "corners": [[[f32(x), f32(y)] for x, y in c] for c in corners],
        "rejected": len(rejected),
        "rejected_sha256": sha256(pack(None, rejected)),
    }, ids, corners


def method_clahe(gray):
    g = cv2.createCLAHE(clipLimit=2.0, tileGridSize=(8, 8)).apply(gray)
    g = cv2.bitwise_not(g)
    g = normalize_minmax(g, 0, 255)
    return cv2.blur(g, (3, 3))


def method_normalize(gray):
    g = normalize_minmax(gray, 0, 255)
    return cv2.bitwise_not(g)


def iterative(det, gray):
    counts, hashes, per_t = [], [], {}
    for t in ITERATIVE_THRESHOLDS:
        _, b = cv2.threshold(gray, t, 255, cv2.THRESH_BINARY_INV)
        b = cv2.blur(b, (3, 3))
        r, ids, corners = result(det, b)
        counts.append(len(ids))
        hashes.append(sha256(pack(ids, corners)))
        per_t[t] = r
    best = max(counts)
    first = ITERATIVE_THRESHOLDS[counts.index(best)]
    # middle: the middle (lower middle for even lengths) of the longest run of consecutive
    # thresholds at the maximum count; the first such run on ties
    runs, start = [], None
    for i, c in enumerate(counts + [None]):
        if c == best and start is None:
            start = i
        elif c != best and start is not None:
            runs.append((start, i - start))
            start = None
    s, n = max(runs, key=lambda r: (r[1], -r[0]))
    middle = ITERATIVE_THRESHOLDS[s + (n - 1) // 2]
    return {
        "thresholds": ITERATIVE_THRESHOLDS,
        "counts": counts,
        "sha256": hashes,
        "first": first,
        "middle": middle,
        "at_first": per_t[first],
        "at_middle": per_t[middle],
    }


def param_text(v):
    """A DetectorParameters override as the text `--param NAME=VALUE` takes."""
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(v)


def fixture_gray(entry, gray_golden):
    g, _ = opencv_gray(os.path.join(ROOT, entry["file"]))
    assert sha256(g) == gray_golden[entry["name"]]["sha256"], entry["name"]
    return g


PARAM_FILES = os.path.join(ROOT, "tests", "fixtures", "params")


def write_param_files():
    """DetectorParameters files written by OpenCV itself (writeDetectorParameters), YAML and
    JSON, plain and inside a named mapping; golden/detect_params.json lists what each holds."""
    os.makedirs(PARAM_FILES, exist_ok=True)
    listing = {}
    for name in ("default", "scales_misc", "bits_misc", "subpix_misc", "aruco3_ratio002"):
        p = cv2.aruco.DetectorParameters()
        for k, v in PARAM_SETS[name].items():
            setattr(p, k, v)
        for ext in ("yml", "json"):
            for node in ("", "detector"):
                fname = f"{name}{'_named' if node else ''}.{ext}"
                path = os.path.join(PARAM_FILES, fname)
                fs = cv2.FileStorage(path, cv2.FILE_STORAGE_WRITE)
                p.writeDetectorParameters(fs, node)
                fs.release()
                listing[fname] = {k: (int(v) if isinstance(v, bool) else v) for k, v in PARAM_SETS[name].items()}
    write_json(os.path.join(GOLDEN, "detect_params.json"), listing)


def export():
    import json

    write_param_files()

    with open(os.path.join(ROOT, "tests", "fixtures", "manifest.json")) as f:
        entries = json.load(f)["fixtures"]
    with open(os.path.join(GOLDEN, "gray.json")) as f:
        gray_golden = json.load(f)
    cv2.setNumThreads(1)
    for e in entries:
        gray = fixture_gray(e, gray_golden)
        dict_name = e.get("dictionary") or FALLBACK_DICTIONARY
        record = {"dictionary": dict_name, "width": int(gray.shape[1]), "height": int(gray.shape[0]), "sets": {}}
        for name, overrides in PARAM_SETS.items():
            try:
                r, _, _ = result(detector(dict_name, overrides), gray)
            except cv2.error as ex:
                # OpenCV refuses the input (e.g. Aruco3 on an image of fewer than 256 pixels:
                # buildPyramid gets a negative level count); seamark must return an error too.
                r = {"error": str(ex).strip().splitlines()[-1]}
            r["params"] = {k: param_text(v) for k, v in overrides.items()}
            record["sets"][name] = r
        det = detector(dict_name, {})
        record["methods"] = {
            "clahe": result(det, method_clahe(gray))[0],
            "normalize": result(det, method_normalize(gray))[0],
            "iterative": iterative(det, gray),
        }
        write_json(os.path.join(OUT, f"{e['name']}.json"), record)
