"""Contours and polygon goldens: findContours(RETR_LIST, CHAIN_APPROX_NONE), approxPolyDP,
isContourConvex, arcLength and pointPolygonTest (golden/contours.json, golden/polygon.json).

Every binary input is something the Rust test rebuilds without seamark's other stages (see
INPUT_SOURCES; adding a source is adding one generator function to that list):

- "fixture": OpenCV's gray image of every fixture, as is (nonzero = foreground) and thresholded
  `v > 90` and `v > 160`;
- "random": the 240 shared random images, as is and `v > 127`;
- "tricky": hand-made binaries (lines, single pixels, holes, border contact, checkerboards, nested
  rings, 1xN, Nx1, 1x1), stored in the golden as rows of '.' and '#'.

Python's cv2.findContours always asks for the hierarchy and so runs the Suzuki scanner of
contours_new.cpp, while the ArUco detector (C++, no hierarchy) runs findTRUContours
(contours_truco.cpp). The only Python route into findTRUContours is SimpleBlobDetector with
collectContours, which keeps the contours of nonzero area; every input is checked to give the
same nonzero-area contours through both, with 1 and with 4 threads, and the golden records how
many were compared.

Canonical contour serialisation (hashed with SHA-256): for each contour in OpenCV's order a
little-endian u32 point count, then the points as little-endian i32 x, i32 y.
"""

import json
import os
import sys

import cv2
import numpy as np

from . import corpus, random_images
from .common import GOLDEN, ROOT, rel, sha256, splitmix64, write_bytes, write_json

# Inputs whose contours have at most this many points in total are stored in full.
FULL_POINTS = 600
# Contour hashes are also given per block (first 16 hex digits), at most this many blocks per
# input, so that a failing test can say where the first difference is.
BLOCKS = 16
APPROX_BLOCKS = 8
# approxPolyDP is run on contours with at least this many points, at most APPROX_MAX per input
# (every k-th of them in OpenCV's order when there are more).
APPROX_MIN_LEN = 20
APPROX_MAX = 400
# The detector's rule (polygonalApproxAccuracyRate) and a fixed small epsilon.
APPROX_VARIANTS = [
    {"name": "rate_0.03_closed", "rate": 0.03, "abs": 0.0, "closed": True},
    {"name": "abs_1.5_closed", "rate": 0.0, "abs": 1.5, "closed": True},
    {"name": "rate_0.03_open", "rate": 0.03, "abs": 0.0, "closed": False},
]


# ----------------------------------------------------------------------------------------------
# Inputs. Each source yields (record, binary image); `record` says how to rebuild the image.


def fixture_inputs():
    with open(os.path.join(ROOT, "tests", "fixtures", "manifest.json")) as f:
        fixtures = json.load(f)["fixtures"]
    for fx in fixtures:
        gray, _ = corpus.opencv_gray(os.path.join(ROOT, fx["file"]))
        yield {"source": "fixture", "fixture": fx["name"], "rule": "nonzero"}, gray
        for t in (90, 160):
            yield {"source": "fixture", "fixture": fx["name"], "rule": f"gt{t}"}, gt(gray, t)


def random_inputs():
    for i, img, _kind in random_images.images():
        yield {"source": "random", "index": i, "rule": "nonzero"}, img
        yield {"source": "random", "index": i, "rule": "gt127"}, gt(img, 127)


def tricky_inputs():
    for name, img in tricky_images():
        rows = ["".join("#" if v else "." for v in row) for row in img]
        yield {"source": "tricky", "name": name, "rows": rows}, img


