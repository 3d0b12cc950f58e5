"""Camera pose goldens (issue 5): solvePnPGeneric IPPE_SQUARE / IPPE / ITERATIVE, projectPoints,
undistortPoints, Rodrigues, and camera files written by cv2.FileStorage.

Outputs
- tests/fixtures/golden/pose/*.json            (OpenCV's results on seeded random cases)
- tests/fixtures/cameras/opencv/*.{yml,json}   (camera files written by cv2.FileStorage itself)
  with tests/fixtures/golden/pose/camera_files.json listing what each file holds.

Conventions: object points are given to OpenCV as float64 (CV_64FC3), image corners as float32
(CV_32FC2, the type of the ArUco detector's corners) and stored as the exact doubles of those
floats; reprojection errors are requested as float64 (a float64 `reprojectionError` array), which
is the value OpenCV computes before it would round it for float32 inputs.

`pose_case(camera, marker_length, corners)` is the per-marker function: give it any camera and
float32 corners (e.g. real detections) and it returns the golden record for them.
"""

import math
import os

import cv2
import numpy as np

from .common import FIXTURES, GOLDEN, write_json

POSE = os.path.join(GOLDEN, "pose")
CAMERAS = os.path.join(FIXTURES, "cameras", "opencv")

IMAGE_SIZES = [(640, 480), (1280, 720), (1920, 1080), (4000, 3000)]


# ---------------------------------------------------------------------------------------------
# helpers


def floats(a):
    return [float(v) for v in np.asarray(a, dtype=np.float64).ravel()]


def mat3(a):
    a = np.asarray(a, dtype=np.float64).reshape(3, 3)
    return [[float(v) for v in row] for row in a]


def camera_matrix(cam):
    return np.array(
        [[cam["fx"], 0.0, cam["cx"]], [0.0, cam["fy"], cam["cy"]], [0.0, 0.0, 1.0]], dtype=np.float64
    )


def dist_coeffs(cam):
    return np.array(cam["dist"], dtype=np.float64) if cam["dist"] else None


def square_points(length):
    h = length / 2.0
    return np.array([[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]], dtype=np.float64)


def random_camera(rng, ndist):
    w, h = IMAGE_SIZES[int(rng.integers(len(IMAGE_SIZES)))]
    f = float(rng.uniform(0.5, 1.6)) * w
    cam = {
        "width": w,
        "height": h,
        "fx": f,
        "fy": f * float(rng.uniform(0.98, 1.02)),
        "cx": w / 2 + float(rng.uniform(-0.03, 0.03)) * w,
        "cy": h / 2 + float(rng.uniform(-0.03, 0.03)) * h,
        "dist": [],
    }
    if ndist:
        k = [
            float(rng.uniform(-0.3, 0.3)),
            float(rng.uniform(-0.15, 0.15)),
            float(rng.uniform(-2e-3, 2e-3)),
            float(rng.uniform(-2e-3, 2e-3)),
            float(rng.uniform(-0.05, 0.05)),
            float(rng.uniform(-0.1, 0.1)),
            float(rng.uniform(-0.05, 0.05)),
            float(rng.uniform(-0.02, 0.02)),
        ]
        cam["dist"] = k[:ndist]
    return cam


def axis_angle(axis, angle):
    axis = np.asarray(axis, dtype=np.float64)
    return axis / np.linalg.norm(axis) * angle


def rot(rvec):
    return cv2.Rodrigues(np.asarray(rvec, dtype=np.float64))[0]


