//! Huffman entropy decoding of sequential and progressive scans into quantised DCT coefficients
//! (T.81 annexes F and G), with libjpeg-turbo's behaviour on the edges of the standard
//! (jdhuff.c, jdphuff.c): data that runs out, or runs into a marker, reads as zero bits; a code
//! longer than 16 bits decodes as symbol 0 after 17 bits; a coefficient index past 63 lands on
//! the guard entries of the natural-order table; the DC predictor is an `int` and each stored
//! coefficient a 16-bit `JCOEF`.

use super::JpegError;
use super::markers::{HuffmanSpec, NATURAL_ORDER, ScanHeader};

/// Bits looked up in one step; longer codes take the canonical slow path.
const LOOKAHEAD: u32 = 9;

/// Bits of the combined lookup (`Huffman::fast`): a code and the magnitude bits after it.
const FAST_BITS: u32 = 10;
/// `Huffman::fast` entry flag: the entry includes the magnitude bits and their signed value.
const FAST_VALUE: u32 = 1 << 5;

/// A Huffman decoding table (canonical codes, T.81 annex C).
#[derive(Debug, Clone)]
pub(crate) struct Huffman {
    /// `(length << 8) | symbol` for each `LOOKAHEAD`-bit prefix whose code is that short; 0 when
    /// the code is longer.
    lookup: Box<[u16; 1 << LOOKAHEAD]>,
    /// For each `FAST_BITS`-bit prefix: bits 0–4 the length to consume (0: take the other
    /// paths), bit 5 `FAST_VALUE`, bits 8–15 the symbol, bits 16–31 the signed value of the
    /// symbol's magnitude bits when they fit in the prefix too (`RECEIVE` + `EXTEND` done at
    /// table time, as libjpeg-turbo's fast path does per lookup).
    fast: Box<[u32; 1 << FAST_BITS]>,
    /// Largest code of each length 1–16 (index = length), -1 when there is none.
    maxcode: [i32; 18],
    /// `symbols[valoffset[l] + code]` is the symbol of a code of length `l`.
    valoffset: [i32; 17],
    symbols: Vec<u8>,
}

impl Huffman {
    /// A table without codes: every lookup takes the slow path and yields symbol 0.
    fn empty() -> Self {
        let mut maxcode = [-1i32; 18];
        maxcode[17] = i32::MAX;
        Huffman {
            lookup: Box::new([0; 1 << LOOKAHEAD]),
            fast: Box::new([0; 1 << FAST_BITS]),
            maxcode,
            valoffset: [0; 17],
            symbols: Vec::new(),
        }
    }

    /// Builds the table, rejecting code sets that do not fit their lengths (jdhuff.c
    /// `jpeg_make_d_derived_tbl`: "Bogus Huffman table definition").
    pub(crate) fn new(spec: &HuffmanSpec, dc: bool) -> Result<Self, JpegError> {
        // DC symbols are magnitude categories; libjpeg refuses any above 15.
        if dc && spec.symbols.iter().any(|&s| s > 15) {
            return Err(JpegError::Corrupt("bad DC Huffman table".into()));
        }
        let mut maxcode = [-1i32; 18];
        let mut valoffset = [0i32; 17];
        let mut lookup = Box::new([0u16; 1 << LOOKAHEAD]);
        let mut fast = Box::new([0u32; 1 << FAST_BITS]);
        let mut code: i32 = 0;
        let mut k: i32 = 0;
        let last_len = (1..=16)
            .rev()
            .find(|&l| spec.counts[l - 1] > 0)
            .unwrap_or(0);
        for len in 1..=last_len {
            let count = i32::from(spec.counts[len - 1]);
            // One past the last code of this length must still fit in `len` bits: no code is
            // all ones (jdhuff.c `jpeg_make_d_derived_tbl`, "Bogus Huffman table definition").
            if code + count >= (1 << len) {
                return Err(JpegError::Corrupt("bad Huffman table".into()));
            }
            if count > 0 {
                valoffset[len] = k - code;
                for i in 0..count {
                    let c = code + i;
                    let symbol = spec.symbols[(k + i) as usize];
                    if len as u32 <= LOOKAHEAD {
                        let shift = LOOKAHEAD - len as u32;
                        let first = (c as usize) << shift;
                        let entry = (len as u16) << 8 | u16::from(symbol);
                        for slot in &mut lookup[first..first + (1 << shift)] {
                            *slot = entry;
                        }
                    }
                    if len as u32 <= FAST_BITS {
                        let shift = FAST_BITS - len as u32;
                        let first = (c as usize) << shift;
                        let size = u32::from(symbol & 15);
                        for (j, slot) in fast[first..first + (1 << shift)].iter_mut().enumerate() {
                            *slot = if size == 0 || len as u32 + size > FAST_BITS {
                                // The code only (EOB, ZRL, or magnitude bits beyond the prefix).
                                len as u32 | u32::from(symbol) << 8
                            } else {
                                let bits = (j as u32) >> (shift - size);
                                let v = extend(bits as i32, size);
                                (len as u32 + size)
                                    | FAST_VALUE
                                    | u32::from(symbol) << 8
                                    | (v as u32) << 16
                            };
                        }
                    }
                }
                code += count;
                k += count;
                maxcode[len] = code - 1;
            }
            code <<= 1;
        }
        maxcode[17] = i32::MAX; // sentinel: the slow path stops after 17 bits
        Ok(Huffman {
            lookup,
            fast,
            maxcode,
            valoffset,
            symbols: spec.symbols.clone(),
        })
    }
}