def adaptive_png_inputs():
    """The detector's real input: adaptiveThreshold(MEAN_C, BINARY_INV, win, 7) of 1080p frames,
    stored as PNG in golden/contours/ (also the benchmark images of benches/contours.rs).
    "noisy": uw_1080p_10_inv plus seeded noise in [-15, 15] (sum of two 4-bit SplitMix64 fields),
    like a noisy camera frame (~10^5 contours)."""
    gray, _ = corpus.opencv_gray(os.path.join(ROOT, "tests/fixtures/images/synthetic/uw_1080p_10_inv.jpg"))
    h, w = gray.shape
    r = splitmix64(0xBE9C4, h * w).reshape(h, w)
    noise = (r & np.uint64(15)).astype(np.int64) + ((r >> np.uint64(8)) & np.uint64(15)).astype(np.int64) - 15
    noisy = np.clip(gray.astype(np.int64) + noise, 0, 255).astype(np.uint8)
    for name, src, win in [("uw_1080p_10_inv_at23", gray, 23), ("uw_1080p_10_inv_noisy_at3", noisy, 3),
                           ("uw_1080p_10_inv_noisy_at23", noisy, 23)]:
        b = cv2.adaptiveThreshold(src, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, win, 7)
        path = os.path.join(GOLDEN, "contours", f"{name}.png")
        # zlib level 6: level 9 spent 6 s on each noisy image (10^5 contours) for 12 % less
        # size, in each of the golden check's five regenerations per CI run. Only the pixels
        # are read (the contour tests, benches/contours.rs).
        ok, png = cv2.imencode(".png", b, [cv2.IMWRITE_PNG_COMPRESSION, 6])
        assert ok
        write_bytes(path, png.tobytes())
        yield {"source": "png", "file": rel(path), "name": name}, b


INPUT_SOURCES = [fixture_inputs, random_inputs, tricky_inputs, adaptive_png_inputs]


def gt(img, t):
    """`v > t` as 255 / 0 (the Rust tests use the same one-line rule)."""
    return np.where(img > t, 255, 0).astype(np.uint8)


def from_art(*rows):
    return np.array([[255 if c == "#" else 0 for c in r] for r in rows], np.uint8)


def tricky_images():
    """Small hand-made binaries, deterministic."""
    out = []
    add = lambda name, img: out.append((name, np.ascontiguousarray(img.astype(np.uint8))))
    add("1x1_on", from_art("#"))
    add("1x1_off", from_art("."))
    add("1xN_full", from_art("#" * 9))
    add("1xN_pattern", from_art("#.##.###..#"))
    add("Nx1_full", from_art(*("#" * 7)))
    add("Nx1_pattern", from_art(*"#.##.###..#"))
    add("2x2_full", from_art("##", "##"))
    add("2x2_diag", from_art("#.", ".#"))
    add("2x2_anti", from_art(".#", "#."))
    add("full_7x5", from_art(*(["#######"] * 5)))
    add("corner_pixels", from_art("#...#", ".....", "..#..", ".....", "#...#"))
    add("hline", from_art(".......", ".#####.", "......."))
    add("vline", from_art("...", ".#.", ".#.", ".#.", "..."))
    add("diagonal", from_art("#....", ".#...", "..#..", "...#.", "....#"))
    add("antidiagonal", from_art("....#", "...#.", "..#..", ".#...", "#...."))
    add("cross", from_art("..#..", "..#..", "#####", "..#..", "..#.."))
    add("x_shape", from_art("#...#", ".#.#.", "..#..", ".#.#.", "#...#"))
    add("L_shape", from_art("#....", "#....", "#....", "#####"))
    add("T_shape", from_art("#####", "..#..", "..#..", "..#.."))
    add("U_shape", from_art("#...#", "#...#", "#...#", "#####"))
    add("ring_3x3", from_art("###", "#.#", "###"))
    add("ring_in_frame", from_art(".....", ".###.", ".#.#.", ".###.", "....."))
    add("frame_is_border", from_art("######", "#....#", "#.##.#", "#.##.#", "#....#", "######"))
    add("hole_diagonal_pair", from_art("#####", "#.###", "##.##", "#####"))
    add("hole_touching_hole", from_art("######", "#..#.#", "#..#.#", "######"))
    add("holes_8connected", from_art("#######", "#.#.#.#", "##.#.##", "#.#.#.#", "#######"))
    add("staircase", from_art("#.....", ".#....", ".##...", "...#..", "...##.", ".....#"))
    add("left_edge_blob", from_art("....", "##..", "#...", "##..", "...."))
    add("right_edge_blob", from_art("....", "..##", "...#", "..##", "...."))
    add("top_edge_blob", from_art(".###.", ".#.#.", "....."))
    add("bottom_edge_blob", from_art(".....", ".#.#.", ".###."))
    add("touch_all_edges", from_art("..#..", ".....", "#...#", ".....", "..#.."))
    add("comb", from_art("#.#.#.#", "#.#.#.#", "#######"))
    add("inverted_comb", from_art("#######", "#.#.#.#", "#.#.#.#"))
    add("spike_into_hole", from_art("#######", "#.....#", "#.###.#", "#..#..#", "#.....#", "#######"))
    add("island_in_hole_in_island", nested_rings(9, 1))
    add("nested_rings_21", nested_rings(21, 1))
    add("nested_rings_2px_22", nested_rings(22, 2))
    add("checker_1px_8x8", checker(8, 8, 1, 0))
    add("checker_1px_9x7_odd", checker(9, 7, 1, 1))
    add("checker_2px_12x10", checker(12, 10, 2, 0))
    add("checker_3px_13x13", checker(13, 13, 3, 1))
    add("spiral_15", spiral(15))
    add("spiral_16", spiral(16))
    add("concentric_diamonds", diamonds(17))
    add("lines_all_angles", lines_all_angles())
    for k in range(6):
        add(f"random_16x12_{k}", seeded_noise(16, 12, k))
    return out


