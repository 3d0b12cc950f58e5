"""Stage `bits`: marker bit extraction and identification (golden/bits.json).

For every (image, quad, marker size 4..7) this reproduces OpenCV 4.14's `_extractCellPixelRatio`
(objdetect/src/aruco/aruco_detector.cpp) with exactly OpenCV's calls in OpenCV's order:

    M = getPerspectiveTransform(corners, [(0,0), (S-1,0), (S-1,S-1), (0,S-1)])
    canonical = warpPerspective(gray, M, (S, S), INTER_NEAREST)
    mean, std = meanStdDev(canonical[c/2 : S-c/2, c/2 : S-c/2])
    if std < minOtsuStdDev: every ratio = 1 if mean > 127 else 0
    else: level, binary = threshold(canonical, 125, 255, THRESH_BINARY | THRESH_OTSU)
          ratio[y][x] = float32(countNonZero(cell)) / float32(cell.size)   (cell shrunk by the margin)

then `_getBorderErrors` (float32 comparisons), the inverted-marker switch of `_identifyOneCandidate`
(`1 - ratio` in float32) and `cv2.aruco.Dictionary.identify(onlyCellPixelRatio,
maxCorrectionRate, validBitIdThreshold)` -- the ratio-based overload, which the 4.14 Python binding
exposes -- for detectInvertedMarker false and true.

Quads: the candidates OpenCV's ArucoDetector itself produces on every fixture (accepted markers as
returned, the same markers in the corner order before `correctCornerPosition`, and the rejected
candidates; default parameters and detectInvertedMarker=True; the fixture's dictionary or
DICT_4X4_50), plus deterministic random quads (SplitMix64) of several kinds: generic, convex,
nearly degenerate, exactly degenerate, tiny, off the image, exact .5 ties, jittered candidates.
Random quads also run on some of the shared random images.

`detected` records every marker `detectMarkersWithConfidence` returns, with the corner order before
`correctCornerPosition` (recovered with a probe dictionary, see `candidate_order`) and OpenCV's
confidence.
"""

import os

import cv2
import numpy as np

from . import random_images
from .common import FIXTURES, GOLDEN, ROOT, f32, sha256, splitmix64, write_json
from .corpus import opencv_gray

MARKER_SIZES = (4, 5, 6, 7)
BORDER = 1
CELL = 4
MARGIN_RATE = 0.13
MIN_OTSU_STD_DEV = 5.0
MAX_BORDER_RATE = 0.35
VALID_BIT = np.float32(0.49)
ERROR_CORRECTION_RATE = 0.6
# Dictionary per marker size when the image's own dictionary has another size.
SIZE_DICTS = {4: "DICT_4X4_50", 5: "DICT_5X5_100", 6: "DICT_6X6_250", 7: "DICT_7X7_1000"}
RANDOM_SEED = 0xB175_0000_0000_0000
RANDOM_QUADS_PER_FIXTURE = 3
# Rejected candidates of each fixture kept as cases (the first ones, in OpenCV's order): the
# corpus size limit.
MAX_REJECTED_PER_FIXTURE = 10
RANDOM_QUADS_PER_RANDOM_IMAGE = 6
RANDOM_IMAGE_STEP = 8
KINDS = ["generic", "convex", "near_degenerate", "degenerate", "tiny", "off_image", "ties", "jitter"]


def dictionary(name):
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))


def fixed_point_gray(bgr):
    """BT.601 in OpenCV's fixed point (yuv_shift 14); IPP's cvtColor differs on a few pixels."""
    c = bgr.astype(np.int64)
    return ((c[..., 0] * 1868 + c[..., 1] * 9617 + c[..., 2] * 4899 + (1 << 13)) >> 14).astype(np.uint8)