def random_pose(rng, cam, length, tilt_range=(0.0, 1.1), side_px=(25.0, 350.0)):
    """A marker pose in front of the camera: face-on base rotation Rx(pi), tilted by an angle in
    tilt_range about a random in-plane axis, rotated in-plane at random; the centre somewhere in
    the image and the distance such that the marker spans side_px pixels."""
    for _ in range(1000):
        gamma = float(rng.uniform(-math.pi, math.pi))
        tilt = float(rng.uniform(*tilt_range))
        phi = float(rng.uniform(-math.pi, math.pi))
        r = rot([math.pi, 0, 0]) @ rot(axis_angle([math.cos(phi), math.sin(phi), 0], tilt)) @ rot([0, 0, gamma])
        side = float(rng.uniform(*side_px))
        z = cam["fx"] * length / side
        u = float(rng.uniform(0.15, 0.85)) * cam["width"]
        v = float(rng.uniform(0.15, 0.85)) * cam["height"]
        t = np.array([(u - cam["cx"]) / cam["fx"] * z, (v - cam["cy"]) / cam["fy"] * z, z])
        rvec = cv2.Rodrigues(r)[0].ravel()
        pts = (r @ square_points(length).T).T + t
        if np.any(pts[:, 2] <= 0.05 * z):
            continue
        img, _ = cv2.projectPoints(square_points(length), rvec, t, camera_matrix(cam), dist_coeffs(cam))
        img = img.reshape(-1, 2)
        if np.all((img[:, 0] > 2) & (img[:, 0] < cam["width"] - 3) & (img[:, 1] > 2) & (img[:, 1] < cam["height"] - 3)):
            return rvec, t
    raise RuntimeError("no pose found")


def inside(cam, img):
    img = np.asarray(img).reshape(-1, 2)
    return bool(np.all((img[:, 0] > 0) & (img[:, 0] < cam["width"]) & (img[:, 1] > 0) & (img[:, 1] < cam["height"])))


def solve_generic(obj, img, cam, flags, rvec=None, tvec=None):
    k, d = camera_matrix(cam), dist_coeffs(cam)
    if rvec is None:
        n, rvecs, tvecs, err = cv2.solvePnPGeneric(obj, img, k, d, flags=flags, reprojectionError=np.zeros((2, 1)))
    else:
        n, rvecs, tvecs, err = cv2.solvePnPGeneric(
            obj, img, k, d, useExtrinsicGuess=True, flags=flags,
            rvec=np.array(rvec, dtype=np.float64).reshape(3, 1).copy(),
            tvec=np.array(tvec, dtype=np.float64).reshape(3, 1).copy(),
            reprojectionError=np.zeros((1, 1)),
        )
    sols = []
    for i in range(n):
        rv = np.asarray(rvecs[i], dtype=np.float64).ravel()
        sols.append({
            "rvec": floats(rv),
            "rotation": mat3(rot(rv)),
            "tvec": floats(tvecs[i]),
            "reprojection_error": float(np.asarray(err).ravel()[i]),
        })
    return sols


def pose_case(cam, marker_length, corners, guess=None):
    """The golden record of one marker: OpenCV's IPPE_SQUARE (both solutions), IPPE and ITERATIVE
    (from scratch, and from `guess` = (rvec, tvec) when given) on float32 `corners` (4x2)."""
    img = np.ascontiguousarray(np.asarray(corners, dtype=np.float32).reshape(4, 1, 2))
    obj = square_points(marker_length).reshape(4, 1, 3)
    rec = {
        "camera": cam,
        "marker_length": float(marker_length),
        "corners": [[float(v) for v in p] for p in img.reshape(4, 2)],
        "ippe_square": solve_generic(obj, img, cam, cv2.SOLVEPNP_IPPE_SQUARE),
        "ippe": solve_generic(obj, img, cam, cv2.SOLVEPNP_IPPE),
        "iterative": solve_generic(obj, img, cam, cv2.SOLVEPNP_ITERATIVE),
    }
    if guess is not None:
        rec["guess"] = {"rvec": floats(guess[0]), "tvec": floats(guess[1])}
        rec["iterative_guess"] = solve_generic(obj, img, cam, cv2.SOLVEPNP_ITERATIVE, guess[0], guess[1])
    return rec


def project(cam, obj, rvec, tvec):
    img, _ = cv2.projectPoints(obj, np.asarray(rvec, np.float64), np.asarray(tvec, np.float64), camera_matrix(cam), dist_coeffs(cam))
    return img.reshape(-1, 2)


# ---------------------------------------------------------------------------------------------
# case sets


