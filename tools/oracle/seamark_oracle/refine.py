"""Corner refinement and image scaling goldens (issue 4: corner refinement, Aruco3 scaling).

Writes
- golden/refine_subpix.json   cv2.cornerSubPix on fixture and random images
- golden/refine_contour.json  the ArUco contour line fit (_refineCandidateLines) on real candidates
- golden/refine_detect.json   ArucoDetector.detectMarkers end to end (NONE, SUBPIX, CONTOUR, Aruco3)
- golden/pyramid.json         cv2.resize(INTER_LINEAR), cv2.pyrDown, cv2.buildPyramid

Formats: tests/fixtures/README.md. All inputs are fixed (fixtures, random_images, SplitMix64).
"""

import json
import os

import cv2
import numpy as np

from . import random_images
from .common import FIXTURES, GOLDEN, ROOT, f32, sha256, splitmix64, write_json

F = np.float32
SMALL = 256  # full pixels in the golden only for tiny images (corpus size)
SEED_SUBPIX = 0x5EA3_0004_0000_0001
SEED_RESIZE = 0x5EA3_0004_0000_0002

DICTS = {n: getattr(cv2.aruco, n) for n in dir(cv2.aruco) if n.startswith("DICT_")}


# ------------------------------------------------------------------------------------------------
# Fixture gray images the Rust tests can rebuild without seamark's decoder.


def fixture_grays():
    """(fixture, gray, loader) for every fixture whose OpenCV gray image the tests can rebuild.

    loader: "png" (OpenCV's gray stored in gray/*.png), "direct" (the file is 8- or 16-bit gray:
    the value, 16-bit reduced to its high byte), "bt601" (8/16-bit colour, alpha dropped:
    (R*4899 + G*9617 + B*1868 + 8192) >> 14). Fixtures where OpenCV's own conversion differs from
    that formula (IPP cvtColor) are left out.
    """
    manifest = json.load(open(os.path.join(FIXTURES, "manifest.json")))["fixtures"]
    gray = json.load(open(os.path.join(GOLDEN, "gray.json")))
    out = []
    for f in manifest:
        g = gray[f["name"]]
        if "png" in g:
            img = cv2.imread(os.path.join(ROOT, g["png"]), cv2.IMREAD_UNCHANGED)
            loader = "png"
        else:
            raw = cv2.imread(os.path.join(ROOT, f["file"]), cv2.IMREAD_UNCHANGED)
            if raw.dtype == np.uint16:
                raw = (raw >> 8).astype(np.uint8)
            if raw.ndim == 2:
                img, loader = raw, "direct"
            else:
                b, gr, r = (raw[:, :, i].astype(np.int64) for i in range(3))
                img = ((b * 1868 + gr * 9617 + r * 4899 + 8192) >> 14).astype(np.uint8)
                loader = "bt601"
        img = np.ascontiguousarray(img)
        if sha256(img) != g["sha256"]:
            continue
        out.append((f, img, loader))
    return out


# ------------------------------------------------------------------------------------------------
# cornerSubPix

CRIT_DETECTOR = (cv2.TERM_CRITERIA_MAX_ITER | cv2.TERM_CRITERIA_EPS, 30, 0.1)
CRIT_STRICT = (cv2.TERM_CRITERIA_MAX_ITER | cv2.TERM_CRITERIA_EPS, 100, 0.001)
CRIT_ITER = (cv2.TERM_CRITERIA_MAX_ITER, 10, 0.0)
CRIT_EPS = (cv2.TERM_CRITERIA_EPS, 0, 0.01)


def uniform(seed, count):
    """`count` floats in [0, 1) from SplitMix64 stream `seed` (53 high bits)."""
    return (splitmix64(seed, count) >> np.uint64(11)).astype(np.float64) / float(1 << 53)


def clamp_inside(p, w, h):
    x = min(max(float(F(p[0])), 0.0), float(np.nextafter(F(w), F(0))))
    y = min(max(float(F(p[1])), 0.0), float(np.nextafter(F(h), F(0))))
    return [float(F(x)), float(F(y))]