def nested_rings(n, width):
    img = np.zeros((n, n), np.uint8)
    k, on = 0, True
    while k <= (n - 1) // 2:
        if on:
            img[k : n - k, k : n - k] = 255
        else:
            img[k : n - k, k : n - k] = 0
        k += width
        on = not on
    return img


def checker(w, h, cell, phase):
    y, x = np.mgrid[0:h, 0:w]
    return np.where(((x // cell + y // cell + phase) % 2) == 0, 255, 0).astype(np.uint8)


def spiral(n):
    """A one-pixel wall spiralling inwards, one-pixel corridors."""
    img = np.zeros((n, n), np.uint8)
    seq = [n - 1, n - 1, n - 1]
    length = n - 3
    while length > 0:
        seq += [length, length]
        length -= 2
    x, y = 0, 0
    img[y, x] = 255
    for k, length in enumerate(seq):
        dx, dy = [(1, 0), (0, 1), (-1, 0), (0, -1)][k % 4]
        for _ in range(length):
            x, y = x + dx, y + dy
            img[y, x] = 255
    return img


def diamonds(n):
    c = n // 2
    y, x = np.mgrid[0:n, 0:n]
    d = np.abs(x - c) + np.abs(y - c)
    return np.where(d % 3 == 0, 255, 0).astype(np.uint8)


def lines_all_angles():
    img = np.zeros((41, 41), np.uint8)
    for k in range(16):
        a = np.pi * k / 16
        x1 = int(round(20 + 18 * np.cos(a)))
        y1 = int(round(20 - 18 * np.sin(a)))
        x2 = int(round(20 - 18 * np.cos(a)))
        y2 = int(round(20 + 18 * np.sin(a)))
        cv2.line(img, (x1, y1), (x2, y2), 255, 1, cv2.LINE_8)
    cv2.rectangle(img, (0, 0), (40, 40), 255, 1)
    return img


def seeded_noise(w, h, k):
    r = splitmix64(0xC0A7_0000 + k, w * h)
    return np.where((r % np.uint64(100)).reshape(h, w) < np.uint64(30 + 8 * k), 255, 0).astype(
        np.uint8
    )


def gray_fixups():
    """For fixtures that are neither JPEG (gray/*.png holds OpenCV's gray) nor 8-bit gray PNG:
    the pixels where OpenCV's COLOR_BGR2GRAY (IPP) differs from the integer rule
    (4899 R + 9617 G + 1868 B + 8192) >> 14 applied to imread's 8-bit BGR, as [index, value],
    so a test can rebuild OpenCV's gray exactly without seamark's decoder."""
    with open(os.path.join(ROOT, "tests", "fixtures", "manifest.json")) as f:
        fixtures = json.load(f)["fixtures"]
    out = {}
    for fx in fixtures:
        if fx["file"].lower().endswith((".jpg", ".jpeg")):
            continue
        if fx["channels"] == 1 and fx["bit_depth"] == 8:
            continue
        path = os.path.join(ROOT, fx["file"])
        bgr = cv2.imread(path, cv2.IMREAD_COLOR).astype(np.int64)
        gray, _ = corpus.opencv_gray(path)
        rule = (bgr[..., 2] * 4899 + bgr[..., 1] * 9617 + bgr[..., 0] * 1868 + 8192) >> 14
        flat_rule, flat_gray = rule.reshape(-1), gray.reshape(-1).astype(np.int64)
        bad = np.nonzero(flat_rule != flat_gray)[0]
        out[fx["name"]] = [[int(i), int(flat_gray[i])] for i in bad]
    return out


# ----------------------------------------------------------------------------------------------
# OpenCV calls.


def find_contours(binary):
    cs, _ = cv2.findContours(binary, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    return [np.ascontiguousarray(c.reshape(-1, 2), dtype=np.int32) for c in cs]


def tru_contours(binary):
    """findTRUContours' list (the detector's path), reached through SimpleBlobDetector: the
    contours with nonzero moments m00, in findContours order."""
    p = cv2.SimpleBlobDetector_Params()
    p.minThreshold, p.maxThreshold, p.thresholdStep = 127, 128, 10
    p.minRepeatability = 1
    p.filterByArea = p.filterByCircularity = p.filterByInertia = False
    p.filterByConvexity = p.filterByColor = False
    p.collectContours = True
    d = cv2.SimpleBlobDetector_create(p)
    d.detect(np.where(binary != 0, 255, 0).astype(np.uint8))
    return [np.asarray(c, np.int32).reshape(-1, 2) for c in d.getBlobContours()]


# Inputs on which findTRUContours with 4 threads differed from findContours (see check_tru).
THREADED_MISMATCHES = []


def check_tru(binary, contours):
    """findTRUContours (the detector's path) gives findContours' contours of nonzero area: asserted
    single-threaded, which is how every golden is made. With 4 threads it is compared too, but a
    difference is reported, not fatal: in one of 21 regenerations of this stage (6 of them under
    check.sh's sse3 setting, that one among them, with another regeneration running beside it)
    OpenCV's threaded blob detector returned a different list; the single-threaded goldens do
    not depend on it."""
    lengths, points = packed(contours)
    keep = doubled_areas(lengths, points) != 0
    nonzero = (lengths[keep], points[np.repeat(keep, lengths)])
    for threads in (1, 4):
        cv2.setNumThreads(threads)
        tru = tru_contours(binary)
        same = all(np.array_equal(a, b) for a, b in zip(packed(tru), nonzero))
        if threads == 1:
            assert same, "findTRUContours differs from findContours (1 thread)"
        elif not same:
            key = lambda c: c.tobytes()  # noqa: E731
            kept = [c for c, k in zip(contours, keep) if k]
            THREADED_MISMATCHES.append(
                f"{binary.shape[1]}x{binary.shape[0]}: {len(tru)} vs {len(kept)} contours, "
                f"same set: {sorted(map(key, tru)) == sorted(map(key, kept))}")
    cv2.setNumThreads(1)
    return int(keep.sum())


def packed(contours):
    """The contours' lengths (int64) and all their points in one (N, 2) int32 array: one numpy
    comparison or serialisation for 10^5 contours instead of one per contour."""
    lengths = np.fromiter(map(len, contours), np.int64, len(contours))
    if not contours:
        return lengths, np.empty((0, 2), np.int32)
    return lengths, np.concatenate(contours).astype(np.int32, copy=False).reshape(-1, 2)


def doubled_areas(lengths, points):
    """Twice each closed contour's signed area, exact (int64 shoelace sums): zero exactly where
    OpenCV's moments give m00 == 0 (contourMoments, imgproc/src/moments.cpp, sums the same
    integer cross products in doubles, exact at these sizes), the contours SimpleBlobDetector
    drops."""
    if len(lengths) == 0:
        return np.zeros(0, np.int64)
    starts = np.concatenate(([0], np.cumsum(lengths)[:-1]))
    nxt = np.arange(1, len(points) + 1)
    nxt[starts + lengths - 1] = starts
    x, y = points[:, 0].astype(np.int64), points[:, 1].astype(np.int64)
    return np.add.reduceat(x * y[nxt] - x[nxt] * y, starts)


def serialise(contours):
    """Each contour as its length (u32), then its points (x, y as i32), little-endian."""
    lengths, points = packed(contours)
    if len(lengths) == 0:
        return b""
    out = np.empty(len(lengths) + points.size, "<i4")
    heads = np.arange(len(lengths)) + 2 * np.concatenate(([0], np.cumsum(lengths)[:-1]))
    body = np.ones(len(out), bool)
    body[heads] = False
    out[heads] = lengths
    out[body] = points.reshape(-1)
    return out.tobytes()


def points_text(c):
    """A contour as text: "x,y x,y ..." (compact and readable in the golden)."""
    return " ".join(f"{x},{y}" for x, y in c.tolist())


def block_hashes(contours, blocks):
    n = len(contours)
    if n == 0:
        return 0, []
    size = -(-n // blocks)
    return size, [sha256(serialise(contours[k : k + size]))[:16] for k in range(0, n, size)]


def approx_selection(contours):
    idx = [i for i, c in enumerate(contours) if len(c) >= APPROX_MIN_LEN]
    step = -(-len(idx) // APPROX_MAX) if idx else 1
    return idx[::step], step


def arc_lengths(contours, idx):
    v = np.array([cv2.arcLength(contours[i].reshape(-1, 1, 2), True) for i in idx], "<f8")
    return sha256(v.tobytes())


def approx_record(contours, idx, full):
    rec = {}
    for var in APPROX_VARIANTS:
        results = []
        for i in idx:
            c = contours[i]
            eps = var["rate"] * len(c) + var["abs"]
            a = cv2.approxPolyDP(c.reshape(-1, 1, 2), eps, var["closed"])
            results.append(np.ascontiguousarray(a.reshape(-1, 2), np.int32))
        r = {"sha256": sha256(serialise(results)), "vertices": sum(len(a) for a in results)}
        r["block_size"], r["block_sha256"] = block_hashes(results, APPROX_BLOCKS)
        if var["name"] == "rate_0.03_closed":
            quads = [a for a in results if len(a) == 4]
            convex = [bool(cv2.isContourConvex(a.reshape(-1, 1, 2))) for a in quads]
            r["quads"] = len(quads)
            r["convex_quads"] = sum(convex)
            r["convex_sha256"] = sha256(bytes(int(c) for c in convex))
        if full:
            r["results"] = [points_text(a) for a in results]
        rec[var["name"]] = r
    return rec


def input_record(rec, binary):
    binary = np.ascontiguousarray(binary, np.uint8)
    h, w = binary.shape
    contours = find_contours(binary)
    points = sum(len(c) for c in contours)
    data = serialise(contours)
    out = dict(rec)
    out.update(
        {
            "width": int(w),
            "height": int(h),
            "image_sha256": sha256(binary),
            "count": len(contours),
            "points": int(points),
            "sha256": sha256(data),
            "tru_nonzero_area_checked": check_tru(binary, contours),
        }
    )
    out["block_size"], out["block_sha256"] = block_hashes(contours, BLOCKS)
    full = points <= FULL_POINTS
    if full:
        out["contours"] = [points_text(c) for c in contours]
    idx, step = approx_selection(contours)
    out["approx"] = {
        "min_len": APPROX_MIN_LEN,
        "step": step,
        "selected": len(idx),
        "arc_length_sha256": arc_lengths(contours, idx),
        "variants": approx_record(contours, idx, len(idx) <= 12),
    }
    return out


# ----------------------------------------------------------------------------------------------
# pointPolygonTest and isContourConvex on generated polygons (inputs stored in the golden).

PPT_SEED = 0x9E11_5EED_0000_0000
PPT_CASES = 1500
CONVEX_SEED = 0xC0_4E4E_0000_0000
CONVEX_CASES = 1000


def f32s(vals):
    return [float(np.float32(v)) for v in vals]


def point_polygon_cases():
    cases = []
    for i in range(PPT_CASES):
        r = [int(v) for v in splitmix64(PPT_SEED + i, 16)]
        scale = (1.0 / 32.0) if r[0] % 2 == 0 else 0.5  # fine grid or detector-sized grid
        coord = lambda v: np.float32(((v % 8192) - 2048) * scale)
        quad = [np.float32(coord(r[1 + k])) for k in range(8)]
        kind = r[9] % 4
        if kind == 0:  # anywhere
            pt = (coord(r[10]), coord(r[11]))
        elif kind == 1:  # a vertex
            k = r[10] % 4
            pt = (quad[2 * k], quad[2 * k + 1])
        elif kind == 2:  # on an edge: v0 + (v1 - v0) * t, t = j/8, exact on this grid
            k = r[10] % 4
            x0, y0 = quad[2 * k], quad[2 * k + 1]
            x1, y1 = quad[(2 * k + 2) % 8], quad[(2 * k + 3) % 8]
            t = np.float32((r[11] % 9) / 8.0)
            pt = (np.float32(x0 + (x1 - x0) * t), np.float32(y0 + (y1 - y0) * t))
        else:  # near the quad's centre, slightly jittered
            cx = np.float32((quad[0] + quad[2] + quad[4] + quad[6]) * np.float32(0.25))
            cy = np.float32((quad[1] + quad[3] + quad[5] + quad[7]) * np.float32(0.25))
            pt = (np.float32(cx + np.float32((r[10] % 64) - 32) * np.float32(scale)),
                  np.float32(cy + np.float32((r[11] % 64) - 32) * np.float32(scale)))
        contour = np.array(quad, np.float32).reshape(4, 1, 2)
        p2 = (float(pt[0]), float(pt[1]))
        cases.append(
            {
                "quad": f32s(quad),
                "pt": f32s(p2),
                "inside": cv2.pointPolygonTest(contour, p2, False),
                "dist": cv2.pointPolygonTest(contour, p2, True),
            }
        )
    return cases


def convex_cases():
    cases = []
    for i in range(CONVEX_CASES):
        r = [int(v) for v in splitmix64(CONVEX_SEED + i, 20)]
        n = 3 + r[0] % 6
        span = 4 if r[1] % 3 == 0 else 2000
        if r[2] % 2 == 0:
            # points on a circle-ish convex polygon (rounded), sometimes reversed
            pts = []
            for k in range(n):
                a = 2 * np.pi * k / n
                pts.append([int(round(span * np.cos(a))), int(round(span * np.sin(a)))])
            if r[3] % 2:
                pts.reverse()
        else:
            pts = [[int(r[4 + 2 * k] % (2 * span + 1)) - span,
                    int(r[5 + 2 * k] % (2 * span + 1)) - span] for k in range(n)]
        c = np.array(pts, np.int32).reshape(-1, 1, 2)
        cases.append({"polygon": pts, "convex": bool(cv2.isContourConvex(c))})
    return cases


def export():
    cv2.setNumThreads(1)
    inputs = []
    for source in INPUT_SOURCES:
        for rec, binary in source():
            inputs.append(input_record(rec, binary))
    for m in THREADED_MISMATCHES:
        print(f"oracle: WARNING: findTRUContours with 4 threads differed from findContours on {m}",
              file=sys.stderr)
    write_json(
        os.path.join(GOLDEN, "contours.json"),
        {
            "opencv": cv2.__version__,
            "serialisation": "per contour: u32 LE count, then i32 LE x, y per point",
            "full_points": FULL_POINTS,
            "approx_variants": APPROX_VARIANTS,
            "gray_fixups": gray_fixups(),
            "inputs": inputs,
        },
    )
    write_json(
        os.path.join(GOLDEN, "polygon.json"),
        {
            "opencv": cv2.__version__,
            "point_polygon_test": point_polygon_cases(),
            "is_contour_convex": convex_cases(),
        },
    )