def load_images():
    """(key, gray, meta) for every distinct fixture gray image the Rust test can rebuild, then
    every RANDOM_IMAGE_STEP-th random image."""
    import json

    manifest = json.load(open(os.path.join(FIXTURES, "manifest.json")))["fixtures"]
    # Prefer fixtures whose gray the test reads directly: 8-bit gray files, then JPEGs (gray PNG
    # stored by the corpus stage), then 8-bit colour files (fixed-point gray plus patches).
    def rank(f):
        jpeg = f["file"].lower().endswith((".jpg", ".jpeg"))
        if not jpeg and f["channels"] == 1 and f["bit_depth"] == 8:
            return 0
        if jpeg:
            return 1
        if f["channels"] == 3 and f["bit_depth"] == 8:
            return 2
        return 3

    seen = set()
    out = []
    for f in sorted(manifest, key=lambda f: (rank(f), f["name"])):
        path = os.path.join(ROOT, f["file"])
        gray, _ = opencv_gray(path)
        h = sha256(gray)
        if h in seen or rank(f) == 3:
            continue
        seen.add(h)
        meta = {"source": "fixture", "fixture": f["name"], "sha256": h,
                "width": int(gray.shape[1]), "height": int(gray.shape[0]),
                "dictionary": f.get("dictionary") or "DICT_4X4_50"}
        if rank(f) == 2:
            approx = fixed_point_gray(cv2.imread(path, cv2.IMREAD_COLOR))
            idx = np.flatnonzero(approx.reshape(-1) != gray.reshape(-1))
            meta["gray_patch"] = " ".join(f"{i}:{gray.reshape(-1)[i]}" for i in idx)
        out.append((f["name"], gray, meta))
    out.sort(key=lambda t: t[0])
    for i in range(0, random_images.COUNT, RANDOM_IMAGE_STEP):
        img, kind = random_images.generate(i)
        meta = {"source": "random", "random_index": i, "sha256": sha256(img),
                "width": int(img.shape[1]), "height": int(img.shape[0]), "dictionary": None}
        out.append((f"random_{i}", img, meta))
    return out


def canonical_side(n):
    return (n + 2 * BORDER) * CELL