def average_module_size(c, marker_size, border_bits=1):
    """getAverageModuleSize in float32."""
    s = F(0)
    for i in range(4):
        d = c[i] - c[(i + 1) % 4]
        s = F(s + F(np.sqrt(F(F(d[0] * d[0]) + F(d[1] * d[1])))))
    return F(s / F(F(4) * F(marker_size + border_bits * 2)))


def aruco_window(c, marker_size, rel=F(0.3), max_win=5):
    m = average_module_size(np.asarray(c, np.float32), marker_size)
    return min(max(1, int(np.rint(F(rel * m)))), max_win)


def run_record(img, pts, win, zero, crit):
    return {"win": list(win), "zero_zone": list(zero), "criteria": [int(crit[0]), int(crit[1]), float(crit[2])],
            "refined": subpix(img, pts, win, zero, crit)}


def subpix(img, pts, win, zero, crit):
    c = np.array(pts, np.float32).reshape(-1, 1, 2)
    out = cv2.cornerSubPix(img, c, tuple(win), tuple(zero), crit)
    return [[f32(v) for v in p] for p in out.reshape(-1, 2)]


def detect(img, dict_name, method=None, **params):
    p = cv2.aruco.DetectorParameters()
    if method is not None:
        p.cornerRefinementMethod = method
    for k, v in params.items():
        setattr(p, k, v)
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(DICTS[dict_name]), p)
    corners, ids, rejected = det.detectMarkers(img)
    ids = [] if ids is None else [int(i) for i in ids.ravel()]
    corners = [np.asarray(c, np.float32).reshape(4, 2) for c in corners]
    return ids, corners, len(rejected)


def subpix_cases(grays):
    cases = []
    counter = 0
    for f, img, loader in grays:
        h, w = img.shape
        dict_name = f.get("dictionary")
        if min(w, h) < 2 * 7 + 5:
            continue
        truth = [np.asarray(m["corners"], np.float64) for m in f.get("markers", [])]
        detected = []
        marker_size = None
        if dict_name:
            marker_size = cv2.aruco.getPredefinedDictionary(DICTS[dict_name]).markerSize
            _, corners, _ = detect(img, dict_name)
            detected = corners
        base = [clamp_inside(p, w, h) for q in truth for p in q]
        base += [clamp_inside(p, w, h) for q in detected for p in q]
        if not base:
            continue
        counter += 1
        r = uniform(SEED_SUBPIX + counter, 2 * len(base))
        perturbed = [
            clamp_inside((p[0] + 3.0 * r[2 * i] - 1.5, p[1] + 3.0 * r[2 * i + 1] - 1.5), w, h)
            for i, p in enumerate(base)
        ]
        pts = base + perturbed
        groups = [((k, k), (-1, -1), CRIT_DETECTOR) for k in (1, 2, 3, 5, 7)]
        groups += [((5, 5), (-1, -1), CRIT_STRICT)]
        groups += [((3, 3), (-1, -1), CRIT_ITER), ((4, 4), (-1, -1), CRIT_EPS)]
        groups += [((5, 5), (1, 1), CRIT_DETECTOR), ((3, 6), (-1, -1), CRIT_DETECTOR)]
        groups += [((12, 12), (-1, -1), CRIT_DETECTOR)]
        runs = []
        for win, zero, crit in groups:
            if w < 2 * win[0] + 5 or h < 2 * win[1] + 5:
                continue
            runs.append(run_record(img, pts, win, zero, crit))
        cases.append({"image": f["name"], "initial": pts, "runs": runs})
        # The detector's own rule: per marker window from the average module size.
        for q in detected:
            pts4 = [clamp_inside(p, w, h) for p in q]
            win = aruco_window(q, marker_size)
            run = run_record(img, pts4, (win, win), (-1, -1), CRIT_DETECTOR)
            run["aruco_marker_size"] = marker_size
            cases.append({"image": f["name"], "initial": pts4, "runs": [run]})
    # Random images: corners anywhere, near borders included.
    for i in range(random_images.COUNT):
        img, kind = random_images.generate(i)
        h, w = img.shape
        if min(w, h) < 2 * 3 + 5 or i % 4:
            continue
        r = uniform(SEED_SUBPIX ^ 0xFFFF0000 ^ i, 32)
        pts = [[float(F(r[2 * k] * w)), float(F(r[2 * k + 1] * h))] for k in range(16)]
        pts = [clamp_inside(p, w, h) for p in pts]
        runs = [run_record(img, pts, (k, k), (-1, -1), CRIT_DETECTOR)
                for k in (1, 2, 3) if w >= 2 * k + 5 and h >= 2 * k + 5]
        cases.append({"image": f"random:{i}", "initial": pts, "runs": runs})
    return cases