/// The entropy-coded segment reader: a 64-bit left-aligned bit buffer over the bytes, with
/// `FF 00` unstuffed. At a marker (or the end of the data) it stops consuming and supplies zero
/// bits, as libjpeg's `jpeg_fill_bit_buffer` does.
pub(crate) struct BitReader<'a> {
    data: &'a [u8],
    /// Next byte to read.
    pub(crate) pos: usize,
    acc: u64,
    nbits: u32,
    /// Zero bits appended after the data ended (at the bottom of the buffer): when fewer bits
    /// than this remain, a padding bit has been consumed.
    pad: u32,
    /// A marker (or the end of the data) was reached; `pos` is at its first `FF`.
    at_marker: bool,
    /// A padding bit was consumed: the data ran out (libjpeg's `insufficient_data`).
    pub(crate) insufficient: bool,
}

impl<'a> BitReader<'a> {
    pub(crate) fn new(data: &'a [u8], pos: usize) -> Self {
        BitReader {
            data,
            pos,
            acc: 0,
            nbits: 0,
            pad: 0,
            at_marker: false,
            insufficient: false,
        }
    }

    /// Tops the buffer up to at least 57 bits.
    #[inline(always)]
    fn fill(&mut self) {
        // Fast path: eight plain bytes at once when none of them is FF.
        if !self.at_marker
            && self.nbits <= 32
            && let Some(chunk) = self.data.get(self.pos..self.pos + 4)
        {
            {
                let word = u32::from_be_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]);
                // No byte equal to FF: (~word) has no zero byte.
                let inv = !word;
                if (inv.wrapping_sub(0x0101_0101) & !inv & 0x8080_8080) == 0 {
                    self.acc |= u64::from(word) << (32 - self.nbits);
                    self.nbits += 32;
                    self.pos += 4;
                }
            }
        }
        while self.nbits <= 56 {
            let mut byte = 0u8;
            if !self.at_marker {
                match self.data.get(self.pos) {
                    None => self.at_marker = true,
                    Some(&b) if b != 0xFF => {
                        byte = b;
                        self.pos += 1;
                    }
                    Some(_) => {
                        // FF: fill bytes (more FFs) then 00 (a stuffed FF) or a marker.
                        let mut q = self.pos + 1;
                        while self.data.get(q) == Some(&0xFF) {
                            q += 1;
                        }
                        if self.data.get(q) == Some(&0) {
                            byte = 0xFF;
                            self.pos = q + 1;
                        } else {
                            self.at_marker = true;
                        }
                    }
                }
            }
            if self.at_marker {
                self.pad += 8;
            }
            self.acc |= u64::from(byte) << (56 - self.nbits);
            self.nbits += 8;
        }
    }

    /// Drops `n` consumed bits.
    #[inline(always)]
    fn consume(&mut self, n: u32) {
        self.acc <<= n;
        self.nbits -= n;
    }

    /// Records whether a padding bit was consumed (libjpeg sets `insufficient_data` at that
    /// moment; the rest of the MCU reads zeros either way, so checking after each MCU is the
    /// same).
    #[inline(always)]
    pub(crate) fn check_data_left(&mut self) {
        if self.pad > self.nbits {
            self.insufficient = true;
            self.pad = self.nbits;
        }
    }

    /// The next `n` (1–16) bits as an unsigned value.
    #[inline(always)]
    fn bits(&mut self, n: u32) -> i32 {
        if self.nbits < n {
            self.fill();
        }
        let v = (self.acc >> (64 - n)) as i32;
        self.consume(n);
        v
    }

    #[inline(always)]
    fn bit(&mut self) -> bool {
        self.bits(1) != 0
    }

    /// Decodes one Huffman symbol.
    #[inline(always)]
    fn decode(&mut self, table: &Huffman) -> u8 {
        if self.nbits < 17 {
            self.fill();
        }
        let entry = table.lookup[(self.acc >> (64 - LOOKAHEAD)) as usize];
        if entry != 0 {
            self.consume(u32::from(entry >> 8));
            return entry as u8;
        }
        self.decode_slow(table)
    }

    /// Decodes a symbol and, for a non-zero magnitude category, its signed value (0 otherwise).
    #[inline(always)]
    fn decode_value(&mut self, table: &Huffman) -> (u8, i32) {
        if self.nbits < 32 {
            self.fill();
        }
        let e = table.fast[(self.acc >> (64 - FAST_BITS)) as usize];
        if e & FAST_VALUE != 0 {
            self.consume(e & 31);
            return ((e >> 8) as u8, (e as i32) >> 16);
        }
        let rs = if e != 0 {
            self.consume(e & 31);
            (e >> 8) as u8
        } else {
            self.decode(table)
        };
        (rs, self.receive_extend(u32::from(rs & 15)))
    }

    /// Consumes a symbol and its magnitude bits, as [`BitReader::decode_value`] does, without
    /// computing the value; returns the symbol.
    #[inline(always)]
    fn skip_value(&mut self, table: &Huffman) -> u8 {
        if self.nbits < 32 {
            self.fill();
        }
        let e = table.fast[(self.acc >> (64 - FAST_BITS)) as usize];
        if e & FAST_VALUE != 0 {
            self.consume(e & 31);
            return (e >> 8) as u8;
        }
        let rs = if e != 0 {
            self.consume(e & 31);
            (e >> 8) as u8
        } else {
            self.decode(table)
        };
        let s = u32::from(rs & 15);
        if s != 0 {
            self.bits(s);
        }
        rs
    }

    #[cold]
    fn decode_slow(&mut self, table: &Huffman) -> u8 {
        let mut len = LOOKAHEAD as usize + 1;
        loop {
            let code = (self.acc >> (64 - len)) as i32;
            if code <= table.maxcode[len] {
                self.consume(len as u32);
                if len > 16 {
                    return 0; // libjpeg: "Corrupt JPEG data: bad Huffman code", symbol 0
                }
                let idx = (table.valoffset[len] + code) as usize;
                return table.symbols.get(idx).copied().unwrap_or(0);
            }
            len += 1;
        }
    }

    /// `RECEIVE(s)` then `EXTEND` (T.81 F.2.2.1): the signed value of `s` magnitude bits.
    #[inline(always)]
    fn receive_extend(&mut self, s: u32) -> i32 {
        if s == 0 {
            return 0;
        }
        let s = s.min(16);
        extend(self.bits(s), s)
    }

    /// Drops the buffered bits and moves past the next marker if it is a restart marker
    /// (libjpeg's `process_restart` / `read_restart_marker`). Returns the marker found.
    pub(crate) fn restart(&mut self) -> Option<u8> {
        self.acc = 0;
        self.nbits = 0;
        self.pad = 0;
        self.at_marker = false;
        let Some((marker, after)) = next_marker(self.data, self.pos) else {
            self.at_marker = true;
            return None;
        };
        if (0xD0..=0xD7).contains(&marker) {
            self.pos = after;
            // Past the restart marker there is data again (unless libjpeg is left against
            // another marker, where the flag stays).
            self.insufficient = false;
        } else {
            // Not a restart marker: leave it for the marker reader; the rest of the scan reads
            // zeros (libjpeg's resynchronisation would do the same for EOI or a new scan).
            self.pos = after - 2;
            self.at_marker = true;
        }
        Some(marker)
    }
}

