"""Deterministic synthetic fixture scenes: markers on air and underwater backgrounds.

Everything here is computed with exactly rounded IEEE operations (+ - * / and integer sums)
and a seeded numpy PCG64 stream, never with LAPACK, SIMD transcendental functions or OpenCV
filters, so that a regeneration on any x86-64 or arm64 machine gives the same bytes.

Rendering: each scene is a reflectance map R(x, y) in [0, 1]. Markers are drawn into it by point
sampling the marker's cells at k x k sub-pixels per pixel (exact projective mapping from the unit
square, Heckbert's closed form) and averaging them with integer sums, i.e. area anti-aliasing
like a camera's pixels. Then illumination, haze (I = J t + A (1 - t)), contrast, colour tint,
Gaussian blur (explicit separable sums), Gaussian noise, and rounding to 8 bits.

Corner convention (OpenCV's): pixel centres at integer coordinates; a marker's corners are the
outer corners of its black border (white border for inverted 3D markers).
"""

import math

import numpy as np

from . import dictionaries


# ---------------------------------------------------------------------------------------------
# Geometry


def square_to_quad(q):
    """3x3 matrix mapping the unit square (0,0),(1,0),(1,1),(0,1) to quad q (4x2), closed form."""
    (x0, y0), (x1, y1), (x2, y2), (x3, y3) = [(float(a), float(b)) for a, b in q]
    dx1, dx2, dx3 = x1 - x2, x3 - x2, x0 - x1 + x2 - x3
    dy1, dy2, dy3 = y1 - y2, y3 - y2, y0 - y1 + y2 - y3
    if dx3 == 0.0 and dy3 == 0.0:
        g = h = 0.0
    else:
        den = dx1 * dy2 - dx2 * dy1
        g = (dx3 * dy2 - dx2 * dy3) / den
        h = (dx1 * dy3 - dx3 * dy1) / den
    return [
        [x1 - x0 + g * x1, x3 - x0 + h * x3, x0],
        [y1 - y0 + g * y1, y3 - y0 + h * y3, y0],
        [g, h, 1.0],
    ]


def adjugate(m):
    """Adjugate of a 3x3 matrix (a scalar multiple of its inverse; enough for a homography)."""
    (a, b, c), (d, e, f), (g, h, i) = m
    return [
        [e * i - f * h, c * h - b * i, b * f - c * e],
        [f * g - d * i, a * i - c * g, c * d - a * f],
        [d * h - e * g, b * g - a * h, a * e - b * d],
    ]


def quad_for(center, side, angle_deg, tilt, rng):
    """Corners (TL, TR, BR, BL, clockwise in the image) of a marker of about `side` pixels."""
    cx, cy = center
    a = math.radians(angle_deg)
    ca, sa = math.cos(a), math.sin(a)
    half = side / 2.0
    quad = []
    for ux, uy in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        # perspective-like distortion: move each corner by up to `tilt` of the side
        jx = float(rng.uniform(-tilt, tilt)) * side
        jy = float(rng.uniform(-tilt, tilt)) * side
        x = ux * half + jx
        y = uy * half + jy
        quad.append((cx + ca * x - sa * y, cy + sa * x + ca * y))
    return quad


# ---------------------------------------------------------------------------------------------
# Reflectance levels (integers per mille, summed exactly over sub-pixels)

STYLES = {
    # printed black-on-white marker with a white quiet zone of one cell
    "normal": {"black": 45, "white": 930, "quiet": 1.0, "quiet_level": 930, "box": 0.0, "box_level": 0},
    # 3D binary marker: white code bars 10 cm in front of a dark enclosure; the code is the
    # inverted marker (white border, inverted bits), holes show the enclosure
    "inverted": {"black": 55, "white": 880, "quiet": 0.0, "quiet_level": 0, "box": 0.3, "box_level": 70},
}


