"""seamark: a pure-Rust ArUco / 3D binary marker detector for underwater robots.

Bit for bit with OpenCV 4.14 on lossless input. Two APIs:

* :mod:`seamark.aruco` — OpenCV's ``cv2.aruco`` names, shapes and dtypes: replace
  ``cv2.aruco`` by ``seamark.aruco`` and a script gives the same numbers.
* this module — seamark's own: :func:`detect` with the underwater pre-processing methods,
  the pre-processing functions, :func:`estimate_pose` (both IPPE solutions), camera files,
  :func:`detect_files` (the CLI's records, on a thread pool) and :class:`Y4mReader`.

:mod:`seamark.dask` maps detection over a ``dask.distributed`` cluster.

Calls that work on pixels release the GIL. Errors are :class:`SeamarkError` (a
``ValueError``) with seamark's message, ``OSError`` for files that cannot be read.
"""

from __future__ import annotations

import json
import os
from typing import Any, Iterable, List, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from . import _seamark
from ._seamark import (
    DetectorParameters,
    Dictionary,
    SeamarkError,
    Y4mReader,
)

__all__ = [
    "Detection",
    "DetectorParameters",
    "Dictionary",
    "Marker",
    "Pose",
    "SeamarkError",
    "Y4mReader",
    "clahe",
    "detect",
    "detect_files",
    "dictionary",
    "estimate_pose",
    "imread",
    "preprocess_clahe",
    "preprocess_normalize",
    "preprocess_threshold",
    "read_camera",
    "METHODS",
]

__version__ = _seamark.version()

#: The detection methods: OpenCV's detector on the gray image (``none``), the seed paper's
#: pre-processing (``clahe``, ``normalize``, ``iterative``) and seamark's ``underwater``.
METHODS = ("none", "clahe", "normalize", "iterative", "underwater")

DictionaryLike = Union[Dictionary, int, str]
PathLike = Union[str, "os.PathLike[str]"]


def dictionary(which: DictionaryLike) -> Dictionary:
    """A dictionary: a :class:`Dictionary`, OpenCV's number (``aruco.DICT_4X4_50``) or a name
    (``"DICT_4X4_50"``, ``"4x4_50"``)."""
    if isinstance(which, Dictionary):
        return which
    return _seamark.predefined_dictionary(which)


def _image(image: Any, what: str = "image") -> np.ndarray:
    """A C-contiguous uint8 (H, W) or (H, W, 3) array, or a clear error."""
    a = np.asarray(image)
    if a.dtype != np.uint8:
        raise TypeError(f"{what}: expected a uint8 array (8-bit gray or BGR), got dtype {a.dtype}")
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if not (a.ndim == 2 or (a.ndim == 3 and a.shape[2] == 3)):
        raise ValueError(
            f"{what}: expected shape (H, W) gray or (H, W, 3) BGR, got {a.shape}"
        )
    if a.shape[0] == 0 or a.shape[1] == 0:
        raise ValueError(f"{what}: the image is empty ({a.shape})")
    return np.ascontiguousarray(a)


class Marker(NamedTuple):
    """A detected marker: its id and corners (4, 2) float32, OpenCV's order (TL, TR, BR, BL of
    the outer border, pixel centres at integer coordinates)."""

    id: int
    corners: np.ndarray


class Detection(NamedTuple):
    """What :func:`detect` found."""

    #: Markers in the detector's order (OpenCV's for ``method="none"``).
    markers: List[Marker]
    #: Rejected candidates, each (4, 2) float32.
    rejected: List[np.ndarray]
    #: The iterative method's chosen threshold; ``None`` for the other methods.
    threshold: Optional[int]


def _parameters(parameters: Optional[DetectorParameters], inverted: Optional[bool]) -> DetectorParameters:
    if parameters is None:
        p = DetectorParameters()
    elif isinstance(parameters, DetectorParameters):
        p = DetectorParameters()
        for name in DetectorParameters.fields():
            setattr(p, name, getattr(parameters, name))
    else:
        raise TypeError("parameters: expected a seamark DetectorParameters")
    if inverted is not None:
        p.detectInvertedMarker = bool(inverted)
    return p


def detect(
    image: Any,
    dictionary: DictionaryLike,
    method: str = "none",
    select: str = "first",
    inverted: Optional[bool] = None,
    parameters: Optional[DetectorParameters] = None,
) -> Detection:
    """Detects markers in a gray (H, W) or BGR (H, W, 3) uint8 image.

    ``method``: one of :data:`METHODS` (``seamark detect --method``); ``select``: the iterative
    method's rule, ``first`` (the paper's) or ``middle``; ``inverted``: also accept
    white-bordered markers (3D binary markers; ``detectInvertedMarker``), overriding
    ``parameters``.
    """
    d = globals()["dictionary"](dictionary)
    p = _parameters(parameters, inverted)
    corners, ids, rejected, threshold = _seamark.detect(_image(image), d, p, method, select)
    markers = [Marker(int(i), c) for i, c in zip(ids, corners)]
    return Detection(markers, list(rejected), threshold)