/// `EXTEND(v, s)` (T.81 figure F.12): magnitude bits `v` of category `s` (1–16) as a signed
/// value; branch-free (values below 2^(s−1) are negative).
#[inline(always)]
fn extend(v: i32, s: u32) -> i32 {
    let negative = ((v - (1 << (s - 1))) >> 31) & ((-1i32 << s) + 1);
    v + negative
}

/// The next marker at or after `pos`: skips garbage and fill bytes as libjpeg's `next_marker`
/// does; returns the marker code and the position after it.
pub(crate) fn next_marker(data: &[u8], mut pos: usize) -> Option<(u8, usize)> {
    loop {
        while *data.get(pos)? != 0xFF {
            pos += 1;
        }
        while *data.get(pos)? == 0xFF {
            pos += 1;
        }
        let code = *data.get(pos)?;
        pos += 1;
        if code != 0 {
            return Some((code, pos));
        }
    }
}

/// The coefficients of one component: rows of `blocks_w` blocks of 64, in natural order,
/// starting at block row `first_row` (0 for the whole image; the current MCU row's first block
/// row when only one MCU row is held).
pub(crate) struct Coefficients {
    /// Progressive files: per block, the highest zig-zag index holding a non-zero AC
    /// coefficient so far (0: none), so that refinement passes over end-of-band runs stop
    /// there (the coefficients after it are zero and get no correction bits).
    pub(crate) last: Vec<u8>,
    /// Stands in for `last` in sequential files.
    pub(crate) scratch_last: u8,
    pub(crate) blocks_w: usize,
    pub(crate) first_row: usize,
    pub(crate) data: Vec<i16>,
}