def render_marker(refl, k, quad, cells, style):
    """Draws one marker into the reflectance map `refl` (float64 HxW, values 0..1), in place.

    cells: (m x m) 0/1 array including the border (1 = white). Sub-pixels outside the marker's
    drawn extent (code + quiet zone + enclosure) keep the background.
    """
    st = STYLES[style]
    m = cells.shape[0]
    hgt, wid = refl.shape
    ext = max(st["quiet"] / m, st["box"])  # extent beyond the unit square, in marker units
    # bounding box of the drawn extent in image pixels
    mh = square_to_quad(quad)
    pts = []
    for u, v in ((-ext, -ext), (1 + ext, -ext), (1 + ext, 1 + ext), (-ext, 1 + ext)):
        w = mh[2][0] * u + mh[2][1] * v + mh[2][2]
        pts.append(((mh[0][0] * u + mh[0][1] * v + mh[0][2]) / w, (mh[1][0] * u + mh[1][1] * v + mh[1][2]) / w))
    x0 = max(0, int(math.floor(min(p[0] for p in pts))) - 1)
    x1 = min(wid, int(math.ceil(max(p[0] for p in pts))) + 2)
    y0 = max(0, int(math.floor(min(p[1] for p in pts))) - 1)
    y1 = min(hgt, int(math.ceil(max(p[1] for p in pts))) + 2)
    if x0 >= x1 or y0 >= y1:
        return
    inv = adjugate(mh)
    # sub-pixel centres in image coordinates: x = X + (s + 0.5) / k - 0.5
    offs = (np.arange(k, dtype=np.float64) + 0.5) / k - 0.5
    xs = (np.arange(x0, x1, dtype=np.float64)[:, None] + offs[None, :]).reshape(-1)
    ys = (np.arange(y0, y1, dtype=np.float64)[:, None] + offs[None, :]).reshape(-1)
    X = xs[None, :]
    Y = ys[:, None]
    w = inv[2][0] * X + inv[2][1] * Y + inv[2][2]
    u = (inv[0][0] * X + inv[0][1] * Y + inv[0][2]) / w
    v = (inv[1][0] * X + inv[1][1] * Y + inv[1][2]) / w
    level = np.full(u.shape, -1, dtype=np.int64)  # -1: background
    if st["box"] > 0:
        inside_box = (u >= -st["box"]) & (u < 1 + st["box"]) & (v >= -st["box"]) & (v < 1 + st["box"])
        level[inside_box] = st["box_level"]
    if st["quiet"] > 0:
        q = st["quiet"] / m
        inside_q = (u >= -q) & (u < 1 + q) & (v >= -q) & (v < 1 + q)
        level[inside_q] = st["quiet_level"]
    inside = (u >= 0) & (u < 1) & (v >= 0) & (v < 1)
    ci = np.clip(np.floor(u * m).astype(np.int64), 0, m - 1)
    ri = np.clip(np.floor(v * m).astype(np.int64), 0, m - 1)
    code = np.where(cells[ri, ci] == 1, st["white"], st["black"])
    level[inside] = code[inside]
    # exact integer sums over each pixel's k x k sub-pixels
    ny, nx = y1 - y0, x1 - x0
    lv = level.reshape(ny, k, nx, k)
    fg = np.where(lv >= 0, lv, 0).sum(axis=(1, 3), dtype=np.int64)
    nbg = (lv < 0).sum(axis=(1, 3), dtype=np.int64)
    patch = refl[y0:y1, x0:x1]
    refl[y0:y1, x0:x1] = (fg.astype(np.float64) / 1000.0 + nbg.astype(np.float64) * patch) / float(k * k)


def marker_cells(dict_name, marker_id, inverted):
    d = dictionaries.dictionary(dict_name)
    bits = dictionaries.marker_bits(d, marker_id)
    n = d.markerSize
    cells = np.zeros((n + 2, n + 2), dtype=np.uint8)
    cells[1:-1, 1:-1] = bits
    return 1 - cells if inverted else cells


# ---------------------------------------------------------------------------------------------
# Fields and filters (elementwise IEEE arithmetic only)


def smooth_field(shape, rng, amplitude, grid=4):
    """A smooth random field: a coarse random grid, bilinearly interpolated (values around 0)."""
    h, w = shape
    g = rng.uniform(-amplitude, amplitude, size=(grid + 1, grid + 1))
    ys = np.arange(h, dtype=np.float64) * (grid / max(h - 1, 1))
    xs = np.arange(w, dtype=np.float64) * (grid / max(w - 1, 1))
    iy = np.minimum(np.floor(ys).astype(np.int64), grid - 1)
    ix = np.minimum(np.floor(xs).astype(np.int64), grid - 1)
    fy = (ys - iy)[:, None]
    fx = (xs - ix)[None, :]
    a = g[iy][:, ix]
    b = g[iy][:, ix + 1]
    c = g[iy + 1][:, ix]
    d = g[iy + 1][:, ix + 1]
    top = a + (b - a) * fx
    bot = c + (d - c) * fx
    return top + (bot - top) * fy


