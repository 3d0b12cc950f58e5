"""BMP files written byte by byte (the layouts cv2.imwrite does not make: 16-bit RGB555 /
RGB565, 32-bit with an alpha mask, palettes of 1-8 bits, top-down rows)."""

import struct

import numpy as np


def bmp_bytes(samples, bpp, palette=None, compression=0, masks=None, topdown=False, header=40):
    """A BMP of `samples` ((h, w) integers for bpp <= 16: palette indices or 16-bit words;
    (h, w, 3 or 4) BGR(A) bytes for 24 and 32). `masks`: the BI_BITFIELDS masks (R, G, B[, A])
    after a 40-byte header, or inside a larger one (`header` 108: BITMAPV4HEADER)."""
    samples = np.asarray(samples)
    h, w = samples.shape[:2]
    stride = ((w * bpp + 31) // 32) * 4
    rows = []
    for y in range(h):
        v = samples[y]
        if bpp == 1:
            row = np.packbits(v.astype(np.uint8)).tobytes()
        elif bpp == 4:
            row = bytes((int(v[i]) << 4) | (int(v[i + 1]) if i + 1 < w else 0) for i in range(0, w, 2))
        elif bpp == 8:
            row = bytes(int(x) for x in v)
        elif bpp == 16:
            row = b"".join(struct.pack("<H", int(x)) for x in v)
        else:
            row = bytes(int(c) for px in v for c in px)
        rows.append(row.ljust(stride, b"\0"))
    pixels = b"".join(rows if topdown else rows[::-1])
    pal = b"".join(bytes([b, g, r, 0]) for (r, g, b) in palette) if palette else b""
    dib = struct.pack("<IiiHHIIiiII", header, w, -h if topdown else h, 1, bpp, compression,
                      len(pixels), 2835, 2835, len(palette) if palette else 0, 0)
    mask_bytes = b"".join(struct.pack("<I", m) for m in masks) if masks else b""
    if header > 40:
        dib += mask_bytes.ljust(header - 40, b"\0")
        mask_bytes = b""
    offset = 14 + len(dib) + len(mask_bytes) + len(pal)
    return b"BM" + struct.pack("<IHHI", offset + len(pixels), 0, 0, offset) + dib + mask_bytes + pal + pixels