impl Coefficients {
    #[inline(always)]
    fn block(&mut self, bx: usize, by: usize) -> (&mut [i16; 64], &mut u8) {
        let n = (by - self.first_row) * self.blocks_w + bx;
        let block = (&mut self.data[n * 64..n * 64 + 64])
            .try_into()
            .expect("64 coefficients");
        let last = match self.last.get_mut(n) {
            Some(l) => l,
            None => &mut self.scratch_last,
        };
        (block, last)
    }
}

/// Geometry of a scan: which blocks an MCU holds.
pub(crate) struct ScanLayout {
    /// Per scan component: (frame component index, h, v).
    pub(crate) comps: Vec<(usize, usize, usize)>,
    /// MCUs per row and rows of MCUs.
    pub(crate) mcus_x: usize,
    pub(crate) mcus_y: usize,
    /// One component, one block per MCU (non-interleaved).
    pub(crate) single: bool,
}

/// Tables a scan's components use (`None` where the scan needs none of that class).
pub(crate) struct ScanTables<'t> {
    pub(crate) dc: Vec<Option<&'t Huffman>>,
    pub(crate) ac: Vec<Option<&'t Huffman>>,
}

/// Decodes one scan into `coefs`, calling `row_done` after each row of MCUs; returns the
/// position after the scan's entropy-coded data (at the next marker). Sequential scans have
/// `ss = 0, se = 63, ah = al = 0`.
/// What [`decode_scan`] decodes: the scan header, where its data starts, how its MCUs are laid
/// out and which tables it uses.
pub(crate) struct ScanJob<'a, 't> {
    pub(crate) data: &'a [u8],
    pub(crate) start: usize,
    pub(crate) scan: &'a ScanHeader,
    pub(crate) progressive: bool,
    pub(crate) layout: &'a ScanLayout,
    pub(crate) tables: &'a ScanTables<'t>,
    pub(crate) restart_interval: usize,
    /// Per frame component: the output needs its coefficients. The bits of the others are
    /// consumed without storing anything, and a scan of only such components is not decoded
    /// at all (a luminance-only read of a progressive file skips the chroma AC scans).
    pub(crate) needed: &'a [bool],
}