def gaussian_blur(img, sigma):
    """Separable Gaussian blur, reflect border, as explicit sums of shifted arrays."""
    if sigma <= 0:
        return img
    r = max(1, int(math.ceil(3 * sigma)))
    wts = [math.exp(-(i * i) / (2 * sigma * sigma)) for i in range(-r, r + 1)]
    s = sum(wts)
    wts = [x / s for x in wts]

    def along(a, axis):
        pad = [(0, 0)] * a.ndim
        pad[axis] = (r, r)
        p = np.pad(a, pad, mode="reflect")
        n = a.shape[axis]
        acc = np.zeros_like(a)
        for i, wt in enumerate(wts):
            sl = [slice(None)] * a.ndim
            sl[axis] = slice(i, i + n)
            acc = acc + wt * p[tuple(sl)]
        return acc

    return along(along(img, 0), 1)


def grain_field(shape, rng, amplitude, sigma):
    """Fine texture (sand, growth, rust): white noise blurred by a Gaussian of `sigma` pixels and
    scaled so that its standard deviation is about `amplitude` (a Gaussian of sigma s passes
    1 / (2 sqrt(pi) s) of unit white noise's standard deviation in 2-D)."""
    g = gaussian_blur(rng.normal(0.0, 1.0, size=shape), sigma)
    return g * (amplitude * 2.0 * math.sqrt(math.pi) * sigma)


def draw_clutter(refl, rng, count, size_range):
    """Paints `count` rotated rectangles (pipes, cables, plates, growth: from thin bars to blocks)
    of random reflectance into `refl`, in place, tested at pixel centres (the scene's blur
    softens their edges later). Markers are drawn over them."""
    hgt, wid = refl.shape
    lo, hi = size_range
    for _ in range(count):
        cx = float(rng.uniform(0, wid))
        cy = float(rng.uniform(0, hgt))
        a = float(rng.uniform(lo, hi)) / 2.0
        b = a * float(rng.choice([0.04, 0.1, 0.3, 1.0]))
        ang = math.radians(float(rng.uniform(0, 180)))
        level = float(rng.uniform(0.05, 0.95))
        ca, sa = math.cos(ang), math.sin(ang)
        r = math.ceil(a + b) + 1
        x0, x1 = max(0, int(cx) - r), min(wid, int(cx) + r + 1)
        y0, y1 = max(0, int(cy) - r), min(hgt, int(cy) + r + 1)
        if x0 >= x1 or y0 >= y1:
            continue
        dx = np.arange(x0, x1, dtype=np.float64)[None, :] - cx
        dy = np.arange(y0, y1, dtype=np.float64)[:, None] - cy
        u = dx * ca + dy * sa
        v = dy * ca - dx * sa
        inside = (np.abs(u) < a) & (np.abs(v) < b)
        patch = refl[y0:y1, x0:x1]
        patch[inside] = level


def quantize(img):
    return np.rint(np.clip(img, 0.0, 255.0)).astype(np.uint8)


# ---------------------------------------------------------------------------------------------
# Scenes


def layout(rng, width, height, count, side_range, tilt, angle_range):
    """Places `count` markers on a jittered grid so that they do not overlap."""
    cols = max(1, int(math.ceil(math.sqrt(count * width / height))))
    rows = max(1, int(math.ceil(count / cols)))
    cw, ch = width / cols, height / rows
    slots = [(r, c) for r in range(rows) for c in range(cols)]
    order = rng.permutation(len(slots))[:count]
    placed = []
    for s in order:
        r, c = slots[int(s)]
        lo, hi = side_range
        side = float(rng.uniform(lo, hi))
        side = min(side, 0.62 * min(cw, ch)) if count > 1 else side
        jx = float(rng.uniform(-0.12, 0.12)) * cw
        jy = float(rng.uniform(-0.12, 0.12)) * ch
        center = ((c + 0.5) * cw + jx, (r + 0.5) * ch + jy)
        angle = float(rng.uniform(*angle_range))
        placed.append((center, side, angle))
    return [(quad_for(center, side, angle, tilt, rng), side) for center, side, angle in placed]