def marker_cases(rng):
    cases = []
    for i in range(120):
        ndist = [0, 4, 5, 8][i % 4]
        cam = random_camera(rng, ndist)
        length = float(rng.uniform(0.02, 0.5))
        noise = [0.0, 0.0, 0.3, 1.0][(i // 4) % 4]
        near = i % 5 == 4
        tilt = (0.02, 0.2) if near else (0.0, 1.1)
        rvec, tvec = random_pose(rng, cam, length, tilt_range=tilt)
        img = project(cam, square_points(length), rvec, tvec)
        img = img + rng.normal(0.0, noise, img.shape) if noise > 0 else img
        guess = (rvec + rng.normal(0.0, 0.05, 3), tvec + rng.normal(0.0, 0.02, 3) * np.linalg.norm(tvec))
        rec = pose_case(cam, length, img.astype(np.float32), guess)
        rec["name"] = f"marker_{i:03d}"
        rec["truth"] = {"rvec": floats(rvec), "tvec": floats(tvec), "noise_px": noise, "near_frontal": near}
        cases.append(rec)
    return cases


def faceon_cases(rng):
    """Exactly face-on, noise-free markers, where OpenCV 4.14's IPPE rot2vec breaks down."""
    cases = []
    for i in range(4):
        cam = random_camera(rng, [0, 5][i % 2])
        cam["dist"] = []
        length = 0.1
        z = cam["fx"] * length / 120.0
        offsets = [(0.0, 0.0), (0.0, 0.0), (0.05, -0.03), (0.0, 0.04)]
        dx, dy = offsets[i]
        rvec = np.array([math.pi, 0.0, 0.0])
        # centred on the optical axis (as far as cx, cy allow) or off it
        tvec = np.array([dx * z, dy * z, z])
        img = project(cam, square_points(length), rvec, tvec)
        rec = pose_case(cam, length, img.astype(np.float32))
        rec["name"] = f"faceon_{i}"
        rec["truth"] = {"rvec": floats(rvec), "tvec": floats(tvec), "noise_px": 0.0, "near_frontal": True}
        cases.append(rec)
    return cases


def planar_cases(rng):
    """SOLVEPNP_IPPE and ITERATIVE on 5..12 coplanar points on a plane that is not z = 0."""
    cases = []
    for i in range(30):
        cam = random_camera(rng, [0, 5, 8][i % 3])
        n = int(rng.integers(5, 13))
        size = float(rng.uniform(0.1, 1.0))
        pts = np.c_[rng.uniform(-size, size, (n, 2)), np.zeros(n)]
        plane_r = rot(rng.normal(0.0, 0.6, 3))
        plane_t = rng.normal(0.0, 0.3, 3)
        obj = (plane_r @ pts.T).T + plane_t
        # a pose putting the points' plane in front of the camera
        rvec, tvec = random_pose(rng, cam, size, side_px=(150.0, 500.0))
        r_eff = rot(rvec) @ plane_r.T
        rv = cv2.Rodrigues(r_eff)[0].ravel()
        tv = tvec - r_eff @ plane_t
        cam_pts = (r_eff @ obj.T).T + tv
        if np.any(cam_pts[:, 2] <= 0.1):
            continue
        img = project(cam, obj, rv, tv)
        if not inside(cam, img):
            continue
        img = img + rng.normal(0.0, [0.0, 0.5][i % 2], (n, 2))
        img32 = np.ascontiguousarray(img.astype(np.float32).reshape(n, 1, 2))
        o = np.ascontiguousarray(obj.reshape(n, 1, 3))
        cases.append({
            "name": f"planar_{i:02d}",
            "camera": cam,
            "object_points": [floats(p) for p in obj],
            "image_points": [[float(v) for v in p] for p in img32.reshape(n, 2)],
            "ippe": solve_generic(o, img32, cam, cv2.SOLVEPNP_IPPE),
            "iterative": solve_generic(o, img32, cam, cv2.SOLVEPNP_ITERATIVE),
        })
    return cases


def nonplanar_cases(rng):
    """SOLVEPNP_ITERATIVE's DLT branch: 6..15 points in general position."""
    cases = []
    for i in range(20):
        cam = random_camera(rng, [0, 5, 8][i % 3])
        n = int(rng.integers(6, 16))
        obj = rng.uniform(-0.3, 0.3, (n, 3))
        z = float(rng.uniform(1.5, 4.0))
        rv = rng.normal(0.0, 1.0, 3)
        tv = np.array([float(rng.uniform(-0.2, 0.2)), float(rng.uniform(-0.2, 0.2)), z])
        img = project(cam, obj, rv, tv)
        if not inside(cam, img):
            continue
        img = img + rng.normal(0.0, [0.0, 0.5][i % 2], (n, 2))
        img32 = np.ascontiguousarray(img.astype(np.float32).reshape(n, 1, 2))
        o = np.ascontiguousarray(obj.reshape(n, 1, 3))
        cases.append({
            "name": f"nonplanar_{i:02d}",
            "camera": cam,
            "object_points": [floats(p) for p in obj],
            "image_points": [[float(v) for v in p] for p in img32.reshape(n, 2)],
            "iterative": solve_generic(o, img32, cam, cv2.SOLVEPNP_ITERATIVE),
        })
    return cases


def projection_cases(rng):
    """projectPoints and undistortPoints on random points with random distortion (float64)."""
    cases = []
    for i in range(40):
        cam = random_camera(rng, [0, 4, 5, 8][i % 4])
        n = 25
        rv = rng.normal(0.0, 1.0, 3)
        tv = np.array([float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-0.3, 0.3)), float(rng.uniform(1.0, 5.0))])
        # object points whose images stay within the image area (normalised radius < ~0.8)
        obj_cam = np.c_[rng.uniform(-0.35, 0.35, (n, 2)) * (cam["width"] / cam["fx"]), np.ones(n)]
        obj_cam *= rng.uniform(0.5, 3.0, (n, 1))
        r = rot(rv)
        obj = ((obj_cam - tv) @ r)  # = r^T (X - t)
        img = project(cam, obj, rv, tv)
        pix = np.c_[rng.uniform(0, cam["width"], n), rng.uniform(0, cam["height"], n)]
        und = cv2.undistortPoints(pix.reshape(n, 1, 2), camera_matrix(cam), dist_coeffs(cam)).reshape(n, 2)
        pix32 = pix.astype(np.float32)
        und32 = cv2.undistortPoints(pix32.reshape(n, 1, 2), camera_matrix(cam), dist_coeffs(cam)).reshape(n, 2)
        cases.append({
            "name": f"projection_{i:02d}",
            "camera": cam,
            "rvec": floats(rv),
            "tvec": floats(tv),
            "object_points": [floats(p) for p in obj],
            "image_points": [floats(p) for p in img],
            "pixels": [floats(p) for p in pix],
            "undistorted": [floats(p) for p in und],
            "pixels_f32": [[float(v) for v in p] for p in pix32],
            "undistorted_f32": [[float(v) for v in p] for p in und32],
        })
    return cases