# ------------------------------------------------------------------------------------------------
# Contour refinement (_refineCandidateLines), emulated with the same OpenCV calls.

DIRS = [(1, 0), (1, -1), (0, -1), (-1, -1), (-1, 0), (-1, 1), (0, 1), (1, 1)]


def chain_encode(pts):
    """Start point and 8-direction chain code ('0'..'7', see DIRS) of a closed 8-connected contour."""
    code = []
    for a, b in zip(pts[:-1], pts[1:]):
        code.append(str(DIRS.index((int(b[0] - a[0]), int(b[1] - a[1])))))
    return [int(pts[0][0]), int(pts[0][1])], "".join(code)


def interpolate_line(pts):
    """_interpolate2Dline: cv2.solve(DECOMP_NORMAL) on float32, as OpenCV does."""
    if len(pts) < 2:
        raise ValueError("side with fewer than 2 points")
    p = np.array(pts, np.float32)
    min_x, max_x = p[:, 0].min(), p[:, 0].max()
    min_y, max_y = p[:, 1].min(), p[:, 1].max()
    a = np.ones((len(p), 2), np.float32)
    if F(max_x - min_x) > F(max_y - min_y):
        a[:, 0] = p[:, 0]
        b = p[:, 1].reshape(-1, 1).copy()
        _, c = cv2.solve(a, b, flags=cv2.DECOMP_NORMAL)
        return F(c[0, 0]), F(-1), F(c[1, 0])
    a[:, 0] = p[:, 1]
    b = p[:, 0].reshape(-1, 1).copy()
    _, c = cv2.solve(a, b, flags=cv2.DECOMP_NORMAL)
    return F(-1), F(c[0, 0]), F(c[1, 0])


def cross_point(l1, l2):
    """_getCrossPoint: Matx22f(l1.x, l1.y, l2.x, l2.y).solve(Vec2f(-l1.z, -l2.z)), float32 ops."""
    a00, a01, a10, a11 = F(l1[0]), F(l1[1]), F(l2[0]), F(l2[1])
    b0, b1 = F(-l1[2]), F(-l2[2])
    det = F(F(a00 * a11) - F(a01 * a10))
    if det == 0:
        return F(0), F(0)
    d = F(F(1) / det)
    return F(F(F(b0 * a11) - F(b1 * a01)) * d), F(F(F(b1 * a00) - F(b0 * a10)) * d)


def refine_candidate_lines(contour, corners):
    """_refineCandidateLines. contour: (N, 2) int; corners: 4 float32 points. Raises on OpenCV's
    assertions."""
    groups = [[] for _ in range(5)]
    idx = [-1, 0, 0, 0]
    group = 4
    for i, q in enumerate(contour):
        p = (F(q[0]), F(q[1]))
        for j in range(4):
            if F(corners[j][0]) == p[0] and F(corners[j][1]) == p[1]:
                idx[j] = i
                group = j
        groups[group].append(p)
    if -1 in idx:
        raise ValueError("corner not on contour")
    if groups[4]:
        groups[group].extend(groups[4])
    inc = 1
    if idx[0] > idx[1] and idx[3] > idx[0]:
        inc = -1
    if idx[2] > idx[3] and idx[1] > idx[2]:
        inc = -1
    lines = [interpolate_line(groups[i]) for i in range(4)]
    out = []
    for i in range(4):
        other = (i + 1) % 4 if inc < 0 else (i + 3) % 4
        out.append(cross_point(lines[i], lines[other]))
    return out