def render(spec):
    """Renders a scene spec; returns (image uint8 HxW or HxWx3 BGR, ground-truth markers)."""
    rng = np.random.default_rng(spec["seed"])
    w, h = spec["size"]
    k = spec.get("supersample", 4)
    style = spec.get("style", "normal")
    fx = spec.get("effects", {})
    # background reflectance: a smooth base with low-frequency texture
    base = spec.get("background", 0.55 if style == "normal" else 0.22)
    refl = base + smooth_field((h, w), rng, spec.get("texture", 0.12))
    if "grain" in spec:
        refl = refl + grain_field((h, w), rng, *spec["grain"])
    if "clutter" in spec:
        draw_clutter(refl, rng, *spec["clutter"])
    refl = np.clip(refl, 0.0, 1.0)
    d = dictionaries.dictionary(spec["dictionary"])
    count = spec["markers"]
    ids = spec.get("ids")
    if ids is None:
        ids = [int(i) for i in rng.choice(d.bytesList.shape[0], size=count, replace=False)]
    quads = spec.get("quads")
    if quads is None:
        placed = layout(
            rng, w, h, count, spec.get("side", (60, 140)), spec.get("tilt", 0.08), spec.get("angle", (-30, 30))
        )
    else:
        placed = [(q, None) for q in quads]
    styles = spec.get("styles") or [style] * count
    truth = []
    for marker_id, (quad, _side), st in zip(ids, placed, styles):
        cells = marker_cells(spec["dictionary"], marker_id, st == "inverted")
        render_marker(refl, k, quad, cells, st)
        truth.append(
            {
                "id": marker_id,
                "inverted": st == "inverted",
                "corners": [[round(x, 4), round(y, 4)] for x, y in quad],
            }
        )
    # illumination
    light = 1.0 + smooth_field((h, w), rng, fx.get("uneven_light", 0.0), grid=2)
    if "spotlight" in fx:
        sx, sy, sr, sa = fx["spotlight"]
        yy = (np.arange(h, dtype=np.float64)[:, None] - sy * h) / (sr * max(w, h))
        xx = (np.arange(w, dtype=np.float64)[None, :] - sx * w) / (sr * max(w, h))
        light = light * (1.0 - sa + sa / (1.0 + xx * xx + yy * yy))
    radiance = refl * np.clip(light, 0.05, 2.0)
    # haze: transmission t, veiling light A (per channel when colour)
    t0 = fx.get("haze", 1.0)
    t = t0 + smooth_field((h, w), rng, fx.get("haze_var", 0.0), grid=2)
    t = np.clip(t, 0.05, 1.0)
    colour = spec.get("colour", False)
    tint = fx.get("tint", (1.0, 0.92, 0.55) if style == "inverted" else (1.0, 1.0, 1.0))  # B, G, R
    veil = fx.get("veil", (0.45, 0.40, 0.18) if style == "inverted" else (0.8, 0.8, 0.8))
    contrast = fx.get("contrast", 1.0)
    gain = fx.get("gain", 255.0)
    chans = range(3) if colour else [None]
    planes = []
    for c in chans:
        tc = 1.0 if c is None else tint[c]
        ac = (sum(veil) / 3.0) if c is None else veil[c]
        img = radiance * tc * t + ac * (1.0 - t)
        img = 0.5 + (img - 0.5) * contrast
        img = gaussian_blur(img * gain, fx.get("blur", 0.0))
        planes.append(img)
    sigma = fx.get("noise", 0.0)
    out = []
    for img in planes:
        if sigma > 0:
            img = img + rng.normal(0.0, sigma, size=img.shape)
        out.append(quantize(img))
    image = out[0] if len(out) == 1 else np.stack(out, axis=2)
    return image, truth


