"""PNG files written byte by byte (zlib + struct), for what cv2.imwrite cannot write: gray+alpha,
palettes, 1/2/4-bit gray, tRNS, gAMA, sRGB and cHRM chunks, Adam7 interlacing, every filter type.

Filters are chosen per row by a fixed rule (not by size), and zlib runs at level 9, so the bytes
depend only on the inputs (and zlib's version, as for the corpus's gray+alpha PNG)."""

import struct
import zlib

import numpy as np

SIGNATURE = b"\x89PNG\r\n\x1a\n"
CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}
# Adam7 passes: (x0, y0, dx, dy)
ADAM7 = [(0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2)]


def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def _paeth(a, b, c):
    p = a + b - c
    pa, pb, pc = np.abs(p - a), np.abs(p - b), np.abs(p - c)
    return np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, c))


def _filter_row(kind, row, prev, bpp):
    """PNG filter `kind` (0..4) of one row of bytes; `prev` is the previous row (zeros first)."""
    x = row.astype(np.int32)
    b = prev.astype(np.int32)
    a = np.concatenate([np.zeros(bpp, np.int32), x[:-bpp]]) if len(x) > bpp else np.zeros(len(x), np.int32)
    a = a[: len(x)]
    c = np.concatenate([np.zeros(bpp, np.int32), b[:-bpp]]) if len(b) > bpp else np.zeros(len(b), np.int32)
    c = c[: len(x)]
    if kind == 0:
        out = x
    elif kind == 1:
        out = x - a
    elif kind == 2:
        out = x - b
    elif kind == 3:
        out = x - (a + b) // 2
    else:
        out = x - _paeth(a, b, c)
    return bytes([kind]) + (out & 0xFF).astype(np.uint8).tobytes()


def _pack_rows(samples, bit_depth):
    """Rows of samples (h, w*channels ints) -> rows of bytes, big-endian, bits packed MSB first."""
    h = samples.shape[0]
    if bit_depth == 16:
        return [samples[y].astype(">u2").tobytes() for y in range(h)]
    if bit_depth == 8:
        return [samples[y].astype(np.uint8).tobytes() for y in range(h)]
    per = 8 // bit_depth
    rows = []
    for y in range(h):
        s = samples[y].astype(np.uint8)
        pad = (-len(s)) % per
        s = np.concatenate([s, np.zeros(pad, np.uint8)]).reshape(-1, per)
        byte = np.zeros(len(s), np.uint8)
        for i in range(per):
            byte |= (s[:, i] << (8 - bit_depth * (i + 1))).astype(np.uint8)
        rows.append(byte.tobytes())
    return rows


def _image_data(samples, bit_depth, channels, filter_base):
    """Filtered scanlines of one (sub)image; the filter of row y is (filter_base + y) % 5."""
    h = samples.shape[0]
    if h == 0 or samples.shape[1] == 0:
        return b""
    rows = _pack_rows(samples.reshape(h, -1), bit_depth)
    bpp = max(1, channels * bit_depth // 8)
    out = []
    prev = np.zeros(len(rows[0]), np.uint8)
    for y, r in enumerate(rows):
        cur = np.frombuffer(r, np.uint8)
        out.append(_filter_row((filter_base + y) % 5, cur, prev, bpp))
        prev = cur
    return b"".join(out)


def png_bytes(samples, colour_type, bit_depth, palette=None, trns=None, gama=None, srgb=None, chrm=None,
              interlace=False, filter_base=0, before_plte=(), after_plte=(), after_idat=()):
    """A PNG file. `samples`: (h, w) or (h, w, channels) integers as stored (palette indices for
    colour type 3). `palette`: list of (r, g, b); `trns`: bytes of the tRNS chunk's payload;
    `gama`: the gAMA value (gamma x 100000); `srgb`: rendering intent; `chrm`: 8 ints;
    `before_plte` / `after_plte`: further (type, payload) chunks (sBIT before, bKGD after PLTE);
    `after_idat`: chunks between the image data and IEND (tEXt, tIME)."""
    samples = np.asarray(samples)
    h, w = samples.shape[:2]
    ch = CHANNELS[colour_type]
    samples = samples.reshape(h, w, ch)
    out = SIGNATURE + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, bit_depth, colour_type, 0, 0, 1 if interlace else 0))
    if gama is not None:
        out += chunk(b"gAMA", struct.pack(">I", gama))
    if srgb is not None:
        out += chunk(b"sRGB", bytes([srgb]))
    if chrm is not None:
        out += chunk(b"cHRM", struct.pack(">8I", *chrm))
    for kind, body in before_plte:
        out += chunk(kind, body)
    if palette is not None:
        out += chunk(b"PLTE", bytes(int(v) for rgb in palette for v in rgb))
    if trns is not None:
        out += chunk(b"tRNS", trns)
    for kind, body in after_plte:
        out += chunk(kind, body)
    if interlace:
        data = b"".join(_image_data(samples[y0::dy, x0::dx], bit_depth, ch, filter_base + i)
                        for i, (x0, y0, dx, dy) in enumerate(ADAM7))
    else:
        data = _image_data(samples, bit_depth, ch, filter_base)
    out += chunk(b"IDAT", zlib.compress(data, 9))
    for kind, body in after_idat:
        out += chunk(kind, body)
    out += chunk(b"IEND", b"")
    return out


def icc_gray_profile():
    """A small ICC v2 monochrome display profile (header, a D50 white point and a gray tone
    curve of gamma 2.2), what a colour-managed editor embeds in a gray PNG."""
    tags = [(b"wtpt", b"XYZ \x00\x00\x00\x00" + struct.pack(">3i", 63190, 65536, 54061)),
            (b"kTRC", b"curv\x00\x00\x00\x00" + struct.pack(">IH", 1, 563) + b"\x00\x00")]
    offset = 128 + 4 + 12 * len(tags)
    table, data = struct.pack(">I", len(tags)), b""
    for sig, body in tags:
        table += sig + struct.pack(">II", offset + len(data), len(body))
        data += body + b"\x00" * (-len(body) % 4)
    size = offset + len(data)
    header = bytearray(128)
    struct.pack_into(">I4sI4s4s4s", header, 0, size, b"lcms", 0x02100000, b"mntr", b"GRAY", b"XYZ ")
    header[36:40] = b"acsp"
    struct.pack_into(">3i", header, 68, 63190, 65536, 54061)
    return bytes(header) + table + data


def parse_png(data):
    """What a PNG file says: colour type, bit depth, interlace and the chunks in order."""
    assert data[:8] == SIGNATURE
    pos, chunks, info = 8, [], {}
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        kind = kind.decode("ascii")
        chunks.append(kind)
        if kind == "IHDR":
            w, h, bd, ct, _, _, il = struct.unpack(">IIBBBBB", body)
            info.update(width=w, height=h, bit_depth=bd, colour_type=ct, interlace=il)
        elif kind == "gAMA":
            info["gama"] = struct.unpack(">I", body)[0]
        elif kind == "sRGB":
            info["srgb_intent"] = body[0]
        elif kind == "tRNS":
            info["trns"] = body.hex()
        elif kind == "PLTE":
            info["palette_entries"] = n // 3
        pos += 12 + n
    # consecutive IDATs listed once
    info["chunks"] = [k for i, k in enumerate(chunks) if not (k == "IDAT" and i and chunks[i - 1] == "IDAT")]
    info["ancillary"] = sorted({k for k in chunks if k[0].islower()})
    return info