def rodrigues_cases(rng):
    """cv2.Rodrigues both ways (with the Jacobian of vector -> matrix), including the branches
    near 0 and near pi."""
    vecs = [np.zeros(3), np.array([1e-17, 0, 0]), np.array([0, 3e-16, -1e-16]), np.array([1e-10, -2e-10, 3e-10]),
            np.array([1e-6, 0, 0]), np.array([0, 0, math.pi]), np.array([math.pi, 0, 0]),
            axis_angle([1, 2, 3], math.pi), axis_angle([1, -2, 0.5], math.pi - 1e-7),
            axis_angle([-1, 0.2, 0.1], math.pi - 1e-5), axis_angle([0.3, 0.3, -1], math.pi - 2e-5),
            axis_angle([0, 1, 1], math.pi - 1e-3), axis_angle([1, 1, 1], 2 * math.pi - 1e-3),
            np.array([4.0, -3.0, 2.0])]
    for _ in range(40):
        vecs.append(rng.normal(0.0, 1.5, 3))
    to_matrix = []
    for v in vecs:
        m, j = cv2.Rodrigues(np.asarray(v, np.float64).reshape(3, 1))
        to_matrix.append({"rvec": floats(v), "matrix": mat3(m), "jacobian": [floats(row) for row in j]})
    mats = []
    for v in vecs:
        mats.append(rot(v))
    # near-rotations (not exactly orthonormal) and special matrices
    for _ in range(10):
        mats.append(rot(rng.normal(0.0, 1.5, 3)) + rng.normal(0.0, 1e-3, (3, 3)))
    mats.append(np.diag([1.0, -1.0, -1.0]))
    mats.append(np.diag([-1.0, 1.0, -1.0]))
    mats.append(np.diag([-1.0, -1.0, 1.0]))
    mats.append(np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]]))
    mats.append(np.array([[1.0, 2.0, 3.0], [0, 1, 0], [0, 0, 1]]) * 200.0)  # out of checkRange
    to_vector = []
    for m in mats:
        v = cv2.Rodrigues(np.ascontiguousarray(m, dtype=np.float64))[0]
        to_vector.append({"matrix": mat3(m), "rvec": floats(v)})
    return {"to_matrix": to_matrix, "to_vector": to_vector}