def scene_specs():
    """Every synthetic scene of the fixture corpus (name -> spec). Seeds are fixed forever."""
    specs = {}
    # --- one scene per dictionary, alternating normal / 3D-inverted, gray / colour, PNG / JPEG
    for i, name in enumerate(dictionaries.NAMES):
        short = name[len("DICT_"):].lower()
        inverted = i % 2 == 1
        specs[f"dict_{short}"] = {
            "seed": 1000 + i,
            "size": (512, 384),
            "dictionary": name,
            "markers": 3,
            "side": (60, 104),
            "tilt": 0.07,
            "angle": (-180, 180),
            "style": "inverted" if inverted else "normal",
            "colour": i % 4 in (2, 3),
            "format": "jpg" if i % 3 == 2 else "png",
            "effects": {"noise": 2.0, "blur": 0.6},
        }
    uw = {"haze": 0.6, "haze_var": 0.15, "uneven_light": 0.25, "blur": 1.0, "noise": 3.0}
    specs.update(
        {
            # --- underwater 3D-marker scenes (inverted code, dark enclosure, hazy blue-green water)
            "uw_1080p_10_inv": {
                "seed": 2001, "size": (1920, 1080), "supersample": 3, "dictionary": "DICT_4X4_50",
                "markers": 10, "side": (90, 220), "tilt": 0.08, "style": "inverted", "colour": True,
                "format": "jpg", "effects": dict(uw),
            },
            "uw_1080p_1_inv": {
                "seed": 2002, "size": (1920, 1080), "supersample": 3, "dictionary": "DICT_4X4_50",
                "markers": 1, "side": (260, 320), "tilt": 0.1, "style": "inverted", "colour": True,
                "format": "jpg", "effects": dict(uw, spotlight=(0.4, 0.3, 0.6, 0.6)),
            },
            "uw_720p_low_contrast": {
                "seed": 2003, "size": (1280, 720), "dictionary": "DICT_5X5_100", "markers": 5,
                "side": (90, 160), "style": "inverted", "format": "png",
                "effects": dict(uw, contrast=0.3, noise=2.0),
            },
            "uw_uneven_light": {
                "seed": 2004, "size": (1024, 768), "dictionary": "DICT_6X6_250", "markers": 6,
                "side": (90, 150), "style": "inverted", "colour": True, "format": "jpg",
                "effects": dict(uw, uneven_light=0.5, spotlight=(0.2, 0.2, 0.35, 0.85)),
            },
            "uw_heavy_haze": {
                "seed": 2005, "size": (960, 540), "dictionary": "DICT_4X4_50", "markers": 4,
                "side": (80, 150), "style": "inverted", "format": "jpg",
                "effects": dict(uw, haze=0.3, haze_var=0.1, noise=4.0),
            },
            "uw_tiny_markers": {
                "seed": 2006, "size": (1280, 720), "dictionary": "DICT_4X4_50", "markers": 12,
                "side": (20, 32), "tilt": 0.05, "style": "inverted", "format": "png",
                "effects": dict(uw, blur=0.5, noise=2.0),
            },
            "uw_big_marker": {
                "seed": 2007, "size": (1280, 720), "dictionary": "DICT_4X4_50", "markers": 1,
                "side": (340, 370), "tilt": 0.06, "style": "inverted", "colour": True, "format": "jpg",
                "effects": dict(uw),
            },
            "uw_odd_size": {
                "seed": 2008, "size": (1001, 777), "dictionary": "DICT_APRILTAG_36h11", "markers": 5,
                "side": (80, 140), "style": "inverted", "format": "jpg", "effects": dict(uw),
            },
            "uw_blur": {
                "seed": 2009, "size": (800, 600), "dictionary": "DICT_4X4_50", "markers": 4,
                "side": (100, 160), "style": "inverted", "format": "png",
                "effects": dict(uw, blur=2.5, noise=2.0),
            },
            # --- ordinary printed markers in air
            "air_1080p_10": {
                "seed": 3001, "size": (1920, 1080), "supersample": 3, "dictionary": "DICT_6X6_250",
                "markers": 10, "side": (90, 220), "tilt": 0.08, "format": "png",
                "effects": {"noise": 1.5, "blur": 0.7, "uneven_light": 0.15},
            },
            "air_1080p_1": {
                "seed": 3002, "size": (1920, 1080), "supersample": 3, "dictionary": "DICT_6X6_250",
                "markers": 1, "side": (250, 330), "tilt": 0.1, "format": "jpg",
                "effects": {"noise": 1.5, "blur": 0.7, "uneven_light": 0.15},
            },
            "air_perspective": {
                "seed": 3003, "size": (800, 600), "dictionary": "DICT_5X5_250", "markers": 4,
                "side": (110, 170), "tilt": 0.2, "angle": (-180, 180), "colour": True, "format": "png",
                "effects": {"noise": 2.0, "blur": 0.8},
            },
            "air_noise": {
                "seed": 3004, "size": (640, 480), "dictionary": "DICT_4X4_250", "markers": 4,
                "side": (80, 130), "format": "png", "effects": {"noise": 12.0, "blur": 0.8},
            },
            "air_rotated": {
                "seed": 3005, "size": (900, 700), "dictionary": "DICT_7X7_100", "markers": 8,
                "side": (90, 130), "angle": (-180, 180), "format": "jpg", "colour": True,
                "effects": {"noise": 2.0, "blur": 0.7},
            },
            "air_small_odd": {
                "seed": 3006, "size": (333, 257), "dictionary": "DICT_4X4_50", "markers": 3,
                "side": (36, 60), "format": "png", "effects": {"noise": 1.0, "blur": 0.5},
            },
            "air_low_contrast": {
                "seed": 3007, "size": (720, 540), "dictionary": "DICT_ARUCO_ORIGINAL", "markers": 4,
                "side": (90, 140), "format": "png",
                "effects": {"contrast": 0.2, "noise": 1.5, "blur": 0.6, "uneven_light": 0.3},
            },
            "mixed_normal_inverted": {
                "seed": 3008, "size": (800, 600), "dictionary": "DICT_4X4_50", "markers": 6,
                "side": (90, 150), "styles": ["normal", "inverted"] * 3, "background": 0.45,
                "format": "png", "effects": {"noise": 2.0, "blur": 0.7},
            },
            "border_tiny": {
                "seed": 3009, "size": (320, 240), "dictionary": "DICT_4X4_50", "markers": 6,
                "side": (12, 22), "format": "png", "effects": {"noise": 1.0, "blur": 0.4},
                "quads": [
                    [(-4.0, 10.0), (10.0, 10.0), (10.0, 24.0), (-4.0, 24.0)],
                    [(300.0, -3.0), (318.5, -3.0), (318.5, 15.5), (300.0, 15.5)],
                    [(2.0, 220.0), (20.0, 220.0), (20.0, 238.0), (2.0, 238.0)],
                    [(150.0, 2.5), (166.0, 2.5), (166.0, 18.5), (150.0, 18.5)],
                    [(100.0, 100.0), (120.0, 100.0), (120.0, 120.0), (100.0, 120.0)],
                    [(306.0, 226.0), (326.0, 226.0), (326.0, 246.0), (306.0, 246.0)],
                ],
            },
        }
    )
    return specs


