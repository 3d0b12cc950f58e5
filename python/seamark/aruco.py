"""OpenCV's ``cv2.aruco`` API on seamark: same names, arguments, shapes and dtypes.

Replacing ``cv2.aruco`` by ``seamark.aruco`` in a script gives the same numbers (bit for bit on
lossless images; the test suite checks it against OpenCV 4.14 on every fixture)::

    from seamark import aruco
    dictionary = aruco.getPredefinedDictionary(aruco.DICT_4X4_50)
    detector = aruco.ArucoDetector(dictionary, aruco.DetectorParameters())
    corners, ids, rejected = detector.detectMarkers(gray)

What ``cv2.aruco`` has and this module has not: ``refineDetectedMarkers``, ChArUco and
diamonds, ``CORNER_REFINE_APRILTAG``, boards other than ``GridBoard``. ``drawDetectedMarkers`` draws OpenCV's outlines pixel for pixel, in
OpenCV's colours, but the first corner's square without anti-aliasing and the ids in seamark's
bitmap font (not OpenCV's Hershey font).
"""

from __future__ import annotations

from typing import Any, Optional, Sequence, Tuple

import numpy as np

from . import _image, _seamark
from ._seamark import DetectorParameters, Dictionary

__all__ = [
    "ArucoDetector",
    "DetectorParameters",
    "Dictionary",
    "GridBoard",
    "drawDetectedMarkers",
    "generateImageMarker",
    "getPredefinedDictionary",
    "CORNER_REFINE_NONE",
    "CORNER_REFINE_SUBPIX",
    "CORNER_REFINE_CONTOUR",
]

# DICT_4X4_50 = 0, … DICT_ARUCO_MIP_36h12 = 21: OpenCV's numbers and names.
for _name, _number in _seamark.predefined_dictionaries():
    globals()[_name] = _number
    __all__.append(_name)
del _name, _number

CORNER_REFINE_NONE = 0
CORNER_REFINE_SUBPIX = 1
CORNER_REFINE_CONTOUR = 2
#: OpenCV's number; seamark does not implement AprilTag corner refinement (setting it raises).
CORNER_REFINE_APRILTAG = 3


def getPredefinedDictionary(dict: Any) -> Dictionary:  # noqa: A002 (OpenCV's argument name)
    """``cv2.aruco.getPredefinedDictionary(dict)``: by OpenCV's number (``DICT_4X4_50``)."""
    return _seamark.predefined_dictionary(dict)


def _opencv_shapes(corners: np.ndarray, ids: Optional[np.ndarray], rejected: np.ndarray):
    """OpenCV's Python return shapes: tuples of (1, 4, 2) float32 arrays; ids (N, 1) int32 or
    None."""
    out_corners = tuple(np.ascontiguousarray(corners[i : i + 1]) for i in range(len(corners)))
    out_rejected = tuple(np.ascontiguousarray(rejected[i : i + 1]) for i in range(len(rejected)))
    out_ids = None if ids is None or len(ids) == 0 else ids.reshape(-1, 1).astype(np.int32)
    return out_corners, out_ids, out_rejected


class ArucoDetector:
    """``cv2.aruco.ArucoDetector(dictionary, detectorParams)``."""

    def __init__(
        self,
        dictionary: Optional[Dictionary] = None,
        detectorParams: Optional[DetectorParameters] = None,
        refineParams: Any = None,
    ) -> None:
        if refineParams is not None:
            raise NotImplementedError(
                "seamark does not implement refineDetectedMarkers (refineParams)"
            )
        self._dictionary = dictionary if dictionary is not None else getPredefinedDictionary(0)
        self._params = detectorParams if detectorParams is not None else DetectorParameters()

    def detectMarkers(
        self, image: Any, corners: Any = None, ids: Any = None, rejectedImgPoints: Any = None
    ) -> Tuple[Tuple[np.ndarray, ...], Optional[np.ndarray], Tuple[np.ndarray, ...]]:
        """``(corners, ids, rejectedImgPoints)`` exactly as OpenCV returns them. The image is
        8-bit gray or BGR (converted as ``cvtColor(BGR2GRAY)``). The output arguments are
        accepted for compatibility and ignored (as in OpenCV's Python, use the returns)."""
        c, i, r, _ = _seamark.detect(_image(image), self._dictionary, self._params, "none", "first")
        return _opencv_shapes(c, i, r)

    def getDictionary(self) -> Dictionary:
        return self._dictionary

    def setDictionary(self, dictionary: Dictionary) -> None:
        self._dictionary = dictionary

    def getDetectorParameters(self) -> DetectorParameters:
        return self._params

    def setDetectorParameters(self, detectorParameters: DetectorParameters) -> None:
        self._params = detectorParameters