def candidate_quads(img):
    """Quads as the detector finds them: adaptive threshold (MEAN_C, BINARY_INV, C = 7) at the
    detector's window sizes, findContours(RETR_LIST, CHAIN_APPROX_NONE), perimeter >= 3 % of the
    larger side, approxPolyDP(0.03 * len) convex quad, corners reordered clockwise."""
    h, w = img.shape
    quads = []
    for win in (3, 13, 23):
        th = cv2.adaptiveThreshold(img, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, win, 7)
        contours, _ = cv2.findContours(th, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
        for c in contours:
            n = len(c)
            if n < 0.03 * max(w, h) or n > 4.0 * max(w, h):
                continue
            approx = cv2.approxPolyDP(c, n * 0.03, True)
            if len(approx) != 4 or not cv2.isContourConvex(approx):
                continue
            q = approx.reshape(4, 2).astype(np.float32)
            d1 = q[1].astype(np.float64) - q[0]
            d2 = q[2].astype(np.float64) - q[0]
            if d1[0] * d2[1] - d1[1] * d2[0] < 0:
                q[[1, 3]] = q[[3, 1]]
            quads.append((c.reshape(-1, 2), q))
    return quads


def contour_record(contour, corners, origin):
    start, code = chain_encode(contour)
    rec = {"start": start, "chain": code, "corners": [[f32(v) for v in p] for p in corners],
           "origin": origin}
    try:
        rec["refined"] = [[f32(v) for v in p] for p in refine_candidate_lines(contour, corners)]
    except (ValueError, cv2.error) as e:
        rec["error"] = str(e).splitlines()[0][:80]
    return rec


def contour_cases(grays):
    fixtures = []
    cross = {"markers": 0, "matched": 0, "emulation_equal": 0}
    for f, img, loader in grays:
        h, w = img.shape
        if min(w, h) < 16:
            continue
        quads = candidate_quads(img)
        records = []
        # Spread of the candidate quads, by contour length (largest sides for the OpenBLAS path).
        order = sorted(range(len(quads)), key=lambda i: -len(quads[i][0]))
        pick = order if len(order) <= 40 else [order[int(k * (len(order) - 1) / 39)] for k in range(40)]
        for i in sorted(set(pick)):
            records.append(contour_record(quads[i][0], quads[i][1], "candidate"))
        # The detector's own inputs: markers found with NONE, matched to a candidate contour.
        dict_name = f.get("dictionary")
        if dict_name:
            ids, none_corners, _ = detect(img, dict_name)
            cids, contour_corners, _ = detect(img, dict_name, cv2.aruco.CORNER_REFINE_CONTOUR)
            for mid, nc in zip(ids, none_corners):
                cross["markers"] += 1
                want = [c for i2, c in zip(cids, contour_corners) if i2 == mid]
                found = None
                for contour, q in quads:
                    qs = {tuple(p) for p in q.tolist()}
                    if qs != {tuple(p) for p in nc.tolist()}:
                        continue
                    for rot in range(4):
                        rq = np.roll(q, -rot, axis=0)
                        if np.array_equal(rq, nc):
                            found = (contour, rq)
                    if found:
                        break
                if not found:
                    continue
                cross["matched"] += 1
                rec = contour_record(found[0], found[1], f"marker:{mid}")
                if "refined" in rec and any(
                        np.array_equal(np.array(rec["refined"], np.float32), wc) for wc in want):
                    cross["emulation_equal"] += 1
                records.append(rec)
        fixtures.append({"image": f["name"], "cases": records})
    return fixtures, cross


# ------------------------------------------------------------------------------------------------
# End to end detectMarkers


def corners_json(corners):
    return [[[f32(v) for v in p] for p in c] for c in corners]


def aruco3_chain(img, dict_name, ids, corners, ratio=0.02):
    """The Aruco3 SUBPIX chain, reconstructed: the detector's unrefined corners on the downscaled
    segmentation image (found here by detectMarkers(NONE) on cv2.resize of the image), and the
    final corners (findCornerInPyrImage: scale to the closest pyramid level, then double and
    cornerSubPix level by level). Each marker is kept only if that reconstruction gives exactly
    OpenCV's Aruco3 output (``reproduced`` counts them)."""
    h, w = img.shape
    fxfy = F(F(32) / F(F(32) + F(F(max(w, h)) * F(ratio))))
    if fxfy == 1:
        return None
    sw, sh = int(np.rint(F(fxfy * F(w)))), int(np.rint(F(fxfy * F(h))))
    small = cv2.resize(img, (sw, sh), interpolation=cv2.INTER_LINEAR)
    area = F(h * w)
    num_levels = int(F(np.log2(F(area / F(32 * 32)))) / F(2))
    closest = int(np.rint(F(np.log2(F(area / F(F(area * fxfy) * fxfy)))) / F(2)))
    pyr = [img]
    for _ in range(num_levels):
        pyr.append(cv2.pyrDown(pyr[-1]))
    ids0, c0, _ = detect(small, dict_name)
    markers = []
    for mid, want in zip(ids, corners):
        for q in (q for i, q in zip(ids0, c0) if i == mid):
            p = q.reshape(-1, 1, 2).astype(np.float32).copy()
            scale = F(F(pyr[closest].shape[1]) / F(sw))
            if scale != 1:
                p = (p * scale).astype(np.float32)
            for idx in range(closest - 1, -1, -1):
                p = (p * F(2)).astype(np.float32)
                win = 5 if max(pyr[idx].shape) > 1080 else 3
                p = cv2.cornerSubPix(pyr[idx], p, (win, win), (-1, -1), CRIT_DETECTOR)
            if np.array_equal(p.reshape(4, 2), want):
                markers.append({"id": mid, "segmentation_corners": corners_json([q])[0],
                                "corners": corners_json([want])[0]})
                break
    return {"ratio": ratio, "fxfy": f32(fxfy), "segmentation_size": [sw, sh],
            "segmentation_sha256": sha256(small), "num_levels": num_levels, "closest_level": closest,
            "markers_in_output": len(ids), "reproduced": len(markers), "markers": markers}


def detect_cases(grays):
    out = []
    for f, img, loader in grays:
        dict_name = f.get("dictionary")
        if not dict_name:
            continue
        rec = {"image": f["name"], "dictionary": dict_name}
        for name, method in (("none", cv2.aruco.CORNER_REFINE_NONE),
                             ("subpix", cv2.aruco.CORNER_REFINE_SUBPIX),
                             ("contour", cv2.aruco.CORNER_REFINE_CONTOUR)):
            ids, corners, nrej = detect(img, dict_name, method)
            rec[name] = {"ids": ids, "corners": corners_json(corners), "rejected": nrej}
        ids, corners, nrej = detect(img, dict_name, None, useAruco3Detection=True,
                                    minMarkerLengthRatioOriginalImg=0.02)
        rec["aruco3_0.02"] = {"ids": ids, "corners": corners_json(corners), "rejected": nrej}
        chain = aruco3_chain(img, dict_name, ids, corners)
        if chain:
            rec["aruco3_chain"] = chain
        out.append(rec)
    return out


# ------------------------------------------------------------------------------------------------
# resize / pyrDown / buildPyramid


def aruco3_targets(w, h):
    out = []
    for r in (0.01, 0.02, 0.05):
        fxfy = F(F(32) / F(F(32) + F(F(max(w, h)) * F(r))))
        tw, th = int(np.rint(F(fxfy * F(w)))), int(np.rint(F(fxfy * F(h))))
        out.append((f"aruco3_{r}", tw, th))
    return out


def image_record(img):
    h, w = img.shape
    rec = {"width": int(w), "height": int(h), "sha256": sha256(img)}
    if img.size <= SMALL:
        rec["pixels"] = img.tobytes().hex()
    return rec


def scale_cases(name, img, seed):
    h, w = img.shape
    targets = aruco3_targets(w, h)
    targets += [("half", max(1, w // 2), max(1, h // 2)), ("double", 2 * w, 2 * h),
                ("x1.5", (3 * w + 1) // 2, (3 * h + 1) // 2), ("x0.3", max(1, (3 * w) // 10), max(1, (3 * h) // 10))]
    r = splitmix64(seed, 2)
    targets.append(("random", 1 + int(r[0] % np.uint64(2 * w + 8)), 1 + int(r[1] % np.uint64(2 * h + 8))))
    resize = []
    for label, tw, th in targets:
        if tw < 1 or th < 1 or w * h * 0 + tw * th > 8_000_000:
            continue
        out = cv2.resize(img, (tw, th), interpolation=cv2.INTER_LINEAR)
        resize.append({"label": label, "target": [tw, th], "result": image_record(out)})
    # cv::buildPyramid is not bound in Python; in OpenCV 4.14 it is repeated pyrDown (its IPP
    # path is disabled: IPP_DISABLE_PYRAMIDS_BUILD), which is what is recorded here.
    pyr = [img]
    for _ in range(4):
        pyr.append(cv2.pyrDown(pyr[-1]))
    return {"image": name, "width": int(w), "height": int(h), "resize": resize,
            "pyr_down": image_record(cv2.pyrDown(img)),
            "pyramid": [image_record(p) for p in pyr[1:]]}


def pyramid_cases(grays):
    cases = []
    for f, img, loader in grays:
        cases.append(scale_cases(f["name"], img, SEED_RESIZE ^ len(cases)))
    for i in range(random_images.COUNT):
        img, _ = random_images.generate(i)
        cases.append(scale_cases(f"random:{i}", img, SEED_RESIZE + i))
    return cases


def build_info():
    """What decides the non-portable arithmetic: IPP's CPU path (cornerSubPix sampling) and
    OpenBLAS's kernel (cv::gemm from 100 rows on, in the contour line fit)."""
    import ctypes
    import glob

    info = {"opencv": cv2.__version__, "ipp": cv2.ipp.getIppVersion()}
    libs = glob.glob(os.path.join(os.path.dirname(cv2.__file__), "..", "opencv_*.libs", "libopenblas*"))
    if libs:
        lib = ctypes.CDLL(libs[0])
        lib.openblas_get_corename.restype = ctypes.c_char_p
        lib.openblas_get_config.restype = ctypes.c_char_p
        info["openblas"] = lib.openblas_get_config().decode()
        info["openblas_core"] = lib.openblas_get_corename().decode()
    return info


def export():
    cv2.setNumThreads(1)
    # check.sh's `noipp` setting regenerates without IPP, into a copy, to measure what IPP changes.
    assert cv2.ipp.useIPP() or os.environ.get("SEAMARK_ORACLE_SETTING") == "noipp", \
        "the goldens are for OpenCV with IPP enabled (the default)"
    grays = fixture_grays()
    loaders = {f["name"]: {"loader": loader, "sha256": sha256(img)} for f, img, loader in grays}
    write_json(os.path.join(GOLDEN, "refine_subpix.json"),
               {"build": build_info(), "fixtures": loaders, "cases": subpix_cases(grays)})
    fixtures, cross = contour_cases(grays)
    write_json(os.path.join(GOLDEN, "refine_contour.json"),
               {"build": build_info(), "fixtures": loaders, "crosscheck": cross, "images": fixtures})
    write_json(os.path.join(GOLDEN, "refine_detect.json"),
               {"fixtures": loaders, "detections": detect_cases(grays)})
    write_json(os.path.join(GOLDEN, "pyramid.json"), {"fixtures": loaders, "cases": pyramid_cases(grays)})