def bench_specs():
    """The noisy 1080p benchmark frames (issue 18: speed where frames are noisy): ten markers of
    140-300 px on a textured, unevenly lit, cluttered background with Gaussian sensor noise of
    sigma 6 grey levels, half of the frames printed (normal) markers, half inverted 3D markers in
    hazy water. Not fixtures: the benchmark scripts render them into target/ (deterministic, with
    ground truth). Seeds are fixed forever."""
    specs = {}
    for i in range(3):
        specs[f"noisy_1080p_normal_{i}"] = {
            "seed": 5100 + i, "size": (1920, 1080), "supersample": 3, "dictionary": "DICT_4X4_50",
            "markers": 10, "side": (140, 300), "tilt": 0.08, "angle": (-45, 45), "style": "normal",
            "background": 0.5, "texture": 0.15, "grain": (0.08, 1.5), "clutter": (90, (20, 400)),
            "effects": {"uneven_light": 0.35, "spotlight": (0.3 + 0.2 * i, 0.4, 0.5, 0.5),
                        "blur": 0.8, "noise": 6.0},
        }
        specs[f"noisy_1080p_inverted_{i}"] = {
            "seed": 5200 + i, "size": (1920, 1080), "supersample": 3, "dictionary": "DICT_4X4_50",
            "markers": 10, "side": (140, 300), "tilt": 0.08, "angle": (-45, 45), "style": "inverted",
            "texture": 0.12, "grain": (0.06, 1.5), "clutter": (90, (20, 400)),
            "effects": {"haze": 0.65, "haze_var": 0.15, "uneven_light": 0.35,
                        "spotlight": (0.3 + 0.2 * i, 0.4, 0.5, 0.6), "blur": 1.0, "noise": 6.0},
        }
    return specs
