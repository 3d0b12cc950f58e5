"""What a JPEG file's header says (a plain marker walk over the bytes), recorded with every JPEG
read of the `reads` stage so a test can check which cases the files cover."""

import struct

SOF_NAMES = {0xC0 + i: f"SOF{i}" for i in range(16) if i not in (4, 8, 12)}
APP_IDS = [b"JFIF\0", b"JFXX\0", b"Exif\0", b"Adobe", b"ICC_PROFILE\0", b"http://ns.adobe.com/xap/1.0/\0"]


def subsampling(components):
    """The usual name of the sampling factors: gray, 444, 422, 420, 440, 411, or h1xv1-h2xv2-..."""
    if len(components) == 1:
        return "gray"
    hv = [(c["h"], c["v"]) for c in components]
    if len(hv) == 3 and hv[1] == hv[2] == (1, 1):
        names = {(1, 1): "444", (2, 1): "422", (2, 2): "420", (1, 2): "440", (4, 1): "411"}
        if hv[0] in names:
            return names[hv[0]]
    return "-".join(f"{h}x{v}" for h, v in hv)


def parse_jpeg(data):
    """Marker walk from SOI: the frame (SOFn), DRI, scans, APPn segments and the RSTn markers in
    the entropy-coded data. Raises on anything that is not a marker where one must be; a file that
    ends early gets `truncated: true`."""
    assert data[:2] == b"\xff\xd8", "no SOI"
    pos = 2
    out = {"sof": None, "app": [], "scans": 0, "restart_interval": 0, "restart_markers": 0,
           "adobe_transform": None, "dri_segments": 0, "eoi": False, "truncated": False}
    while True:
        if pos >= len(data):
            out["truncated"] = not out["eoi"]
            break
        assert data[pos] == 0xFF, f"no marker at {pos}"
        while data[pos] == 0xFF:
            pos += 1
        m = data[pos]
        pos += 1
        if m == 0xD9:  # EOI
            out["eoi"] = True
            break
        if 0xD0 <= m <= 0xD7 or m == 0x01:
            continue
        if pos + 2 > len(data) or pos + struct.unpack(">H", data[pos:pos + 2])[0] > len(data):
            out["truncated"] = True
            break
        (n,) = struct.unpack(">H", data[pos:pos + 2])
        body = data[pos + 2:pos + n]
        pos += n
        if m in SOF_NAMES:
            p, h, w, nc = struct.unpack(">BHHB", body[:6])
            comps = [{"id": body[6 + 3 * i], "h": body[7 + 3 * i] >> 4, "v": body[7 + 3 * i] & 15,
                      "tq": body[8 + 3 * i]} for i in range(nc)]
            k = m - 0xC0
            out.update(sof=SOF_NAMES[m], precision=p, width=w, height=h, components=comps,
                       progressive=k in (2, 6, 10, 14), arithmetic=k >= 9, lossless=k in (3, 7, 11, 15),
                       subsampling=subsampling(comps))
        elif m == 0xDB:
            q = 0
            while q < len(body):
                pq, tq = body[q] >> 4, body[q] & 15
                vals = struct.unpack(">64H", body[q + 1:q + 129]) if pq else tuple(body[q + 1:q + 65])
                out.setdefault("quant_tables", {})[str(tq)] = list(vals)
                q += 1 + 64 * (1 + pq)
        elif m == 0xDD:
            out["restart_interval"] = struct.unpack(">H", body[:2])[0]
            out["dri_segments"] += 1
        elif 0xE0 <= m <= 0xEF:
            ident = next((i.rstrip(b"\0").decode() for i in APP_IDS if body.startswith(i)), None)
            out["app"].append(f"APP{m - 0xE0}" + (f":{ident}" if ident else ""))
            if ident == "Adobe" and len(body) >= 12:
                out["adobe_transform"] = body[11]
        elif m == 0xDA:
            out["scans"] += 1
            # entropy-coded data: up to the next marker that is neither a stuffed 0xFF00 nor RSTn
            while True:
                nxt = data.find(b"\xff", pos)
                q = nxt + 1
                while 0 < q < len(data) and data[q] == 0xFF:
                    q += 1
                if nxt < 0 or q >= len(data):
                    out["truncated"] = True
                    pos = len(data)
                    break
                if data[q] == 0x00:
                    pos = q + 1
                elif 0xD0 <= data[q] <= 0xD7:
                    out["restart_markers"] += 1
                    pos = q + 1
                else:
                    pos = nxt
                    break
    return out