def extract(gray, corners, n):
    """_extractCellPixelRatio with OpenCV's calls, plus the intermediates."""
    side = canonical_side(n)
    dst = np.array([[0, 0], [side - 1, 0], [side - 1, side - 1], [0, side - 1]], np.float32)
    m = cv2.getPerspectiveTransform(corners, dst)
    canonical = cv2.warpPerspective(gray, m, (side, side), flags=cv2.INTER_NEAREST)
    inner = canonical[CELL // 2:side - CELL // 2, CELL // 2:side - CELL // 2]
    mean, std = cv2.meanStdDev(inner)
    mean, std = float(mean[0, 0]), float(std[0, 0])
    cells = n + 2 * BORDER
    if std < MIN_OTSU_STD_DEV:
        ratios = np.full((cells, cells), 1.0 if mean > 127 else 0.0, np.float32)
        level = None
    else:
        level, binary = cv2.threshold(canonical, 125, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
        level = int(level)
        margin = int(MARGIN_RATE * CELL)
        size = CELL - 2 * margin
        ratios = np.zeros((cells, cells), np.float32)
        for y in range(cells):
            for x in range(cells):
                square = binary[y * CELL + margin:y * CELL + margin + size,
                                x * CELL + margin:x * CELL + margin + size]
                ratios[y, x] = np.float32(cv2.countNonZero(square)) / np.float32(square.size)
    return m, canonical, mean, std, level, ratios


def border_errors(ratios):
    inv = np.float32(1) - VALID_BIT
    ring = np.ones(ratios.shape, bool)
    ring[BORDER:-BORDER, BORDER:-BORDER] = False
    r = ratios[ring]
    return int((r > VALID_BIT).sum()), int((r < inv).sum())


def identify(ratios, n, d, inverted_allowed):
    """_identifyOneCandidate after the extraction: [typ, id, rotation] (typ 0: rejected)."""
    black, white = border_errors(ratios)
    errors, typ = black, 1
    if inverted_allowed and white < black:
        errors, typ = white, 2
        ratios = cv2.subtract(np.ones_like(ratios), ratios)
    if errors > int(n * n * MAX_BORDER_RATE):
        return [0, -1, -1]
    only = np.ascontiguousarray(ratios[BORDER:-BORDER, BORDER:-BORDER])
    ok, idx, rot = d.identify(only, ERROR_CORRECTION_RATE, float(VALID_BIT))
    return [typ, int(idx), int(rot)] if ok else [0, -1, -1]


def corners_text(q):
    return " ".join(repr(f32(v)) for v in np.asarray(q, np.float32).reshape(-1))


def floats_text(values):
    return " ".join(repr(float(v)) for v in np.asarray(values).reshape(-1))


class Words:
    """Consecutive SplitMix64 words of one stream, as uniform doubles in [0, 1)."""

    def __init__(self, seed):
        self.seed, self.i = seed, 0

    def u(self):
        w = int(splitmix64(self.seed, 1, self.i)[0])
        self.i += 1
        return (w >> 11) * 2.0 ** -53

    def range(self, lo, hi):
        return lo + (hi - lo) * self.u()

    def int(self, n):
        return min(int(self.u() * n), n - 1)


def random_quad(rng, kind, w, h, real_quads):
    """One random quad (4 × 2 float32) of `kind` for a w × h image."""
    w, h = max(w, 1), max(h, 1)
    span = max(w, h)
    if kind == "generic":
        q = [[rng.range(-0.25 * w, 1.25 * w), rng.range(-0.25 * h, 1.25 * h)] for _ in range(4)]
    elif kind in ("convex", "jitter") and not (kind == "jitter" and real_quads):
        cx, cy = rng.range(0, w), rng.range(0, h)
        side = rng.range(4, 0.6 * span + 4)
        a = rng.range(0, 2 * np.pi)
        q = []
        for k in range(4):
            t = a + k * np.pi / 2
            r = side / np.sqrt(2) * rng.range(0.7, 1.3)
            q.append([cx + r * np.cos(t), cy + r * np.sin(t)])
    elif kind == "jitter":
        base = real_quads[rng.int(len(real_quads))]
        q = [[x + rng.range(-0.5, 0.5), y + rng.range(-0.5, 0.5)] for x, y in base]
    elif kind == "near_degenerate":
        q = [[rng.range(0, w), rng.range(0, h)] for _ in range(4)]
        i, j, k = rng.int(4), rng.int(4), rng.int(4)
        t = rng.range(-1, 2)
        eps = 10.0 ** -rng.range(1, 6)
        if i != j and k not in (i, j):
            q[k] = [q[i][0] + t * (q[j][0] - q[i][0]) + eps, q[i][1] + t * (q[j][1] - q[i][1]) - eps]
        else:
            q[(i + 1) % 4] = [q[i][0] + eps, q[i][1] + eps * rng.range(-1, 1)]
    elif kind == "degenerate":
        q = [[rng.range(0, w), rng.range(0, h)] for _ in range(4)]
        sub = rng.int(4)
        if sub == 0:  # two equal corners
            q[1] = list(q[0])
        elif sub == 1:  # all equal
            q = [list(q[0])] * 4
        elif sub == 2:  # collinear on integer coordinates
            x0, y0 = float(int(q[0][0])), float(int(q[0][1]))
            dx, dy = float(rng.int(7) - 3), float(rng.int(7) - 3)
            q = [[x0 + k * dx, y0 + k * dy] for k in (0, 1, 3, 2)]
        else:  # two pairs of equal corners
            q[1] = list(q[0])
            q[3] = list(q[2])
    elif kind == "tiny":
        x, y = rng.range(0, w), rng.range(0, h)
        s = 10.0 ** rng.range(-4, 0.3)
        q = [[x, y], [x + s, y + rng.range(-0.2, 0.2) * s], [x + s, y + s], [x, y + s]]
    elif kind == "off_image":
        side = rng.range(5, span)
        x = rng.range(-2 * side - 10, -side) if rng.u() < 0.5 else rng.range(w + 1, w + side)
        y = rng.range(-side, h + side)
        q = [[x, y], [x + side, y], [x + side, y + side], [x, y + side]]
        if rng.u() < 0.5:
            q = [[b, a] for a, b in q]
    elif kind == "ties":
        # Axis-aligned squares whose scale makes canonical pixels land on exact .5 source ties.
        n = MARKER_SIZES[rng.int(len(MARKER_SIZES))]
        s = canonical_side(n) - 1
        scale = [0.5, 1.5, 2.5, 0.25, 1.25, 3.5][rng.int(6)]
        x0 = float(rng.int(max(1, w))) + [0.0, 0.5, 0.25][rng.int(3)]
        y0 = float(rng.int(max(1, h))) + [0.0, 0.5, 0.25][rng.int(3)]
        e = s * scale
        q = [[x0, y0], [x0 + e, y0], [x0 + e, y0 + e], [x0, y0 + e]]
        return np.array(q, np.float64).astype(np.float32), n
    else:
        raise ValueError(kind)
    return np.array(q, np.float64).astype(np.float32), None


def detector_runs(gray, dict_name):
    """detectMarkersWithConfidence with default parameters and with detectInvertedMarker."""
    d = dictionary(dict_name)
    runs = []
    for inverted in (False, True):
        p = cv2.aruco.DetectorParameters()
        p.detectInvertedMarker = inverted
        corners, ids, conf, rejected = cv2.aruco.ArucoDetector(d, p).detectMarkersWithConfidence(gray)
        ids = [] if ids is None else [int(v) for v in np.asarray(ids).reshape(-1)]
        conf = [] if conf is None else [float(v) for v in np.asarray(conf, np.float32).reshape(-1)]
        runs.append((inverted, [c.reshape(4, 2).astype(np.float32) for c in corners], ids, conf,
                     [r.reshape(4, 2).astype(np.float32) for r in rejected]))
    return runs


def candidate_order(gray, d, inverted, q, marker_id):
    """The detector's candidate corners before `correctCornerPosition`, and the rotation.

    Every cyclic shift of the output corners identifies consistently (shifting the quad rotates
    the code), so the order cannot be recovered from the output alone. Instead the detector runs
    again with a dictionary of four markers, marker r holding rotation r of `marker_id`'s code in
    all four of its rotation slots: a candidate matching rotation r of the code is then marker r
    at rotation 0, returned with its corners unrotated. The candidate whose corners are a cyclic
    shift of `q` by r gives the order; `correctCornerPosition(candidate, r)` must equal `q`.
    """
    # A bytesList row is CV_8UC4 of nbytes "pixels", but in memory rotation r occupies bytes
    # r*nbytes .. (r+1)*nbytes of the row (C++ indexes it as plain bytes).
    mem = d.bytesList[marker_id].reshape(-1)
    nb = mem.size // 4
    rows = [np.tile(mem[r * nb:(r + 1) * nb], 4).reshape(nb, 4) for r in range(4)]
    probe = cv2.aruco.Dictionary(np.stack(rows), d.markerSize, d.maxCorrectionBits)
    p = cv2.aruco.DetectorParameters()
    p.detectInvertedMarker = inverted
    corners, ids, _ = cv2.aruco.ArucoDetector(probe, p).detectMarkers(gray)
    ids = [] if ids is None else [int(v) for v in np.asarray(ids).reshape(-1)]
    found = []
    for c, r in zip(corners, ids):
        c = c.reshape(4, 2).astype(np.float32)
        rotated = np.array([c[(i + 4 - r) % 4] for i in range(4)], np.float32)  # std::rotate
        if np.array_equal(rotated, q):
            found.append((c, r))
    assert len(found) == 1, (marker_id, len(found))
    return found[0]


def export():
    cv2.setNumThreads(1)
    images = {}
    quads = []
    quad_keys = set()
    detected = []

    def add_quad(key, origin, q, tie_size=None):
        k = (key, np.asarray(q, np.float32).tobytes())
        if k in quad_keys:
            return
        quad_keys.add(k)
        quads.append((key, origin, np.asarray(q, np.float32), tie_size))

    loaded = load_images()
    for image_index, (key, gray, meta) in enumerate(loaded):
        own = meta["dictionary"]
        own_size = dictionary(own).markerSize if own else None
        meta["dictionaries"] = {str(n): own if own_size == n else SIZE_DICTS[n] for n in MARKER_SIZES}
        images[key] = meta
        h, w = gray.shape
        real = []
        if meta["source"] == "fixture":
            dict_name = meta["dictionary"]
            d = dictionary(dict_name)
            n = d.markerSize
            for inverted, corners, ids, conf, rejected in detector_runs(gray, dict_name):
                for q, marker_id, c in zip(corners, ids, conf):
                    cand, r = candidate_order(gray, d, inverted, q, marker_id)
                    ratios = extract(gray, cand, n)[5]
                    assert identify(ratios, n, d, inverted)[1:] == [marker_id, r], (key, marker_id)
                    typ = identify(ratios, n, d, inverted)[0]
                    detected.append({"image": key, "dictionary": dict_name,
                                     "detect_inverted_marker": inverted, "id": marker_id,
                                     "rotation": r, "inverted": typ == 2,
                                     "candidate": corners_text(cand), "corners": corners_text(q),
                                     "confidence": f32(c)})
                    add_quad(key, "candidate", cand)
                    add_quad(key, "accepted", q)
                    real.append(cand.astype(np.float64).tolist())
                for q in rejected[:MAX_REJECTED_PER_FIXTURE]:
                    add_quad(key, "rejected", q)
                    real.append(q.astype(np.float64).tolist())
            count = RANDOM_QUADS_PER_FIXTURE
        else:
            count = RANDOM_QUADS_PER_RANDOM_IMAGE
        rng = Words(RANDOM_SEED + image_index)
        for k in range(count):
            kind = KINDS[(image_index + k) % len(KINDS)]
            q, tie_size = random_quad(rng, kind, w, h, real)
            add_quad(key, "random:" + kind, q, tie_size)

    grays = {key: gray for key, gray, _ in loaded}
    cases = []
    stored = {}
    for qi, (key, origin, q, tie_size) in enumerate(quads):
        gray = grays[key]
        own = images[key]["dictionary"]
        own_size = dictionary(own).markerSize if own else None
        # Random quads at every size, candidates in the detector's order at the image's own size
        # and one other; rejected candidates and accepted markers in output order (a cyclic
        # shift of a candidate) at the image's own marker size only, to keep the golden small.
        if origin.startswith("random"):
            sizes = MARKER_SIZES
        elif origin == "candidate":
            sizes = [own_size, 6 if own_size == 4 else 4]
        else:
            sizes = [own_size]
        for n in sizes:
            d = dictionary(images[key]["dictionaries"][str(n)])
            m, canonical, mean, std, level, ratios = extract(gray, q, n)
            black, white = border_errors(ratios)
            area = (CELL - 2 * int(MARGIN_RATE * CELL)) ** 2
            counts = np.rint(ratios.astype(np.float64) * area).astype(int)
            assert area < 36 and np.array_equal(ratios, counts.astype(np.float32) / np.float32(area))
            normal, inverted = identify(ratios, n, d, False), identify(ratios, n, d, True)
            case = {"quad": qi, "n": n,
                    "matrix": floats_text(m), "canonical_sha256": sha256(canonical),
                    "mean": mean, "std_dev": std, "otsu": level,
                    "white": "".join(np.base_repr(int(c), 36).lower() for c in counts.reshape(-1)),
                    "border": f"{black} {white}",
                    "normal": " ".join(map(str, normal)), "inverted": " ".join(map(str, inverted))}
            if m[2, 2] != 1.0:
                # getPerspectiveTransform left its LU path (singular system or residual >= 1e-8)
                # and returned the SVD null vector (documented in tests/fixtures/README.md).
                case["svd_fallback"] = True
            # The whole canonical image for the first two markers the detector identified in
            # each image, at their size, and for the exact-tie quads at the size they were built
            # for (the others by hash only, to keep the golden small).
            if (origin == "candidate" and n == own_size and stored.get(key, 0) < 2) or tie_size == n:
                case["canonical"] = canonical.tobytes().hex()
                stored[key] = stored.get(key, 0) + 1
            cases.append(case)

    area = (CELL - 2 * int(MARGIN_RATE * CELL)) ** 2
    write_json(os.path.join(GOLDEN, "bits.json"), {
        "params": {"markerBorderBits": BORDER, "perspectiveRemovePixelPerCell": CELL,
                   "perspectiveRemoveIgnoredMarginPerCell": MARGIN_RATE,
                   "minOtsuStdDev": MIN_OTSU_STD_DEV,
                   "maxErroneousBitsInBorderRate": MAX_BORDER_RATE,
                   "validBitIdThreshold": f32(VALID_BIT),
                   "errorCorrectionRate": ERROR_CORRECTION_RATE},
        "cell_area": area,
        "images": images,
        "quads": [{"image": key, "origin": origin, "corners": corners_text(q)}
                  for key, origin, q, _ in quads],
        "case_count": len(cases),
        "cases": cases,
        "detected_count": len(detected),
        "detected": detected,
    })
