"""Type stubs of the extension module (python/src/lib.rs). Most users want the wrappers in
`seamark` and `seamark.aruco`, which check arguments and return OpenCV's shapes."""

from os import PathLike
from typing import Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, PathLike]
_U8 = npt.NDArray[np.uint8]
_F32 = npt.NDArray[np.float32]

class SeamarkError(ValueError):
    """An error reported by seamark; the message is seamark's."""

class Dictionary:
    """A marker dictionary (`cv2.aruco.Dictionary`)."""

    @staticmethod
    def from_file(path: _Path) -> Dictionary: ...
    @staticmethod
    def from_text(text: str) -> Dictionary: ...
    @property
    def name(self) -> str: ...
    @property
    def markerSize(self) -> int: ...
    @property
    def maxCorrectionBits(self) -> int: ...
    @property
    def bytesList(self) -> _U8:
        """(markers, bytes per rotation, 4) uint8, OpenCV's memory layout."""
    def marker_bits(self, id: int) -> _U8: ...
    def __len__(self) -> int: ...

class DetectorParameters:
    """`cv2.aruco.DetectorParameters`: OpenCV's 35 fields by OpenCV's names (int, float and
    bool attributes, e.g. `adaptiveThreshConstant`, `detectInvertedMarker`)."""

    def __init__(self, **fields: Union[int, float, bool]) -> None: ...
    @staticmethod
    def read(path: _Path) -> DetectorParameters: ...
    @staticmethod
    def fields() -> List[str]: ...
    def validate(self) -> None: ...
    def __getattr__(self, name: str) -> Union[int, float, bool]: ...
    def __setattr__(self, name: str, value: Union[int, float, bool]) -> None: ...
    adaptiveThreshWinSizeMin: int
    adaptiveThreshWinSizeMax: int
    adaptiveThreshWinSizeStep: int
    adaptiveThreshConstant: float
    minMarkerPerimeterRate: float
    maxMarkerPerimeterRate: float
    polygonalApproxAccuracyRate: float
    minCornerDistanceRate: float
    minDistanceToBorder: int
    minMarkerDistanceRate: float
    minGroupDistance: float
    cornerRefinementMethod: int
    cornerRefinementWinSize: int
    relativeCornerRefinmentWinSize: float
    cornerRefinementMaxIterations: int
    cornerRefinementMinAccuracy: float
    markerBorderBits: int
    perspectiveRemovePixelPerCell: int
    perspectiveRemoveIgnoredMarginPerCell: float
    maxErroneousBitsInBorderRate: float
    minOtsuStdDev: float
    errorCorrectionRate: float
    aprilTagQuadDecimate: float
    aprilTagQuadSigma: float
    aprilTagMinClusterPixels: int
    aprilTagMaxNmaxima: int
    aprilTagCriticalRad: float
    aprilTagMaxLineFitMse: float
    aprilTagMinWhiteBlackDiff: int
    aprilTagDeglitch: int
    detectInvertedMarker: bool
    useAruco3Detection: bool
    minSideLengthCanonicalImg: int
    minMarkerLengthRatioOriginalImg: float
    validBitIdThreshold: float

class Y4mReader:
    """Frames of a y4m video: `(index, time_s, luma (H, W) uint8)`."""

    def __init__(self, path: _Path) -> None: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def fps(self) -> Optional[float]: ...
    def skip(self, n: int) -> int: ...
    def frame_count_estimate(self) -> int: ...
    def __iter__(self) -> Iterator[Tuple[int, Optional[float], _U8]]: ...
    def __next__(self) -> Tuple[int, Optional[float], _U8]: ...

def predefined_dictionary(which: Union[int, str]) -> Dictionary: ...
def predefined_dictionaries() -> List[Tuple[str, int]]: ...
def detect(
    image: _U8,
    dictionary: Dictionary,
    parameters: Optional[DetectorParameters] = ...,
    method: str = ...,
    select: str = ...,
) -> Tuple[_F32, npt.NDArray[np.int32], _F32, Optional[int]]: ...
def imread_gray(path: _Path) -> _U8: ...
def clahe(image: _U8, clip_limit: float = ..., tile_grid_size: Tuple[int, int] = ...) -> _U8: ...
def preprocess_clahe(image: _U8) -> _U8: ...
def preprocess_normalize(image: _U8) -> _U8: ...
def preprocess_threshold(image: _U8, t: int) -> _U8: ...
def generate_image_marker(dictionary: Dictionary, id: int, side_pixels: int, border_bits: int = ...) -> _U8: ...
def grid_board_image(
    dictionary: Dictionary,
    markers_x: int,
    markers_y: int,
    marker_length: float,
    separation: float,
    ids: Sequence[int],
    size: Tuple[int, int],
    margin: int,
    border_bits: int,
) -> _U8: ...
def grid_board_object_points(
    markers_x: int, markers_y: int, marker_length: float, separation: float, first_id: int
) -> List[Tuple[int, List[List[float]]]]: ...
def draw_detected_markers(
    image: _U8,
    corners: Sequence[Sequence[Sequence[float]]],
    ids: Optional[Sequence[int]] = ...,
    border_color: Tuple[int, int, int] = ...,
) -> None: ...
def estimate_pose_json(
    corners: Sequence[Sequence[float]],
    marker_length: float,
    camera_matrix: Sequence[Sequence[float]],
    dist_coeffs: Optional[Sequence[float]] = ...,
    method: str = ...,
) -> str: ...
def read_camera(path: _Path) -> Tuple[List[List[float]], List[float], Optional[Tuple[int, int]]]: ...
def detect_files_json(
    paths: Sequence[_Path],
    dictionary: Dictionary,
    parameters: Optional[DetectorParameters] = ...,
    method: str = ...,
    select: str = ...,
    jobs: Optional[int] = ...,
    frames: Optional[Tuple[int, Optional[int]]] = ...,
) -> List[str]: ...
def version() -> str: ...
