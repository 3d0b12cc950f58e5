"""The wheel under another CPython (.ci/run: 3.9 and 3.13): it imports, and detectMarkers on
three fixtures equals OpenCV's goldens bit for bit. Run as a script (no pytest needed)."""

import json
import pathlib
import sys

import numpy as np

import seamark
from seamark import aruco

REPO = pathlib.Path(__file__).resolve().parents[2]
manifest = {f["name"]: f for f in json.loads((REPO / "tests/fixtures/manifest.json").read_text())["fixtures"]}
checked = 0
for name in ("air_noise", "uw_1080p_1_inv", "mixed_normal_inverted"):
    golden = json.loads((REPO / "tests/fixtures/golden/detect" / f"{name}.json").read_text())
    gray = seamark.imread(REPO / manifest[name]["file"])
    d = aruco.getPredefinedDictionary(getattr(aruco, golden["dictionary"]))
    corners, ids, _ = aruco.ArucoDetector(d).detectMarkers(gray)
    want = golden["sets"]["default"]
    got_ids = [] if ids is None else ids.ravel().tolist()
    assert got_ids == want["ids"], name
    for c, w in zip(corners, want["corners"]):
        assert np.array_equal(c.reshape(4, 2), np.asarray(w, dtype=np.float32)), name
    checked += len(got_ids)
assert checked > 0
print(f"Python {sys.version.split()[0]}: seamark {seamark.__version__}, {checked} markers as OpenCV's")
