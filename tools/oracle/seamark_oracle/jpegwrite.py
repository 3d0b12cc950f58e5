"""JPEGs written byte by byte, for what cv2.imwrite cannot write (stage `reads`, folder
tests/fixtures/images/jpeg/unsupported/): arithmetic coding (SOF9, SOF10), 12-bit precision
(SOF1), lossless (SOF3), 4-component CMYK / YCCK with an Adobe APP14 marker, RGB without colour
transform (Adobe transform 0, component ids 'R', 'G', 'B'), and extended sequential 8-bit (SOF1).

Everything is integer arithmetic (an integer DCT with fixed cosine constants, exact rounding), so
the bytes do not depend on the CPU. Huffman tables are built from the symbols a scan uses (all
codes of one length). The arithmetic coder follows ITU-T T.81 Annex D (QM-coder) and F.1.4 /
G.1.3 (statistical models, default conditioning L=0, U=1, Kx=5, no DAC segment); `QE` is Table
D.2 plus the fixed-probability state used for AC signs.
"""

import math
import struct

import numpy as np

# ITU-T T.81 Table D.2: (Qe_Value, Next_Index_LPS, Next_Index_MPS, Switch_MPS); entry 113 is the
# non-adapting state with Qe 0x5A1D that codes the AC sign bits.
QE = [
    (0x5A1D, 1, 1, 1), (0x2586, 14, 2, 0), (0x1114, 16, 3, 0), (0x080B, 18, 4, 0),
    (0x03D8, 20, 5, 0), (0x01DA, 23, 6, 0), (0x00E5, 25, 7, 0), (0x006F, 28, 8, 0),
    (0x0036, 30, 9, 0), (0x001A, 33, 10, 0), (0x000D, 35, 11, 0), (0x0006, 9, 12, 0),
    (0x0003, 10, 13, 0), (0x0001, 12, 13, 0), (0x5A7F, 15, 15, 1), (0x3F25, 36, 16, 0),
    (0x2CF2, 38, 17, 0), (0x207C, 39, 18, 0), (0x17B9, 40, 19, 0), (0x1182, 42, 20, 0),
    (0x0CEF, 43, 21, 0), (0x09A1, 45, 22, 0), (0x072F, 46, 23, 0), (0x055C, 48, 24, 0),
    (0x0406, 49, 25, 0), (0x0303, 51, 26, 0), (0x0240, 52, 27, 0), (0x01B1, 54, 28, 0),
    (0x0144, 56, 29, 0), (0x00F5, 57, 30, 0), (0x00B7, 59, 31, 0), (0x008A, 60, 32, 0),
    (0x0068, 62, 33, 0), (0x004E, 63, 34, 0), (0x003B, 32, 35, 0), (0x002C, 33, 9, 0),
    (0x5AE1, 37, 37, 1), (0x484C, 64, 38, 0), (0x3A0D, 65, 39, 0), (0x2EF1, 67, 40, 0),
    (0x261F, 68, 41, 0), (0x1F33, 69, 42, 0), (0x19A8, 70, 43, 0), (0x1518, 72, 44, 0),
    (0x1177, 73, 45, 0), (0x0E74, 74, 46, 0), (0x0BFB, 75, 47, 0), (0x09F8, 77, 48, 0),
    (0x0861, 78, 49, 0), (0x0706, 79, 50, 0), (0x05CD, 48, 51, 0), (0x04DE, 50, 52, 0),
    (0x040F, 50, 53, 0), (0x0363, 51, 54, 0), (0x02D4, 52, 55, 0), (0x025C, 53, 56, 0),
    (0x01F8, 54, 57, 0), (0x01A4, 55, 58, 0), (0x0160, 56, 59, 0), (0x0125, 57, 60, 0),
    (0x00F6, 58, 61, 0), (0x00CB, 59, 62, 0), (0x00AB, 61, 63, 0), (0x008F, 61, 32, 0),
    (0x5B12, 65, 65, 1), (0x4D04, 80, 66, 0), (0x412C, 81, 67, 0), (0x37D8, 82, 68, 0),
    (0x2FE8, 83, 69, 0), (0x293C, 84, 70, 0), (0x2379, 86, 71, 0), (0x1EDF, 87, 72, 0),
    (0x1AA9, 87, 73, 0), (0x174E, 72, 74, 0), (0x1424, 72, 75, 0), (0x119C, 74, 76, 0),
    (0x0F6B, 74, 77, 0), (0x0D51, 75, 78, 0), (0x0BB6, 77, 79, 0), (0x0A40, 77, 48, 0),
    (0x5832, 80, 81, 1), (0x4D1C, 88, 82, 0), (0x438E, 89, 83, 0), (0x3BDD, 90, 84, 0),
    (0x34EE, 91, 85, 0), (0x2EAE, 92, 86, 0), (0x299A, 93, 87, 0), (0x2516, 86, 71, 0),
    (0x5570, 88, 89, 1), (0x4CA9, 95, 90, 0), (0x44D9, 96, 91, 0), (0x3E22, 97, 92, 0),
    (0x3824, 99, 93, 0), (0x32B4, 99, 94, 0), (0x2E17, 93, 86, 0), (0x56A8, 95, 96, 1),
    (0x4F46, 101, 97, 0), (0x47E5, 102, 98, 0), (0x41CF, 103, 99, 0), (0x3C3D, 104, 100, 0),
    (0x375E, 99, 93, 0), (0x5231, 105, 102, 0), (0x4C0F, 106, 103, 0), (0x4639, 107, 104, 0),
    (0x415E, 103, 99, 0), (0x5627, 105, 106, 1), (0x50E7, 108, 107, 0), (0x4B85, 109, 103, 0),
    (0x5597, 110, 109, 0), (0x504F, 111, 107, 0), (0x5A10, 110, 111, 1), (0x5522, 112, 109, 0),
    (0x59EB, 112, 111, 1), (0x5A1D, 113, 113, 0),
]

