"""Rig (board) pose goldens (issue 13): `Board.matchImagePoints` + `solvePnP(SOLVEPNP_ITERATIVE)`
on every detected marker of a rig, as an OpenCV user computes a structure's pose.

Outputs
- tests/fixtures/images/rig/*.png          rendered rigs (grid boards and boxes with a marker per face)
- tests/fixtures/golden/rig/rig_poses.json  per case: the camera, the rig (in seamark's rig-file
  form), the detections given to matchImagePoints (ids and float32 corners, in OpenCV's order), the
  matched ids, and OpenCV's pose (rvec, tvec, rotation matrix, RMS reprojection error).

Case sets
- `render/grid_NN`: `cv2.aruco.GridBoard` boards rendered at random poses (markers from
  `generateImageMarker`, one homography per board), detected by `ArucoDetector` with default
  parameters (integer corners: exact on every CPU), so seamark's test can run its own detector
  on the PNG first.
- `render/box_NN`: a non-planar rig — markers on two or three faces of a box — rendered face by
  face (each face its own homography, composited by mask) and detected the same way.
- `real/NAME`: the real ChArUco photographs of opencv_contrib among the fixtures, with the board's
  marker layout (`CharucoBoard((5, 7), 0.04, 0.02)`; it fits these photos to about 1.5 px) as an
  explicit planar rig, and OpenCV's detections from golden/detect; `real/NAME/folded`: the same
  detections with that layout folded by 12 degrees (a non-planar rig: the DLT branch on real
  corners).
- `points/NN`: rigs projected with `cv2.projectPoints` (random cameras with 0/5/8 distortion
  coefficients, pixel noise), planar custom rigs, grids and non-planar rigs, detections in random
  order with markers missing, markers not in the rig and a repeated detection.
"""

import json
import math
import os

import cv2
import numpy as np

from .common import FIXTURES, GOLDEN, write_bytes, write_json
from .pose import camera_matrix, dist_coeffs, floats, mat3, random_camera, rot

RIG = os.path.join(GOLDEN, "rig")
IMAGES = os.path.join(FIXTURES, "images", "rig")

DICTS = ["DICT_4X4_50", "DICT_5X5_100", "DICT_6X6_250", "DICT_ARUCO_ORIGINAL"]


def dictionary(name):
    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))


def solve(obj, img, cam):
    n, rvecs, tvecs, err = cv2.solvePnPGeneric(
        obj, img, camera_matrix(cam), dist_coeffs(cam), flags=cv2.SOLVEPNP_ITERATIVE,
        reprojectionError=np.zeros((1, 1)))
    rv = np.asarray(rvecs[0], dtype=np.float64).ravel()
    return {
        "rvec": floats(rv),
        "tvec": floats(tvecs[0]),
        "rotation": mat3(cv2.Rodrigues(rv)[0]),
        "reprojection_error": float(np.asarray(err).ravel()[0]),
    }


def board_case(name, cam, board, rig_spec, dict_name, ids, corners):
    """The golden record: matchImagePoints on (ids, corners) in the given order, then solvePnP."""
    ids = np.asarray(ids, dtype=np.int32).reshape(-1, 1)
    corners = [np.asarray(c, dtype=np.float32).reshape(1, 4, 2) for c in corners]
    rec = {
        "name": name,
        "camera": cam,
        "dictionary": dict_name,
        "rig": rig_spec,
        "detections": [{"id": int(i), "corners": [[float(v) for v in p] for p in c.reshape(4, 2)]}
                       for i, c in zip(ids.ravel(), corners)],
    }
    obj, img = board.matchImagePoints(corners, ids)
    rig_ids = set(int(i) for i in np.asarray(board.getIds()).ravel())
    rec["matched"] = [int(i) for i in ids.ravel() if int(i) in rig_ids]
    rec["opencv"] = solve(obj, img, cam) if len(rec["matched"]) else None
    return rec


def explicit_spec(board):
    return {"markers": [{"id": int(i), "corners": [floats(p) for p in np.asarray(c).reshape(4, 3)]}
                        for i, c in zip(np.asarray(board.getIds()).ravel(), board.getObjPoints())]}