def imread(path: PathLike) -> np.ndarray:
    """The gray image seamark (and OpenCV) detects on for an image file: ``cv2.imread`` then
    ``cvtColor(BGR2GRAY)``, JPEG as ``IMREAD_GRAYSCALE``, EXIF orientation applied."""
    return _seamark.imread_gray(os.fspath(path))


def clahe(image: Any, clip_limit: float = 40.0, tile_grid_size: Tuple[int, int] = (8, 8)) -> np.ndarray:
    """``cv2.createCLAHE(clip_limit, tile_grid_size).apply(image)`` (OpenCV's defaults)."""
    return _seamark.clahe(_image(image), float(clip_limit), tuple(tile_grid_size))


def preprocess_clahe(image: Any) -> np.ndarray:
    """The CLAHE method's image: CLAHE (clip 2, 8×8), invert, normalise 0..255, 3×3 box blur."""
    return _seamark.preprocess_clahe(_image(image))


def preprocess_normalize(image: Any) -> np.ndarray:
    """The normalisation method's image: min/max normalise to 0..255, invert."""
    return _seamark.preprocess_normalize(_image(image))


def preprocess_threshold(image: Any, t: int) -> np.ndarray:
    """One image of the iterative method: inverse binary threshold at ``t``, 3×3 box blur."""
    return _seamark.preprocess_threshold(_image(image), int(t))


class Pose(NamedTuple):
    """A pose (marker frame → camera frame) as OpenCV's ``rvec``, ``tvec`` (each (3, 1)
    float64) with its RMS reprojection error in pixels."""

    rvec: np.ndarray
    tvec: np.ndarray
    reprojection_error: float


def _pose(d: dict) -> Pose:
    return Pose(
        np.array(d["rvec"], dtype=np.float64).reshape(3, 1),
        np.array(d["tvec"], dtype=np.float64).reshape(3, 1),
        float(d["reprojection_error"]),
    )


def estimate_pose(
    corners: Any,
    marker_length: float,
    camera_matrix: Any,
    dist_coeffs: Any = None,
    method: str = "ippe",
) -> List[Pose]:
    """A marker's pose from its corners ((4, 2) or OpenCV's (1, 4, 2)).

    ``method="ippe"`` (``SOLVEPNP_IPPE_SQUARE``): both solutions, best first, as
    ``cv2.solvePnPGeneric`` orders them; ``"iterative"`` (``SOLVEPNP_ITERATIVE``): one. The
    object points are OpenCV's for a square marker of side ``marker_length`` centred at the
    origin; the translation comes out in ``marker_length``'s unit.
    """
    c = np.asarray(corners, dtype=np.float32).reshape(4, 2)
    k = np.asarray(camera_matrix, dtype=np.float64).reshape(3, 3)
    d = None if dist_coeffs is None else [float(v) for v in np.asarray(dist_coeffs, dtype=np.float64).ravel()]
    r = json.loads(
        _seamark.estimate_pose_json(c.tolist(), float(marker_length), k.tolist(), d, method)
    )
    poses = [_pose(r)]
    if r.get("alternative") is not None:
        poses.append(_pose(r["alternative"]))
    return poses


def read_camera(path: PathLike) -> Tuple[np.ndarray, np.ndarray, Optional[Tuple[int, int]]]:
    """A camera file (OpenCV FileStorage YAML/JSON, ROS ``camera_info`` YAML):
    ``(camera_matrix (3, 3), dist_coeffs (1, N), image_size (width, height) or None)``."""
    k, d, size = _seamark.read_camera(os.fspath(path))
    return (
        np.array(k, dtype=np.float64),
        np.array(d, dtype=np.float64).reshape(1, -1),
        size,
    )


def detect_files(
    paths: Iterable[PathLike],
    dictionary: DictionaryLike,
    method: str = "none",
    select: str = "first",
    inverted: Optional[bool] = None,
    parameters: Optional[DetectorParameters] = None,
    jobs: Optional[int] = None,
    frames: Optional[Tuple[int, Optional[int]]] = None,
) -> List[dict]:
    """Detects markers in image files and y4m videos on ``jobs`` threads (default: one per
    core) and returns ``seamark detect``'s records (the JSONL lines as dicts: ``path``,
    ``frame``, ``time_s``, ``width``, ``height``, ``method``, ``dictionary``, ``threshold``,
    ``markers`` [{``id``, ``corners``}], ``elapsed_ms``; or ``error``), in input order.

    ``frames=(a, b)`` keeps frames ``a <= i < b`` of videos (``b=None``: to the end), as
    ``seamark detect --frames a..b``. A file that cannot be read gives an error record, as in
    the CLI.
    """
    d = globals()["dictionary"](dictionary)
    p = _parameters(parameters, inverted)
    ps = [os.fspath(x) for x in paths]
    for p_ in ps:
        if os.path.isdir(p_):
            raise SeamarkError(
                f"{p_}: a directory; pass its files (e.g. sorted(pathlib.Path(d).glob('*.png')))"
            )
    if frames is not None:
        a, b = frames
        frames = (int(a), None if b is None else int(b))
    return [json.loads(r) for r in _seamark.detect_files_json(ps, d, p, method, select, jobs, frames)]


from . import aruco  # noqa: E402  (after the names it builds on)

# seamark.dask is imported on demand (it needs dask and pandas): `import seamark.dask`.
