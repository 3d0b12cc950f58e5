"""The bundled sample (samples/): synthetic underwater frames with 3D-style (inverted) markers
and a short y4m clip, for the README's first command. Deterministic like every oracle stage."""

import os

import cv2
import numpy as np

from . import scenes
from .common import ROOT, write_bytes, write_json

OUT = os.path.join(ROOT, "samples")

UW = {"haze": 0.55, "haze_var": 0.15, "uneven_light": 0.3, "blur": 1.0, "noise": 3.0}

FRAMES = {
    "dive_0001": {"seed": 5001, "markers": 4, "effects": dict(UW)},
    "dive_0002": {"seed": 5002, "markers": 5, "effects": dict(UW, haze=0.4, noise=4.0)},
    "dive_0003": {"seed": 5003, "markers": 3, "effects": dict(UW, haze=0.3, contrast=0.5)},
    "dive_0004": {"seed": 5004, "markers": 6, "effects": dict(UW, spotlight=(0.6, 0.4, 0.4, 0.8))},
}

CLIP = {"size": (320, 240), "frames": 16, "rate": (15, 1), "ids": [3, 7]}


def y4m_420(frames_bgr, rate):
    """A YUV4MPEG2 stream, C420jpeg: full-range BT.601 (cv2 COLOR_BGR2YCrCb), chroma averaged
    over 2x2 blocks with integer rounding."""
    h, w = frames_bgr[0].shape[:2]
    out = bytearray(f"YUV4MPEG2 W{w} H{h} F{rate[0]}:{rate[1]} Ip A1:1 C420jpeg\n".encode())
    for bgr in frames_bgr:
        ycc = cv2.cvtColor(bgr, cv2.COLOR_BGR2YCrCb).astype(np.int32)
        y, cr, cb = ycc[..., 0], ycc[..., 1], ycc[..., 2]

        def sub(c):
            c = np.pad(c, ((0, h % 2), (0, w % 2)), mode="edge")
            s = c[0::2, 0::2] + c[1::2, 0::2] + c[0::2, 1::2] + c[1::2, 1::2]
            return ((s + 2) // 4).astype(np.uint8)

        out += b"FRAME\n" + y.astype(np.uint8).tobytes() + sub(cb).tobytes() + sub(cr).tobytes()
    return bytes(out)


def export():
    truth = {}
    for name, f in FRAMES.items():
        spec = {"size": (1280, 720), "dictionary": "DICT_4X4_50", "side": (90, 170), "tilt": 0.08,
                "style": "inverted", "colour": True, "format": "jpg", **f}
        image, markers = scenes.render(spec)
        ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, 90])
        assert ok
        write_bytes(os.path.join(OUT, "frames", f"{name}.jpg"), buf.tobytes())
        truth[f"frames/{name}.jpg"] = markers
    # The clip: two markers drifting and turning in front of the camera.
    w, h = CLIP["size"]
    frames, clip_truth = [], []
    for k in range(CLIP["frames"]):
        s = k / (CLIP["frames"] - 1)
        quads = []
        for j, (cx, cy, side, a0) in enumerate([(90, 120, 70, 10), (230, 110, 60, -20)]):
            cx2 = cx + 25 * s * (1 if j == 0 else -1)
            cy2 = cy + 12 * np.sin(2 * np.pi * s)
            ang = np.radians(a0 + 35 * s)
            c, sn = np.cos(ang), np.sin(ang)
            pts = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
            quads.append([(float(cx2 + side / 2 * (c * x - sn * y)), float(cy2 + side / 2 * (sn * x + c * y)))
                          for x, y in pts])
        spec = {"seed": 5100 + k, "size": (w, h), "dictionary": "DICT_4X4_50", "markers": 2,
                "ids": CLIP["ids"], "quads": quads, "style": "inverted", "colour": True,
                "effects": dict(UW, noise=2.0)}
        image, markers = scenes.render(spec)
        frames.append(image)
        clip_truth.append(markers)
    write_bytes(os.path.join(OUT, "clip.y4m"), y4m_420(frames, CLIP["rate"]))
    truth["clip.y4m"] = clip_truth
    write_json(os.path.join(OUT, "truth.json"), {
        "note": "Ground truth of the synthetic sample (tools/oracle/seamark_oracle/samples.py): "
                "corners TL, TR, BR, BL of each marker's outer border, OpenCV's pixel-centre convention.",
        "dictionary": "DICT_4X4_50",
        "images": truth,
    })