pub(crate) fn decode_scan(
    job: &ScanJob<'_, '_>,
    coefs: &mut [&mut Coefficients],
    mut row_done: impl FnMut(usize, &mut [&mut Coefficients]),
) -> Result<usize, JpegError> {
    let ScanJob {
        data,
        start,
        scan,
        progressive,
        layout,
        tables,
        restart_interval,
        needed,
    } = *job;
    let mut reader = BitReader::new(data, start);
    let mut pred = [0i32; 4];
    let mut eobrun: u32 = 0;
    let mut restarts_left = restart_interval;
    let kind = if !progressive {
        Kind::Sequential
    } else if scan.ss == 0 {
        if scan.ah == 0 {
            Kind::DcFirst
        } else {
            Kind::DcRefine
        }
    } else if scan.ah == 0 {
        Kind::AcFirst
    } else {
        Kind::AcRefine
    };
    fn need(t: Option<&Huffman>) -> Result<(), JpegError> {
        t.map(|_| ())
            .ok_or_else(|| JpegError::Corrupt("scan uses an undefined Huffman table".into()))
    }
    // Stands in for tables the checks below have proven present (never decoded with).
    let empty = Huffman::empty();
    // Check up front that every table the scan decodes with exists (libjpeg: JERR_NO_HUFF_TABLE).
    for (i, _) in layout.comps.iter().enumerate() {
        match kind {
            Kind::Sequential => {
                need(tables.dc[i])?;
                need(tables.ac[i])?;
            }
            Kind::DcFirst => {
                need(tables.dc[i])?;
            }
            Kind::AcFirst | Kind::AcRefine => {
                need(tables.ac[i])?;
            }
            Kind::DcRefine => {}
        }
    }
    if layout.comps.iter().all(|&(ci, _, _)| !needed[ci]) {
        // Nothing in this scan reaches the output. Its entropy-coded data ends at the first
        // marker that is not a restart marker, wherever the decoding would have stopped (a
        // decoder stops only at markers, and after its last MCU the marker reader skips to
        // that same marker, passing restart markers), so the caller's marker search from
        // `start` lands where it would after decoding.
        return Ok(start);
    }
    for my in 0..layout.mcus_y {
        for mx in 0..layout.mcus_x {
            if restart_interval > 0 {
                if restarts_left == 0 {
                    reader.restart();
                    pred = [0; 4];
                    eobrun = 0;
                    restarts_left = restart_interval;
                }
                restarts_left -= 1;
            }
            // Once the data has run out, libjpeg leaves every further MCU as it is (zero, or
            // what earlier scans stored): "uniform gray for the remainder of the segment".
            if reader.insufficient {
                continue;
            }
            for (i, &(ci, h, v)) in layout.comps.iter().enumerate() {
                let (bh_n, bv_n) = if layout.single { (1, 1) } else { (h, v) };
                if !needed[ci] && !matches!(kind, Kind::AcFirst | Kind::AcRefine) {
                    // An interleaved scan's component the output does not need: consume its
                    // bits, store nothing (the DC predictor only shapes values, not lengths).
                    for _ in 0..bh_n * bv_n {
                        match kind {
                            Kind::Sequential => skip_block_sequential(
                                &mut reader,
                                tables.dc[i].unwrap_or(&empty),
                                tables.ac[i].unwrap_or(&empty),
                            ),
                            Kind::DcFirst => {
                                reader.skip_value(tables.dc[i].unwrap_or(&empty));
                            }
                            _ => {
                                reader.bit();
                            }
                        }
                    }
                    continue;
                }
                for by in 0..bv_n {
                    for bx in 0..bh_n {
                        let (x, y) = if layout.single {
                            (mx, my)
                        } else {
                            (mx * h + bx, my * v + by)
                        };
                        let (block, last) = coefs[ci].block(x, y);
                        match kind {
                            Kind::Sequential => decode_block_sequential(
                                &mut reader,
                                tables.dc[i].unwrap_or(&empty),
                                tables.ac[i].unwrap_or(&empty),
                                &mut pred[i],
                                block,
                            ),
                            Kind::DcFirst => {
                                let t = tables.dc[i].unwrap_or(&empty);
                                let diff = reader.decode_value(t).1;
                                pred[i] = pred[i].wrapping_add(diff);
                                block[0] = (pred[i].wrapping_shl(scan.al)) as i16;
                            }
                            Kind::DcRefine => {
                                if reader.bit() {
                                    block[0] |= (1i32 << scan.al) as i16;
                                }
                            }
                            Kind::AcFirst => decode_ac_first(
                                &mut reader,
                                tables.ac[i].unwrap_or(&empty),
                                scan,
                                &mut eobrun,
                                block,
                                last,
                            ),
                            Kind::AcRefine => decode_ac_refine(
                                &mut reader,
                                tables.ac[i].unwrap_or(&empty),
                                scan,
                                &mut eobrun,
                                block,
                                last,
                            ),
                        }
                    }
                }
            }
            reader.check_data_left();
        }
        row_done(my, coefs);
    }
    Ok(reader.pos)
}