# ---------------------------------------------------------------------------------------------
# camera files


def write_camera_files(rng):
    os.makedirs(CAMERAS, exist_ok=True)
    index = []
    variants = [
        ("cam4_row", 4, "row", "yml"), ("cam4_col", 4, "col", "json"),
        ("cam5_row", 5, "row", "yml"), ("cam5_col", 5, "col", "yaml"),
        ("cam5_json", 5, "row", "json"), ("cam8_col", 8, "col", "yml"),
        ("cam8_json", 8, "col", "json"), ("cam8_row_f32", 8, "row", "yml"),
    ]
    for name, ndist, shape, ext in variants:
        cam = random_camera(rng, ndist)
        dtype = np.float32 if name.endswith("f32") else np.float64
        k = camera_matrix(cam).astype(dtype)
        d = np.array(cam["dist"], dtype=dtype)
        d = d.reshape(1, -1) if shape == "row" else d.reshape(-1, 1)
        path = os.path.join(CAMERAS, f"{name}.{ext}")
        fs = cv2.FileStorage(path, cv2.FILE_STORAGE_WRITE)
        fs.write("image_width", cam["width"])
        fs.write("image_height", cam["height"])
        fs.write("camera_matrix", k)
        fs.write("distortion_coefficients", d)
        fs.release()
        index.append({
            "file": f"opencv/{name}.{ext}",
            "fx": float(k[0, 0]), "fy": float(k[1, 1]), "cx": float(k[0, 2]), "cy": float(k[1, 2]),
            "dist": floats(d), "width": cam["width"], "height": cam["height"],
        })
    # As OpenCV's calibration sample (samples/cpp/calibration.cpp) writes its output: more fields,
    # a comment-free FileStorage with a timestamp string, the extrinsics as a matrix.
    for ext in ["yml", "json"]:
        cam = random_camera(rng, 5)
        path = os.path.join(CAMERAS, f"calibration_sample.{ext}")
        fs = cv2.FileStorage(path, cv2.FILE_STORAGE_WRITE)
        fs.write("calibration_time", "Thu 01 Jan 1970 00:00:00 UTC")
        fs.write("nframes", 12)
        fs.write("image_width", cam["width"])
        fs.write("image_height", cam["height"])
        fs.write("board_width", 9)
        fs.write("board_height", 6)
        fs.write("square_size", 0.025)
        fs.write("flags", 0)
        fs.write("camera_matrix", camera_matrix(cam))
        fs.write("distortion_coefficients", np.array(cam["dist"]).reshape(5, 1))
        fs.write("avg_reprojection_error", 0.31415)
        fs.write("per_view_reprojection_errors", rng.uniform(0.1, 0.5, (12, 1)))
        fs.write("extrinsic_parameters", rng.normal(0.0, 1.0, (12, 6)))
        fs.release()
        index.append({
            "file": f"opencv/calibration_sample.{ext}",
            "fx": cam["fx"], "fy": cam["fy"], "cx": cam["cx"], "cy": cam["cy"],
            "dist": floats(cam["dist"]), "width": cam["width"], "height": cam["height"],
        })
    # The camera of golden/pose/detections.json for the 1080p fixtures (used by the CLI tests).
    w, h = 1920, 1080
    k = np.array([[1.1 * w, 0.0, (w - 1) / 2.0], [0.0, 1.1 * w, (h - 1) / 2.0], [0.0, 0.0, 1.0]])
    d = np.array([[-0.05, 0.01, 0.0, 0.0, 0.0]])
    path = os.path.join(CAMERAS, "fixture_1920x1080.yml")
    fs = cv2.FileStorage(path, cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", w)
    fs.write("image_height", h)
    fs.write("camera_matrix", k)
    fs.write("distortion_coefficients", d)
    fs.release()
    index.append({
        "file": "opencv/fixture_1920x1080.yml",
        "fx": float(k[0, 0]), "fy": float(k[1, 1]), "cx": float(k[0, 2]), "cy": float(k[1, 2]),
        "dist": floats(d), "width": w, "height": h,
    })
    # No image size, zero distortion given as five zeros.
    cam = random_camera(rng, 0)
    path = os.path.join(CAMERAS, "no_size.yml")
    fs = cv2.FileStorage(path, cv2.FILE_STORAGE_WRITE)
    fs.write("camera_matrix", camera_matrix(cam))
    fs.write("distortion_coefficients", np.zeros((1, 5)))
    fs.release()
    index.append({
        "file": "opencv/no_size.yml",
        "fx": cam["fx"], "fy": cam["fy"], "cx": cam["cx"], "cy": cam["cy"],
        "dist": [0.0] * 5, "width": None, "height": None,
    })
    write_json(os.path.join(POSE, "camera_files.json"), index)


def detection_cases():
    """Poses of every marker OpenCV detected in the fixtures (golden/detect, default parameters
    and detectInvertedMarker), for a plausible camera per image size (focal length 1.1 x the
    larger side, principal point at the centre, mild radial distortion) and a 10 cm marker."""
    import json

    from .common import GOLDEN as G

    with open(os.path.join(FIXTURES, "manifest.json")) as f:
        names = [e["name"] for e in json.load(f)["fixtures"]]
    cases = []
    for name in names:
        with open(os.path.join(G, "detect", f"{name}.json")) as f:
            det = json.load(f)
        w, h = det["width"], det["height"]
        cam = {"width": w, "height": h, "fx": 1.1 * max(w, h), "fy": 1.1 * max(w, h),
               "cx": (w - 1) / 2.0, "cy": (h - 1) / 2.0, "dist": [-0.05, 0.01, 0.0, 0.0, 0.0]}
        seen = set()
        for set_name in ("default", "inverted"):
            r = det["sets"][set_name]
            for marker_id, corners in zip(r.get("ids", []), r.get("corners", [])):
                key = (marker_id, json.dumps(corners))
                if key in seen:
                    continue
                seen.add(key)
                rec = pose_case(cam, 0.1, np.asarray(corners, np.float32))
                del rec["ippe"]  # the generic planar IPPE is covered by the synthetic cases
                rec["name"] = f"{name}/{set_name}/{marker_id}"
                cases.append(rec)
    return cases


def export():
    rng = np.random.default_rng(20240505)
    write_json(os.path.join(POSE, "detections.json"), detection_cases())
    write_json(os.path.join(POSE, "markers.json"), marker_cases(rng))
    write_json(os.path.join(POSE, "faceon.json"), faceon_cases(rng))
    write_json(os.path.join(POSE, "planar.json"), planar_cases(rng))
    write_json(os.path.join(POSE, "nonplanar.json"), nonplanar_cases(rng))
    write_json(os.path.join(POSE, "projection.json"), projection_cases(rng))
    write_json(os.path.join(POSE, "rodrigues.json"), rodrigues_cases(rng))
    write_camera_files(rng)