def detect(image, dict_name):
    det = cv2.aruco.ArucoDetector(dictionary(dict_name), cv2.aruco.DetectorParameters())
    corners, ids, _ = det.detectMarkers(image)
    if ids is None:
        return [], []
    return [int(i) for i in ids.ravel()], [np.asarray(c, np.float32).reshape(4, 2) for c in corners]


def looking_at(rng, centre, distance, max_tilt):
    """A pose whose optical axis meets `centre` (object frame) from `distance`, the object tilted
    by up to `max_tilt` from face-on; object y down, z into the object, as a board is drawn."""
    tilt = float(rng.uniform(0.0, max_tilt))
    phi = float(rng.uniform(-math.pi, math.pi))
    gamma = float(rng.uniform(-0.6, 0.6))
    r = rot([math.cos(phi) * tilt, math.sin(phi) * tilt, 0.0]) @ rot([0.0, 0.0, gamma])
    offset = np.array([float(rng.uniform(-0.08, 0.08)), float(rng.uniform(-0.06, 0.06)), 1.0]) * distance
    t = offset - r @ np.asarray(centre, dtype=np.float64)
    return r, t


def render_face(canvas, cam, r, t, origin, u_axis, v_axis, px_per_m, size, margin):
    """Warps `canvas` (a face drawn at px_per_m with `margin` pixels around the face's (0,0)) onto
    the image: canvas pixel (a, b) is the face point origin + u·(a − margin + 0.5)/P + v·(…)."""
    k = camera_matrix(cam)
    o, u, v = (np.asarray(x, dtype=np.float64) for x in (origin, u_axis, v_axis))
    # face (s, t, 1) -> camera: [R u, R v, R o + t]
    m = np.column_stack([r @ u, r @ v, r @ o + t])
    a = np.array([[1.0 / px_per_m, 0.0, (0.5 - margin) / px_per_m],
                  [0.0, 1.0 / px_per_m, (0.5 - margin) / px_per_m],
                  [0.0, 0.0, 1.0]])
    # pixel-centre convention: image pixel (x, y) is the projection minus 0.5 shift-free
    h = k @ m @ a
    warped = cv2.warpPerspective(canvas, h, size, flags=cv2.INTER_LINEAR, borderValue=0)
    mask = cv2.warpPerspective(np.full(canvas.shape, 255, np.uint8), h, size, flags=cv2.INTER_NEAREST,
                               borderValue=0)
    return warped, mask


def face_canvas(dict_name, ids_xy, length, separation, px_per_m, margin, shade=255):
    """A face with a grid of markers: ids_xy[y][x]; white background `shade`."""
    d = dictionary(dict_name)
    side = int(round(length * px_per_m))
    pitch = (length + separation) * px_per_m
    ny, nx = len(ids_xy), len(ids_xy[0])
    w = int(round((nx * length + (nx - 1) * separation) * px_per_m)) + 2 * margin
    hgt = int(round((ny * length + (ny - 1) * separation) * px_per_m)) + 2 * margin
    canvas = np.full((hgt, w), shade, np.uint8)
    for y in range(ny):
        for x in range(nx):
            img = cv2.aruco.generateImageMarker(d, ids_xy[y][x], side, borderBits=1)
            r0, c0 = margin + int(round(y * pitch)), margin + int(round(x * pitch))
            canvas[r0:r0 + side, c0:c0 + side] = img
    return canvas