#[derive(Clone, Copy)]
enum Kind {
    Sequential,
    DcFirst,
    DcRefine,
    AcFirst,
    AcRefine,
}

/// One block of a sequential scan (jdhuff.c `decode_mcu`), through the combined lookup where
/// the code and its magnitude bits fit in `FAST_BITS`.
#[inline(always)]
fn decode_block_sequential(
    r: &mut BitReader<'_>,
    dc: &Huffman,
    ac: &Huffman,
    pred: &mut i32,
    block: &mut [i16; 64],
) {
    let diff = r.decode_value(dc).1;
    *pred = pred.wrapping_add(diff);
    block[0] = *pred as i16;
    let mut k = 1usize;
    while k < 64 {
        let (rs, v) = r.decode_value(ac);
        let (run, size) = (usize::from(rs >> 4), rs & 15);
        if size != 0 {
            k += run;
            block[NATURAL_ORDER[k] & 63] = v as i16;
        } else if run != 15 {
            break;
        } else {
            k += 15;
        }
        k += 1;
    }
}

/// Consumes one block of a sequential scan without storing it: the same bits as
/// [`decode_block_sequential`].
#[inline(always)]
fn skip_block_sequential(r: &mut BitReader<'_>, dc: &Huffman, ac: &Huffman) {
    r.skip_value(dc);
    let mut k = 1usize;
    while k < 64 {
        let rs = r.skip_value(ac);
        let (run, size) = (usize::from(rs >> 4), rs & 15);
        if size == 0 && run != 15 {
            break;
        }
        k += run + 1;
    }
}

/// One block of a progressive AC first scan (jdphuff.c `decode_mcu_AC_first`).
fn decode_ac_first(
    r: &mut BitReader<'_>,
    ac: &Huffman,
    scan: &ScanHeader,
    eobrun: &mut u32,
    block: &mut [i16; 64],
    last: &mut u8,
) {
    if *eobrun > 0 {
        *eobrun -= 1;
        return;
    }
    let mut k = scan.ss;
    while k <= scan.se {
        let (rs, v) = r.decode_value(ac);
        let (run, size) = (usize::from(rs >> 4), u32::from(rs & 15));
        if size != 0 {
            k += run;
            block[NATURAL_ORDER[k] & 63] = v.wrapping_shl(scan.al) as i16;
            *last = (*last).max(k.min(63) as u8);
        } else if run != 15 {
            *eobrun = 1 << run;
            if run != 0 {
                *eobrun += r.bits(run as u32) as u32;
            }
            *eobrun -= 1;
            break;
        } else {
            k += 15;
        }
        k += 1;
    }
}

