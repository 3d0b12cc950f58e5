"""Shared paths and helpers of the Python suite.

Two environments run it (python/README.md, .ci/run): a fresh venv with the wheel, pytest and
Dask runs every file but test_opencv.py (`--ignore python/tests/test_opencv.py`); the oracle's
pinned OpenCV 4.14 venv runs test_opencv.py (seamark.aruco against cv2.aruco on every fixture
image). Selection is explicit: nothing is skipped, and test_opencv.py fails without cv2.
"""

import json
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
FIXTURES = REPO / "tests" / "fixtures"
GOLDEN = FIXTURES / "golden"


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "opencv: compares with cv2.aruco; needs the oracle's OpenCV 4.14 venv"
    )


@pytest.fixture(scope="session")
def manifest():
    return {f["name"]: f for f in json.loads((FIXTURES / "manifest.json").read_text())["fixtures"]}


def params_from_golden(names_values):
    """DetectorParameters from a golden's {OpenCV name: text} overrides."""
    import seamark

    p = seamark.DetectorParameters()
    for name, text in names_values.items():
        t = str(text).strip().lower()
        if t in ("true", "false"):
            v = t == "true"
        else:
            try:
                v = int(t)
            except ValueError:
                v = float(t)
        setattr(p, name, v)
    return p