def render_cases(rng):
    cases = []
    size = (640, 480)
    for i in range(10):
        dict_name = DICTS[i % len(DICTS)]
        nx, ny = int(rng.integers(2, 6)), int(rng.integers(2, 5))
        length = float(rng.choice([0.03, 0.04, 0.05]))
        separation = float(round(length * float(rng.uniform(0.2, 0.5)), 4))
        first_id = int(rng.integers(0, 50 - nx * ny + 1))
        cam = {"width": size[0], "height": size[1], "fx": float(rng.uniform(550, 800)), "fy": 0.0,
               "cx": float(rng.uniform(310, 330)), "cy": float(rng.uniform(230, 250)), "dist": []}
        cam["fy"] = cam["fx"] * float(rng.uniform(0.99, 1.01))
        ids = list(range(first_id, first_id + nx * ny))
        board = cv2.aruco.GridBoard((nx, ny), length, separation, dictionary(dict_name), np.array(ids))
        bw, bh = nx * length + (nx - 1) * separation, ny * length + (ny - 1) * separation
        px = 2000.0
        canvas = face_canvas(dict_name, [ids[y * nx:(y + 1) * nx] for y in range(ny)], length, separation,
                             px, margin=int(0.6 * length * px))
        distance = float(max(bw, bh) * cam["fx"] / float(rng.uniform(250, 420)))
        for _ in range(200):
            r, t = looking_at(rng, [bw / 2, bh / 2, 0.0], distance, 0.9)
            img = np.full((size[1], size[0]), int(rng.integers(60, 140)), np.uint8)
            warped, mask = render_face(canvas, cam, r, t, [0, 0, 0], [1, 0, 0], [0, 1, 0], px, size,
                                       int(0.6 * length * px))
            img[mask > 0] = warped[mask > 0]
            img = cv2.GaussianBlur(img, (3, 3), 0.8)
            found_ids, corners = detect(img, dict_name)
            if len(found_ids) >= 2:
                break
        name = f"grid_{i:02d}"
        write_bytes(os.path.join(IMAGES, f"{name}.png"), cv2.imencode(".png", img)[1].tobytes())
        spec = {"grid": {"markers_x": nx, "markers_y": ny, "marker_length": length, "separation": separation,
                         "first_id": first_id}}
        rec = board_case(f"render/{name}", cam, board, spec, dict_name, found_ids, corners)
        rec["image"] = f"images/rig/{name}.png"
        rec["truth"] = {"rvec": floats(cv2.Rodrigues(r)[0]), "tvec": floats(t)}
        cases.append(rec)
    for i in range(6):
        dict_name = DICTS[i % len(DICTS)]
        length = 0.06
        per_face = 1 if i % 2 == 0 else 2
        sep = 0.01
        inner = per_face * length + (per_face - 1) * sep
        e = inner + 0.04  # box edge
        off = (e - inner) / 2
        # faces: front (z = 0, facing -z), right (x = e, facing +x), top (y = 0, facing -y)
        faces = [
            ([off, off, 0.0], [1, 0, 0], [0, 1, 0]),
            ([e, off, off], [0, 0, 1], [0, 1, 0]),
            ([off, 0.0, e - off], [1, 0, 0], [0, 0, -1]),
        ][: 2 + i % 2]
        cam = {"width": size[0], "height": size[1], "fx": 700.0, "fy": 700.0, "cx": 319.5, "cy": 239.5,
               "dist": []}
        base = int(rng.integers(0, 50 - per_face * per_face * len(faces) + 1))
        obj_points, ids = [], []
        canvases = []
        px = 2500.0
        margin = int(off * px)
        for f, (o, u, v) in enumerate(faces):
            face_ids = [[base + f * per_face * per_face + y * per_face + x for x in range(per_face)]
                        for y in range(per_face)]
            canvases.append(face_canvas(dict_name, face_ids, length, sep, px, margin, shade=230 - 25 * f))
            for y in range(per_face):
                for x in range(per_face):
                    p0 = np.asarray(o, float) + np.asarray(u, float) * x * (length + sep) + np.asarray(v, float) * y * (length + sep)
                    c = [p0, p0 + np.asarray(u, float) * length, p0 + (np.asarray(u, float) + np.asarray(v, float)) * length,
                         p0 + np.asarray(v, float) * length]
                    obj_points.append(np.asarray(c, np.float32))
                    ids.append(face_ids[y][x])
        board = cv2.aruco.Board(obj_points, dictionary(dict_name), np.array(ids))
        for _ in range(500):
            # look at the box's corner edge from the front-right (and from above for 3 faces)
            yaw = float(rng.uniform(0.4, 0.9))
            pitch = -float(rng.uniform(0.25, 0.6)) if len(faces) == 3 else float(rng.uniform(-0.2, 0.2))
            r = rot([pitch, 0, 0]) @ rot([0, yaw, 0])
            centre = np.array([e * 0.7, e / 2, e / 2])
            t = np.array([float(rng.uniform(-0.02, 0.02)), float(rng.uniform(-0.02, 0.02)), float(rng.uniform(0.35, 0.5))]) - r @ centre
            img = np.full((size[1], size[0]), int(rng.integers(30, 90)), np.uint8)
            # draw faces back to front: only faces turned towards the camera are visible
            for (o, u, v), canvas in zip(faces, canvases):
                normal = np.cross(np.asarray(u, float), np.asarray(v, float))
                centre_f = np.asarray(o, float) + (np.asarray(u, float) + np.asarray(v, float)) * inner / 2
                if np.dot(r @ normal, r @ centre_f + t) <= 0:
                    continue
                warped, mask = render_face(canvas, cam, r, t, o, u, v, px, size, margin)
                img[mask > 0] = warped[mask > 0]
            img = cv2.GaussianBlur(img, (3, 3), 0.8)
            found_ids, corners = detect(img, dict_name)
            faces_seen = {(i_ - base) // (per_face * per_face) for i_ in found_ids if i_ in ids}
            if len(faces_seen) >= 2:
                break
        name = f"box_{i:02d}"
        write_bytes(os.path.join(IMAGES, f"{name}.png"), cv2.imencode(".png", img)[1].tobytes())
        rec = board_case(f"render/{name}", cam, board, explicit_spec(board), dict_name, found_ids, corners)
        rec["image"] = f"images/rig/{name}.png"
        rec["truth"] = {"rvec": floats(cv2.Rodrigues(r)[0]), "tvec": floats(t)}
        cases.append(rec)
    return cases


def real_cases():
    """The ChArUco photographs of opencv_contrib among the fixtures, as a planar rig."""
    with open(os.path.join(FIXTURES, "manifest.json")) as f:
        names = [e["name"] for e in json.load(f)["fixtures"]]
    dict_name = "DICT_6X6_250"
    charuco = cv2.aruco.CharucoBoard((5, 7), 0.04, 0.02, dictionary(dict_name))
    board = cv2.aruco.Board(charuco.getObjPoints(), dictionary(dict_name), charuco.getIds())
    fold = rot([0.0, math.radians(12.0), 0.0])
    hinge = np.array([0.1, 0.0, 0.0])
    folded_points = []
    for c in charuco.getObjPoints():
        c = np.asarray(c, np.float64).reshape(4, 3)
        if c[:, 0].min() >= hinge[0]:
            c = (fold @ (c - hinge).T).T + hinge
        folded_points.append(c.astype(np.float32))
    folded = cv2.aruco.Board(folded_points, dictionary(dict_name), charuco.getIds())
    cases = []
    for name in names:
        if not (name.startswith("real_opencv_contrib_img_") or name == "real_opencv_contrib_chocclusion_original"):
            continue
        with open(os.path.join(GOLDEN, "detect", f"{name}.json")) as f:
            det = json.load(f)
        w, h = det["width"], det["height"]
        cam = {"width": w, "height": h, "fx": 1.1 * max(w, h), "fy": 1.1 * max(w, h),
               "cx": (w - 1) / 2.0, "cy": (h - 1) / 2.0, "dist": [-0.05, 0.01, 0.0, 0.0, 0.0]}
        s = det["sets"]["default"]
        rec = board_case(f"real/{name}", cam, board, explicit_spec(board), dict_name, s["ids"], s["corners"])
        rec["image"] = f"images/{name}"
        cases.append(rec)
        # The same real detections with a non-planar rig: the board folded by 12 degrees about
        # the line x = 0.1 m (markers right of it tilted out of the plane), so SOLVEPNP_ITERATIVE
        # takes its DLT branch on real corners.
        rec = board_case(f"real/{name}/folded", cam, folded, explicit_spec(folded), dict_name, s["ids"],
                         s["corners"])
        rec["image"] = f"images/{name}"
        cases.append(rec)
    return cases


def point_cases(rng):
    cases = []
    for i in range(30):
        cam = random_camera(rng, [0, 5, 8][i % 3])
        dict_name = "DICT_4X4_50"
        kind = ["grid", "planar", "nonplanar"][i % 3]
        if kind == "grid":
            nx, ny = int(rng.integers(1, 6)), int(rng.integers(1, 6))
            length = float(rng.uniform(0.02, 0.2))
            sep = float(rng.uniform(0.0, 0.5)) * length
            first = int(rng.integers(0, 50 - nx * ny + 1))
            board = cv2.aruco.GridBoard((nx, ny), length, sep, dictionary(dict_name), np.arange(first, first + nx * ny))
            spec = {"grid": {"markers_x": nx, "markers_y": ny, "marker_length": length, "separation": sep,
                             "first_id": first}}
            size = max(nx, ny) * length * 1.4
        else:
            n = int(rng.integers(1, 7))
            ids = [int(x) for x in rng.choice(50, n, replace=False)]
            objs = []
            for _ in range(n):
                length = float(rng.uniform(0.05, 0.2))
                c = np.array([float(rng.uniform(-0.4, 0.4)), float(rng.uniform(-0.4, 0.4)), 0.0])
                if kind == "nonplanar":
                    c[2] = float(rng.uniform(-0.3, 0.3))
                    rv = rng.normal(0.0, 0.6, 3)
                else:
                    rv = np.array([0.0, 0.0, float(rng.uniform(-math.pi, math.pi))])
                sq = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], float) * length / 2
                objs.append(((rot(rv) @ sq.T).T + c).astype(np.float32))
            board = cv2.aruco.Board(objs, dictionary(dict_name), np.array(ids))
            spec = explicit_spec(board)
            size = 1.0
        all_obj = np.concatenate([np.asarray(o).reshape(-1, 3) for o in board.getObjPoints()]).astype(np.float64)
        centre = all_obj.mean(axis=0)
        for _ in range(1000):
            dist = size * cam["fx"] / float(rng.uniform(150, 0.8 * min(cam["width"], cam["height"])))
            r, t = looking_at(rng, centre, dist, 1.0)
            rvec = cv2.Rodrigues(r)[0].ravel()
            pts = (r @ all_obj.T).T + t
            if np.any(pts[:, 2] <= 0.2 * dist):
                continue
            img = cv2.projectPoints(all_obj, rvec, t, camera_matrix(cam), dist_coeffs(cam))[0].reshape(-1, 2)
            if np.all((img[:, 0] > 1) & (img[:, 0] < cam["width"] - 2) & (img[:, 1] > 1) & (img[:, 1] < cam["height"] - 2)):
                break
        noise = [0.0, 0.3, 1.0][(i // 3) % 3]
        img = img + rng.normal(0.0, noise, img.shape) if noise > 0 else img
        board_ids = [int(x) for x in np.asarray(board.getIds()).ravel()]
        per_marker = img.reshape(len(board_ids), 4, 2)
        # the detections: a random subset in random order (at least 2 markers of a non-planar rig,
        # whose DLT needs 6 points), a marker outside the rig, sometimes a repeated detection
        keep = max(2 if kind == "nonplanar" else 1, int(rng.integers(1, len(board_ids) + 1)))
        keep = min(keep, len(board_ids))
        order = [int(x) for x in rng.permutation(len(board_ids))[:keep]]
        det_ids = [board_ids[k] for k in order]
        det_corners = [per_marker[k] for k in order]
        foreign = [x for x in range(50) if x not in board_ids]
        if foreign:
            at = int(rng.integers(0, len(det_ids) + 1))
            det_ids.insert(at, foreign[int(rng.integers(len(foreign)))])
            det_corners.insert(at, rng.uniform(0, min(cam["width"], cam["height"]), (4, 2)))
        if i % 5 == 4 and kind != "nonplanar":
            det_ids.append(det_ids[0])
            det_corners.append(det_corners[0] + rng.normal(0.0, 0.5, (4, 2)))
        if kind == "nonplanar" and len({x for x in det_ids if x in board_ids}) < 2:
            continue
        rec = board_case(f"points/{i:02d}_{kind}", cam, board, spec, dict_name, det_ids,
                         [np.asarray(c, np.float32) for c in det_corners])
        rec["truth"] = {"rvec": floats(rvec), "tvec": floats(t), "noise_px": noise}
        cases.append(rec)
    return cases


def export():
    rng = np.random.default_rng(20261217)
    cases = render_cases(rng) + real_cases() + point_cases(rng)
    write_json(os.path.join(RIG, "rig_poses.json"), {"cases": cases})