/// One block of a progressive AC refinement scan (jdphuff.c `decode_mcu_AC_refine`).
fn decode_ac_refine(
    r: &mut BitReader<'_>,
    ac: &Huffman,
    scan: &ScanHeader,
    eobrun: &mut u32,
    block: &mut [i16; 64],
    last: &mut u8,
) {
    let p1: i32 = 1 << scan.al;
    let m1: i32 = -1i32 << scan.al;
    let se = scan.se;
    let mut k = scan.ss;
    let refine = |r: &mut BitReader<'_>, c: &mut i16| {
        if r.bit() {
            let v = i32::from(*c);
            if v & p1 == 0 {
                *c = if v >= 0 { v + p1 } else { v + m1 } as i16;
            }
        }
    };
    if *eobrun == 0 {
        while k <= se {
            let rs = r.decode(ac);
            let mut run = i32::from(rs >> 4);
            let size = rs & 15;
            let mut s = 0i32;
            if size != 0 {
                // The size of a newly non-zero coefficient is always 1.
                s = if r.bit() { p1 } else { m1 };
            } else if run != 15 {
                *eobrun = 1 << run;
                if run != 0 {
                    *eobrun += r.bits(run as u32) as u32;
                }
                break;
            }
            loop {
                let c = &mut block[NATURAL_ORDER[k] & 63];
                if *c != 0 {
                    refine(r, c);
                } else {
                    run -= 1;
                    if run < 0 {
                        break;
                    }
                }
                k += 1;
                if k > se {
                    break;
                }
            }
            if s != 0 {
                block[NATURAL_ORDER[k] & 63] = s as i16;
                *last = (*last).max(k.min(63) as u8);
            }
            k += 1;
        }
    }
    if *eobrun > 0 {
        // The rest of the block is in an end-of-band run: only its non-zero coefficients
        // get a correction bit.
        let end = se.min(usize::from(*last));
        if k <= end {
            for &n in &NATURAL_ORDER[k..=end] {
                let c = &mut block[n & 63];
                if *c != 0 {
                    refine(r, c);
                }
            }
        }
        *eobrun -= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(counts: &[(usize, u8)], symbols: &[u8]) -> HuffmanSpec {
        let mut c = [0u8; 16];
        for &(len, n) in counts {
            c[len - 1] = n;
        }
        HuffmanSpec {
            counts: c,
            symbols: symbols.to_vec(),
        }
    }

    #[test]
    fn canonical_codes_decode_short_and_long() {
        // Lengths: 2 codes of 2 bits (00, 01), 1 of 3 bits (100), 1 of 12 bits (1010 0000 0000).
        let t = Huffman::new(&spec(&[(2, 2), (3, 1), (12, 1)], &[7, 9, 3, 0xAB]), false).unwrap();
        // 01 | 100 | 101000000000 | 00 | padding 1s
        let bits = "01100101000000000001111111111";
        let mut bytes = Vec::new();
        for chunk in bits.as_bytes().chunks(8) {
            let mut s = String::from_utf8(chunk.to_vec()).unwrap();
            while s.len() < 8 {
                s.push('1');
            }
            bytes.push(u8::from_str_radix(&s, 2).unwrap());
        }
        let mut r = BitReader::new(&bytes, 0);
        assert_eq!(r.decode(&t), 9);
        assert_eq!(r.decode(&t), 3);
        assert_eq!(r.decode(&t), 0xAB);
        assert_eq!(r.decode(&t), 7);
    }

    #[test]
    fn overfull_tables_are_rejected() {
        assert!(Huffman::new(&spec(&[(1, 3)], &[1, 2, 3]), false).is_err());
        // Two 1-bit codes would use the all-ones code "1".
        assert!(Huffman::new(&spec(&[(1, 2)], &[1, 2]), false).is_err());
        assert!(Huffman::new(&spec(&[(1, 1)], &[1]), false).is_ok());
        assert!(Huffman::new(&spec(&[(2, 1)], &[16]), true).is_err());
    }

    #[test]
    fn stuffed_ff_is_data_and_a_marker_reads_as_zeros() {
        let data = [0xFF, 0x00, 0xA5, 0xFF, 0xD9];
        let mut r = BitReader::new(&data, 0);
        assert_eq!(r.bits(8), 0xFF);
        assert_eq!(r.bits(8), 0xA5);
        assert_eq!(r.bits(16), 0);
        assert_eq!(r.pos, 3, "stops at the marker");
        assert_eq!(next_marker(&data, r.pos), Some((0xD9, 5)));
    }

    #[test]
    fn extend_gives_signed_values() {
        // Category 3: 000 → -7, 011 → -4, 100 → 4, 111 → 7.
        let data = [0b0000_1110, 0b0111_1111];
        let mut r = BitReader::new(&data, 0);
        assert_eq!(r.receive_extend(3), -7);
        assert_eq!(r.receive_extend(3), -4);
        assert_eq!(r.receive_extend(3), 4);
        assert_eq!(r.receive_extend(3), 7);
    }
}