ZIGZAG = []  # natural (row-major) index of zigzag position k
for s in range(15):
    diag = [(i, s - i) for i in range(s + 1) if i < 8 and s - i < 8]
    ZIGZAG += [r * 8 + c for r, c in (diag if s % 2 else diag[::-1])]

_C = np.array([[round(4096 * (math.sqrt(0.5) if u == 0 else 1.0) * math.cos((2 * x + 1) * u * math.pi / 16) / 2)
                for x in range(8)] for u in range(8)], np.int64)


def qtable(base, slope):
    """A quantisation table in zigzag order: base + slope * (u + v)."""
    nat = [base + slope * (i // 8 + i % 8) for i in range(64)]
    return [nat[ZIGZAG[k]] for k in range(64)]


def fdct_blocks(plane, shift, qt):
    """Quantised DCT coefficients (zigzag order) of every 8x8 block of `plane` (int, dimensions
    multiples of 8): exact integer arithmetic, rounded half away from zero."""
    h, w = plane.shape
    b = (plane.astype(np.int64) - shift).reshape(h // 8, 8, w // 8, 8).transpose(0, 2, 1, 3)
    f = np.einsum("ux,abxy,vy->abuv", _C, b, _C, optimize=False)  # integer: exact
    q = np.array([qt[ZIGZAG.index(i)] for i in range(64)], np.int64).reshape(8, 8) << 24
    out = np.sign(f) * ((np.abs(f) + q // 2) // q)
    return out.reshape(h // 8, w // 8, 64)[:, :, ZIGZAG]


def pad_to(plane, h, w):
    return np.pad(plane, ((0, h - plane.shape[0]), (0, w - plane.shape[1])), mode="edge")


def box(plane, fy, fx):
    """Integer mean over fy x fx cells (edge-padded), rounded half up."""
    h, w = plane.shape
    hh, ww = -(-h // fy), -(-w // fx)
    p = pad_to(plane, hh * fy, ww * fx).astype(np.int64).reshape(hh, fy, ww, fx).sum(axis=(1, 3))
    return (p + fy * fx // 2) // (fy * fx)


class Frame:
    """Components and their blocks for a DCT frame: `planes` at full resolution, sampling (h, v)."""

    def __init__(self, width, height, planes, sampling, qts, tq, precision=8, ids=None):
        self.width, self.height, self.precision = width, height, precision
        self.hmax = max(h for h, _ in sampling)
        self.vmax = max(v for _, v in sampling)
        self.mcux = -(-width // (8 * self.hmax))
        self.mcuy = -(-height // (8 * self.vmax))
        self.ids = ids or list(range(1, len(planes) + 1))
        self.sampling, self.tq, self.qts = sampling, tq, qts
        self.blocks = []
        for p, (h, v), t in zip(planes, sampling, tq):
            sub = box(p, self.vmax // v, self.hmax // h)
            full = pad_to(sub, self.mcuy * v * 8, self.mcux * h * 8)
            self.blocks.append(fdct_blocks(full, 1 << (precision - 1), qts[t]))

    def comp_blocks(self, c):
        """Block rows x cols of component c in a non-interleaved scan (not padded to the MCU)."""
        h, v = self.sampling[c]
        cw = -(-self.width * h // self.hmax)
        ch = -(-self.height * v // self.vmax)
        return -(-ch // 8), -(-cw // 8)

    def mcus(self, comps):
        """Per MCU of a scan over `comps`: the list of (component, block) in coding order."""
        if len(comps) == 1:
            c = comps[0]
            rows, cols = self.comp_blocks(c)
            return [[(c, self.blocks[c][y, x])] for y in range(rows) for x in range(cols)]
        out = []
        for my in range(self.mcuy):
            for mx in range(self.mcux):
                m = []
                for c in comps:
                    h, v = self.sampling[c]
                    for by in range(v):
                        for bx in range(h):
                            m.append((c, self.blocks[c][my * v + by, mx * h + bx]))
                out.append(m)
        return out


def segment(marker, body):
    return struct.pack(">BBH", 0xFF, marker, len(body) + 2) + body


def sof(marker, frame_or_dims, comps):
    """comps: (id, h, v, tq) per component."""
    p, w, h = frame_or_dims
    body = struct.pack(">BHHB", p, h, w, len(comps))
    for cid, hs, vs, t in comps:
        body += struct.pack(">BBB", cid, (hs << 4) | vs, t)
    return segment(marker, body)


def dqt(qts, precision16=False):
    body = b""
    for t, q in sorted(qts.items()):
        if precision16:
            body += bytes([0x10 | t]) + struct.pack(">64H", *q)
        else:
            body += bytes([t]) + bytes(q)
    return segment(0xDB, body)


def sos(ids_tables, ss, se, ah, al):
    body = bytes([len(ids_tables)])
    for cid, td, ta in ids_tables:
        body += bytes([cid, (td << 4) | ta])
    return segment(0xDA, body + bytes([ss, se, (ah << 4) | al]))


def app14_adobe(transform):
    return segment(0xEE, b"Adobe" + struct.pack(">HHHB", 100, 0, 0, transform))


def jfif():
    return segment(0xE0, b"JFIF\0" + struct.pack(">BBBHHBB", 1, 1, 0, 1, 1, 0, 0))


# ---------------------------------------------------------------------------------------------
# Huffman


class BitWriter:
    def __init__(self):
        self.out = bytearray()
        self.acc = 0
        self.n = 0

    def put(self, code, length):
        self.acc = (self.acc << length) | code
        self.n += length
        while self.n >= 8:
            byte = (self.acc >> (self.n - 8)) & 0xFF
            self.out.append(byte)
            if byte == 0xFF:
                self.out.append(0)
            self.n -= 8
            self.acc &= (1 << self.n) - 1

    def flush(self):
        if self.n:
            self.put((1 << (8 - self.n)) - 1, 8 - self.n)


def magnitude(v):
    """(category, extra bits) of a difference or coefficient (T.81 F.1.2.1)."""
    s = abs(v).bit_length()
    return s, (v if v >= 0 else v + (1 << s) - 1)


def huffman_table(symbols):
    """Codes of one length for the used symbols (never all ones): {symbol: (code, length)}, DHT body."""
    syms = sorted(set(symbols)) or [0]
    length = max(1, len(syms).bit_length())  # 2^length > len(syms)
    codes = {s: (i, length) for i, s in enumerate(syms)}
    counts = [0] * 16
    counts[length - 1] = len(syms)
    return codes, bytes(counts) + bytes(syms)


def _block_symbols(block, pred):
    """Huffman symbols (and bits) of one sequential block: DC difference, AC run/size, EOB."""
    dc = [(magnitude(int(block[0]) - pred))]
    ac = []
    run = 0
    last = max([k for k in range(1, 64) if block[k]] or [0])
    for k in range(1, last + 1):
        v = int(block[k])
        if v == 0:
            run += 1
            continue
        while run > 15:
            ac.append((0xF0, 0, 0))
            run -= 16
        s, bits = magnitude(v)
        ac.append(((run << 4) | s, s, bits))
        run = 0
    if last < 63:
        ac.append((0x00, 0, 0))
    return dc, ac


def huffman_sequential(frame, restart=0):
    """One interleaved Huffman scan over all components: DHT segments, SOS and entropy data."""
    comps = list(range(len(frame.blocks)))
    mcus = frame.mcus(comps)
    ncls = len(set(frame.tq))
    table_of = [0 if c == 0 else min(1, ncls - 1) for c in comps]
    # pass 1: symbols per table
    dc_syms, ac_syms = {0: [], 1: []}, {0: [], 1: []}
    coded = []
    pred = [0] * len(comps)
    for i, m in enumerate(mcus):
        if restart and i % restart == 0:
            pred = [0] * len(comps)
        row = []
        for c, b in m:
            dc, ac = _block_symbols(b, pred[c])
            pred[c] = int(b[0])
            t = table_of[c]
            dc_syms[t].append(dc[0][0])
            ac_syms[t] += [a[0] for a in ac]
            row.append((t, dc[0], ac))
        coded.append(row)
    tables = sorted(set(table_of))
    dct = {t: huffman_table(dc_syms[t]) for t in tables}
    act = {t: huffman_table(ac_syms[t]) for t in tables}
    dht = b""
    for t in tables:
        dht += segment(0xC4, bytes([0x00 | t]) + dct[t][1])
        dht += segment(0xC4, bytes([0x10 | t]) + act[t][1])
    bw = BitWriter()
    for i, row in enumerate(coded):
        if restart and i and i % restart == 0:
            bw.flush()
            bw.out += bytes([0xFF, 0xD0 + ((i // restart - 1) % 8)])
        for t, (s, bits), ac in row:
            code, n = dct[t][0][s]
            bw.put(code, n)
            bw.put(bits, s)
            for sym, size, abits in ac:
                code, n = act[t][0][sym]
                bw.put(code, n)
                bw.put(abits, size)
    bw.flush()
    scan = sos([(frame.ids[c], table_of[c], table_of[c]) for c in comps], 0, 63, 0, 0)
    return dht + scan + bytes(bw.out)


def dct_jpeg(frame, marker=0xC0, restart=0, app=b"", coding="huffman", progressive_bands=None):
    comps = [(frame.ids[c], h, v, t) for c, ((h, v), t) in enumerate(zip(frame.sampling, frame.tq))]
    out = b"\xff\xd8" + app + dqt({t: frame.qts[t] for t in set(frame.tq)})
    out += sof(marker, (frame.precision, frame.width, frame.height), comps)
    if restart:
        out += segment(0xDD, struct.pack(">H", restart))
    if coding == "huffman":
        out += huffman_sequential(frame, restart)
    elif progressive_bands:
        out += arith_progressive(frame, progressive_bands)
    else:
        out += arith_sequential(frame, restart)
    return out + b"\xff\xd9"


# ---------------------------------------------------------------------------------------------
# Arithmetic coding (QM-coder)


class ArithEncoder:
    def __init__(self):
        self.out = bytearray()
        self.a, self.c, self.ct = 0x10000, 0, 11
        self.sc, self.zc, self.buffer = 0, 0, -1

    def _emit(self, b):
        self.out.append(b)

    def _flush_zeros(self):
        while self.zc:
            self._emit(0)
            self.zc -= 1

    def encode(self, st, idx, val):
        """Code decision `val` with the statistics bin st[idx] (state | MPS << 7)."""
        sv = st[idx]
        qe, nlps, nmps, switch = QE[sv & 0x7F]
        mps = sv >> 7
        self.a -= qe
        if val != mps:  # LPS
            if self.a >= qe:
                self.c += self.a
                self.a = qe
            st[idx] = ((mps ^ switch) << 7) | nlps
        else:  # MPS
            if self.a >= 0x8000:
                return
            if self.a < qe:
                self.c += self.a
                self.a = qe
            st[idx] = (mps << 7) | nmps
        while True:  # renormalise
            self.a <<= 1
            self.c <<= 1
            self.ct -= 1
            if self.ct == 0:
                self._byte_out()
                self.c &= 0x7FFFF
                self.ct += 8
            if self.a >= 0x8000:
                break

    def _byte_out(self):
        temp = self.c >> 19
        if temp > 0xFF:  # carry into the bytes held back
            if self.buffer >= 0:
                self._flush_zeros()
                self._emit(self.buffer + 1)
                if self.buffer + 1 == 0xFF:
                    self._emit(0)
            self.zc += self.sc  # stacked 0xFF bytes became 0x00
            self.sc = 0
            self.buffer = temp & 0xFF
        elif temp == 0xFF:
            self.sc += 1
        else:
            if self.buffer == 0:
                self.zc += 1
            elif self.buffer >= 0:
                self._flush_zeros()
                self._emit(self.buffer)
            if self.sc:
                self._flush_zeros()
                while self.sc:
                    self._emit(0xFF)
                    self._emit(0)
                    self.sc -= 1
            self.buffer = temp & 0xFF

    def finish(self):
        """T.81 D.1.8: the value in the final interval with the most trailing zero bits."""
        temp = (self.a - 1 + self.c) & 0xFFFF0000
        self.c = temp + 0x8000 if temp < self.c else temp
        self.c <<= self.ct
        if self.c & 0xF8000000:
            if self.buffer >= 0:
                self._flush_zeros()
                self._emit(self.buffer + 1)
                if self.buffer + 1 == 0xFF:
                    self._emit(0)
            self.zc += self.sc
            self.sc = 0
        else:
            if self.buffer == 0:
                self.zc += 1
            elif self.buffer >= 0:
                self._flush_zeros()
                self._emit(self.buffer)
            if self.sc:
                self._flush_zeros()
                while self.sc:
                    self._emit(0xFF)
                    self._emit(0)
                    self.sc -= 1
        if self.c & 0x7FFF800:
            self._flush_zeros()
            b = (self.c >> 19) & 0xFF
            self._emit(b)
            if b == 0xFF:
                self._emit(0)
            if self.c & 0x7F800:
                b = (self.c >> 11) & 0xFF
                self._emit(b)
                if b == 0xFF:
                    self._emit(0)
        return bytes(self.out)


FIXED = [113]  # the sign bin: state 113 never changes


class ArithModels:
    def __init__(self, ncomp):
        self.reset(ncomp)

    def reset(self, ncomp):
        self.dc = {t: [0] * 64 for t in (0, 1)}
        self.ac = {t: [0] * 256 for t in (0, 1)}
        self.dc_context = [0] * ncomp
        self.pred = [0] * ncomp


def arith_dc(enc, models, c, t, diff):
    st = models.dc[t]
    s0 = models.dc_context[c]
    if diff == 0:
        enc.encode(st, s0, 0)
        models.dc_context[c] = 0
        return
    enc.encode(st, s0, 1)
    if diff > 0:
        enc.encode(st, s0 + 1, 0)
        idx = s0 + 2
        models.dc_context[c] = 4
    else:
        enc.encode(st, s0 + 1, 1)
        idx = s0 + 3
        models.dc_context[c] = 8
    v = abs(diff) - 1
    m = 0
    if v:
        enc.encode(st, idx, 1)
        m = 1
        v2 = v
        idx = 20
        v2 >>= 1
        while v2:
            enc.encode(st, idx, 1)
            m <<= 1
            idx += 1
            v2 >>= 1
    enc.encode(st, idx, 0)
    # conditioning: L = 0, U = 1
    if m < ((1 << 0) >> 1):
        models.dc_context[c] = 0
    elif m > ((1 << 1) >> 1):
        models.dc_context[c] += 8
    idx += 14
    m >>= 1
    while m:
        enc.encode(st, idx, 1 if (m & v) else 0)
        m >>= 1


def arith_ac(enc, models, t, block, ss, se, kx=5):
    st = models.ac[t]
    ke = max([k for k in range(ss, se + 1) if block[k]] or [ss - 1])
    k = ss
    while k <= ke:
        idx = 3 * (k - 1)
        enc.encode(st, idx, 0)  # not EOB
        while int(block[k]) == 0:
            enc.encode(st, idx + 1, 0)
            idx += 3
            k += 1
        enc.encode(st, idx + 1, 1)
        v = int(block[k])
        enc.encode(FIXED, 0, 0 if v > 0 else 1)
        v = abs(v)
        idx += 2
        m = 0
        v -= 1
        if v:
            enc.encode(st, idx, 1)
            m = 1
            v2 = v >> 1
            if v2:
                enc.encode(st, idx, 1)
                m <<= 1
                idx = 189 if k <= kx else 217
                v2 >>= 1
                while v2:
                    enc.encode(st, idx, 1)
                    m <<= 1
                    idx += 1
                    v2 >>= 1
        enc.encode(st, idx, 0)
        idx += 14
        m >>= 1
        while m:
            enc.encode(st, idx, 1 if (m & v) else 0)
            m >>= 1
        k += 1
    if k <= se:
        enc.encode(st, 3 * (k - 1), 1)  # EOB


def _arith_scan(frame, comps, ss, se, restart, dc, ac):
    mcus = frame.mcus(comps)
    ncls = len(set(frame.tq))
    table_of = [0 if c == 0 else min(1, ncls - 1) for c in range(len(frame.blocks))]
    models = ArithModels(len(frame.blocks))
    enc = ArithEncoder()
    data = b""
    for i, m in enumerate(mcus):
        if restart and i and i % restart == 0:
            data += enc.finish() + bytes([0xFF, 0xD0 + ((i // restart - 1) % 8)])
            enc = ArithEncoder()
            models.reset(len(frame.blocks))
        for c, b in m:
            t = table_of[c]
            if dc:
                arith_dc(enc, models, c, t, int(b[0]) - models.pred[c])
                models.pred[c] = int(b[0])
            if ac:
                arith_ac(enc, models, t, b, max(ss, 1), se)
    data += enc.finish()
    return sos([(frame.ids[c], table_of[c], table_of[c]) for c in comps], ss, se, 0, 0) + data


def arith_sequential(frame, restart=0):
    return _arith_scan(frame, list(range(len(frame.blocks))), 0, 63, restart, True, True)


def arith_progressive(frame, bands):
    """Spectral selection only (Ah = Al = 0): an interleaved DC scan, then one scan per
    component and AC band."""
    out = _arith_scan(frame, list(range(len(frame.blocks))), 0, 0, 0, True, False)
    for c in range(len(frame.blocks)):
        for ss, se in bands:
            out += _arith_scan(frame, [c], ss, se, 0, False, True)
    return out


# ---------------------------------------------------------------------------------------------
# Lossless (SOF3, Huffman)


def lossless_jpeg(planes, precision, predictor=1, ids=None, app=b""):
    """Lossless JPEG, all components 1x1 and interleaved, point transform 0."""
    h, w = planes[0].shape
    ids = ids or list(range(1, len(planes) + 1))
    diffs = []
    for p in planes:
        x = p.astype(np.int64)
        pred = np.zeros_like(x)
        ra = np.zeros_like(x)
        rb = np.zeros_like(x)
        rc = np.zeros_like(x)
        ra[:, 1:] = x[:, :-1]
        rb[1:, :] = x[:-1, :]
        rc[1:, 1:] = x[:-1, :-1]
        pred = {1: ra, 2: rb, 3: rc, 4: ra + rb - rc, 5: ra + ((rb - rc) >> 1), 6: rb + ((ra - rc) >> 1),
                7: (ra + rb) >> 1}[predictor].copy()
        pred[0, :] = ra[0, :]
        pred[:, 0] = rb[:, 0]
        pred[0, 0] = 1 << (precision - 1)
        d = (x - pred) % 65536
        d = np.where(d >= 32768, d - 65536, d)
        diffs.append(d)
    syms = []
    for y in range(h):
        for x in range(w):
            for d in diffs:
                v = int(d[y, x])
                syms.append(16 if v == -32768 else magnitude(v)[0])
    codes, dht_body = huffman_table(syms)
    bw = BitWriter()
    i = 0
    for y in range(h):
        for x in range(w):
            for d in diffs:
                v = int(d[y, x])
                s = syms[i]
                i += 1
                bw.put(*codes[s])
                if s and s < 16:
                    bw.put(magnitude(v)[1], s)
    bw.flush()
    out = b"\xff\xd8" + app + sof(0xC3, (precision, w, h), [(cid, 1, 1, 0) for cid in ids])
    out += segment(0xC4, b"\x00" + dht_body)
    out += sos([(cid, 0, 0) for cid in ids], predictor, 0, 0, 0)
    return out + bytes(bw.out) + b"\xff\xd9"


# ---------------------------------------------------------------------------------------------


def ycbcr(bgr):
    """JFIF YCbCr in 16-bit fixed point, rounded, clamped."""
    b, g, r = (bgr[..., i].astype(np.int64) for i in range(3))
    y = (19595 * r + 38470 * g + 7471 * b + 32768) >> 16
    cb = ((-11059 * r - 21709 * g + 32768 * b + 32768) >> 16) + 128
    cr = ((32768 * r - 27439 * g - 5329 * b + 32768) >> 16) + 128
    return [np.clip(p, 0, 255) for p in (y, cb, cr)]


def unsupported_files(photo):
    """(file name, bytes, note) of every hand-written JPEG. `photo(w, h, seed)` gives BGR content."""
    out = []
    img = photo(35, 21, 1)
    y, cb, cr = ycbcr(img)
    qa = {0: qtable(4, 1), 1: qtable(6, 2)}
    s420 = [(2, 2), (1, 1), (1, 1)]

    out.append(("arith_sof9_gray_35x21.jpg", dct_jpeg(Frame(35, 21, [y], [(1, 1)], qa, [0]), 0xC9, app=jfif(),
                                                        coding="arith"),
                "SOF9: extended sequential DCT, arithmetic coding, 8-bit gray"))
    out.append(("arith_sof9_420_35x21.jpg", dct_jpeg(Frame(35, 21, [y, cb, cr], s420, qa, [0, 1, 1]), 0xC9,
                                                      app=jfif(), coding="arith"),
                "SOF9: arithmetic coding, YCbCr 4:2:0"))
    out.append(("arith_sof9_420_rst2_35x21.jpg", dct_jpeg(Frame(35, 21, [y, cb, cr], s420, qa, [0, 1, 1]), 0xC9,
                                                           restart=2, app=jfif(), coding="arith"),
                "SOF9: arithmetic coding, YCbCr 4:2:0, restart interval 2"))
    out.append(("arith_sof10_444_35x21.jpg", dct_jpeg(Frame(35, 21, [y, cb, cr], [(1, 1)] * 3, qa, [0, 1, 1]),
                                                       0xCA, app=jfif(), coding="arith",
                                                       progressive_bands=[(1, 5), (6, 63)]),
                "SOF10: progressive DCT, arithmetic coding (spectral selection: DC, AC 1-5, AC 6-63), YCbCr 4:4:4"))
    # 12-bit
    rng = np.random.Generator(np.random.PCG64(35001))
    y12 = y * 16 + rng.integers(0, 16, y.shape)
    q12 = {0: qtable(8, 4), 1: qtable(16, 6)}
    out.append(("sof1_12bit_gray_35x21.jpg", dct_jpeg(Frame(35, 21, [y12], [(1, 1)], q12, [0], precision=12), 0xC1,
                                                       app=jfif()),
                "SOF1: extended sequential DCT, Huffman, 12-bit gray"))
    out.append(("sof1_12bit_420_35x21.jpg", dct_jpeg(Frame(35, 21, [y12, cb * 16 + 8, cr * 16 + 8], s420, q12,
                                                           [0, 1, 1], precision=12), 0xC1, app=jfif()),
                "SOF1: extended sequential DCT, Huffman, 12-bit YCbCr 4:2:0"))
    # lossless
    out.append(("sof3_lossless_gray8_35x21.jpg", lossless_jpeg([y], 8, 1, app=jfif()),
                "SOF3: lossless, Huffman, 8-bit gray, predictor 1"))
    out.append(("sof3_lossless_gray8_pred7_35x21.jpg", lossless_jpeg([y], 8, 7, app=jfif()),
                "SOF3: lossless, Huffman, 8-bit gray, predictor 7"))
    out.append(("sof3_lossless_ycbcr8_35x21.jpg", lossless_jpeg([y, cb, cr], 8, 4, app=jfif()),
                "SOF3: lossless, Huffman, 8-bit 3 components (JFIF: YCbCr), predictor 4"))
    out.append(("sof3_lossless_rgb8_ids_35x21.jpg", lossless_jpeg([img[..., 2], img[..., 1], img[..., 0]], 8, 1,
                                                                  ids=[82, 71, 66]),
                "SOF3: lossless, Huffman, 8-bit RGB (component ids 'R', 'G', 'B'), predictor 1"))
    out.append(("sof3_lossless_gray16_35x21.jpg", lossless_jpeg([y * 257], 16, 1),
                "SOF3: lossless, Huffman, 16-bit gray"))
    out.append(("sof3_lossless_gray12_35x21.jpg", lossless_jpeg([y12], 12, 1),
                "SOF3: lossless, Huffman, 12-bit gray"))
    # 4 components and RGB
    b, g, r = (img[..., i].astype(np.int64) for i in range(3))
    k_ink = np.minimum(np.minimum(255 - r, 255 - g), 255 - b) // 2
    inks = [255 - r - k_ink, 255 - g - k_ink, 255 - b - k_ink, k_ink]
    stored = [255 - v for v in inks]  # Adobe (Photoshop) CMYK JPEGs store inverted values
    q4 = {0: qtable(4, 1), 1: qtable(6, 2)}
    out.append(("adobe_cmyk_35x21.jpg", dct_jpeg(Frame(35, 21, stored, [(1, 1)] * 4, q4, [0, 0, 0, 0]), 0xC0,
                                                  app=app14_adobe(0)),
                "SOF0, 4 components, Adobe APP14 transform 0 (CMYK, inverted as Photoshop writes it)"))
    yk = ycbcr(np.dstack([255 - stored[2], 255 - stored[1], 255 - stored[0]]))
    out.append(("adobe_ycck_35x21.jpg", dct_jpeg(Frame(35, 21, yk + [stored[3]], [(2, 2), (1, 1), (1, 1), (2, 2)],
                                                       q4, [0, 1, 1, 0]), 0xC0, app=app14_adobe(2)),
                "SOF0, 4 components, Adobe APP14 transform 2 (YCCK), sampling 2x2,1x1,1x1,2x2"))
    rgb = [r, g, b]
    out.append(("adobe_rgb_35x21.jpg", dct_jpeg(Frame(35, 21, rgb, [(1, 1)] * 3, qa, [0, 0, 0]), 0xC0,
                                                 app=app14_adobe(0)),
                "SOF0, 3 components, Adobe APP14 transform 0: RGB, no colour transform"))
    out.append(("rgb_ids_35x21.jpg", dct_jpeg(Frame(35, 21, rgb, [(1, 1)] * 3, qa, [0, 0, 0], ids=[82, 71, 66]), 0xC0),
                "SOF0, 3 components with ids 'R', 'G', 'B', no JFIF / Adobe marker: RGB"))
    out.append(("sof1_8bit_420_35x21.jpg", dct_jpeg(Frame(35, 21, [y, cb, cr], s420, qa, [0, 1, 1]), 0xC1, app=jfif()),
                "SOF1: extended sequential DCT, Huffman, 8-bit YCbCr 4:2:0 (decodes like baseline)"))
    out.append(("sof0_huffman_check_35x21.jpg", dct_jpeg(Frame(35, 21, [y, cb, cr], s420, qa, [0, 1, 1]), 0xC0,
                                                          app=jfif()),
                "SOF0 written by this module: the same frame as the SOF1 and SOF9 4:2:0 files, baseline"))
    return out