def generateImageMarker(
    dictionary: Dictionary, id: int, sidePixels: int, img: Any = None, borderBits: int = 1  # noqa: A002
) -> np.ndarray:
    """``cv2.aruco.generateImageMarker``: the (sidePixels, sidePixels) uint8 marker image."""
    return _seamark.generate_image_marker(dictionary, int(id), int(sidePixels), int(borderBits))


class GridBoard:
    """``cv2.aruco.GridBoard(size, markerLength, markerSeparation, dictionary, ids)``: ``ids``
    row by row from the top-left, OpenCV's default ``0, 1, …``; any ids, repeated ones too, as
    OpenCV (they are checked against the dictionary when the board is drawn, as OpenCV does)."""

    def __init__(
        self,
        size: Sequence[int],
        markerLength: float,
        markerSeparation: float,
        dictionary: Dictionary,
        ids: Any = None,
    ) -> None:
        nx, ny = (int(v) for v in size)
        if nx <= 0 or ny <= 0:
            raise _seamark.SeamarkError(f"GridBoard: size must be positive, got {tuple(size)}")
        if ids is None:
            listed = np.arange(nx * ny, dtype=np.int32)
        else:
            listed = np.asarray(ids).ravel().astype(np.int32)
            if len(listed) != nx * ny:
                raise _seamark.SeamarkError(
                    f"GridBoard: {len(listed)} ids for a {nx}×{ny} board ({nx * ny} markers)"
                )
        self._size = (nx, ny)
        self._length = float(markerLength)
        self._separation = float(markerSeparation)
        self._dictionary = dictionary
        self._ids = listed
        # The geometry, checked here (the ids do not change it).
        self._corners = [
            c
            for _, c in _seamark.grid_board_object_points(
                nx, ny, self._length, self._separation, 0
            )
        ]

    def getGridSize(self) -> Tuple[int, int]:
        return self._size

    def getMarkerLength(self) -> float:
        return self._length

    def getMarkerSeparation(self) -> float:
        return self._separation

    def getDictionary(self) -> Dictionary:
        return self._dictionary

    def getIds(self) -> np.ndarray:
        """The ids, (N,) int32 as OpenCV returns them."""
        return self._ids.copy()

    def getObjPoints(self) -> Tuple[np.ndarray, ...]:
        """Each marker's corners (4, 3) float32 in board coordinates, OpenCV's order."""
        return tuple(np.array(c, dtype=np.float32) for c in self._corners)

    def generateImage(
        self, outSize: Sequence[int], img: Any = None, marginSize: int = 0, borderBits: int = 1
    ) -> np.ndarray:
        """``GridBoard.generateImage(outSize, marginSize, borderBits)``: (height, width) uint8."""
        w, h = (int(v) for v in outSize)
        nx, ny = self._size
        return _seamark.grid_board_image(
            self._dictionary, nx, ny, self._length, self._separation, self._ids.tolist(),
            (w, h), int(marginSize), int(borderBits),
        )


def drawDetectedMarkers(
    image: np.ndarray,
    corners: Sequence[Any],
    ids: Any = None,
    borderColor: Sequence[int] = (0, 255, 0),
) -> np.ndarray:
    """``cv2.aruco.drawDetectedMarkers``: draws on ``image`` (uint8 (H, W, 3) BGR or (H, W)
    gray) in place and returns it. The outlines are OpenCV's pixel for pixel and the colours
    OpenCV's; the first corner's square is drawn without anti-aliasing and the ids in seamark's
    bitmap font."""
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8:
        raise TypeError("drawDetectedMarkers: image must be a uint8 numpy array")
    if not image.flags.writeable:
        raise ValueError("drawDetectedMarkers: image is read-only")
    quads = [np.asarray(c, dtype=np.float32).reshape(4, 2).tolist() for c in corners]
    id_list = None if ids is None else [int(v) for v in np.asarray(ids).ravel()]
    color = tuple(int(v) for v in list(borderColor)[:3])
    if len(color) != 3 or any(v < 0 or v > 255 for v in color):
        raise ValueError(f"drawDetectedMarkers: borderColor must be 3 values 0..255, got {borderColor}")
    _seamark.draw_detected_markers(image, quads, id_list, color)
    return image
