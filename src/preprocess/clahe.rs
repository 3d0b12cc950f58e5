//! Contrast-limited adaptive histogram equalisation (`cv::CLAHE`).

use super::{Border, border_interpolate};
use crate::Error;
use image::GrayImage;
#[cfg(feature = "parallel")]
use rayon::prelude::*;

/// Largest number of tiles (`tiles_x · tiles_y`) accepted; bounds the look-up tables (256 bytes
/// per tile).
pub const MAX_TILES: u64 = 1 << 16;

/// Parameters of [`clahe`], with `cv::createCLAHE`'s defaults (clip limit 40, 8×8 tiles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClaheParams {
    /// Contrast limit relative to a flat histogram (≥ 0; 0 disables clipping, i.e. plain tiled
    /// histogram equalisation).
    pub clip_limit: f64,
    /// Number of tile columns (OpenCV's `tileGridSize.width`), ≥ 1.
    pub tiles_x: u32,
    /// Number of tile rows (OpenCV's `tileGridSize.height`), ≥ 1.
    pub tiles_y: u32,
}

impl Default for ClaheParams {
    fn default() -> Self {
        ClaheParams {
            clip_limit: 40.0,
            tiles_x: 8,
            tiles_y: 8,
        }
    }
}

/// `static_cast<int>(double)` as x86-64 executes it (`cvttsd2si`): truncation, and the
/// "integer indefinite" value `i32::MIN` for NaN or anything out of range.
fn x86_double_to_int(v: f64) -> i32 {
    if v.is_nan() || v >= 2_147_483_648.0 || v <= -2_147_483_649.0 {
        i32::MIN
    } else {
        v as i32
    }
}

/// OpenCV's integer clip limit for a tile of `tile_area` pixels (`CLAHE_Impl::apply`).
fn integer_clip_limit(clip_limit: f64, tile_area: usize) -> i32 {
    if clip_limit > 0.0 {
        x86_double_to_int(clip_limit * tile_area as f64 / 256.0).max(1)
    } else {
        0
    }
}

/// The equalisation table of one tile (`CLAHE_CalcLut_Body<uchar>`): clip the histogram at
/// `clip`, hand the clipped count back evenly (`clipped / 256` to every bin, the remainder one by
/// one every `max(256 / residual, 1)` bins from bin 0), then `lut[i] = round(cdf(i) · lut_scale)`
/// in float.
fn tile_lut(hist: &mut [u32; 256], clip: i32, lut_scale: f32, lut: &mut [u8]) {
    if clip > 0 {
        let clip = clip as u32;
        let mut clipped = 0u32;
        for h in hist.iter_mut() {
            if *h > clip {
                clipped += *h - clip;
                *h = clip;
            }
        }
        let batch = clipped / 256;
        let mut residual = clipped - batch * 256;
        for h in hist.iter_mut() {
            *h += batch;
        }
        if residual != 0 {
            let step = (256 / residual as usize).max(1);
            let mut i = 0;
            while i < 256 && residual > 0 {
                hist[i] += 1;
                i += step;
                residual -= 1;
            }
        }
    }
    let mut sum = 0u32;
    for (h, l) in hist.iter().zip(lut.iter_mut()) {
        sum += h;
        *l = super::saturate_u8_f32(sum as i32 as f32 * lut_scale);
    }
}

/// CLAHE exactly as `cv::createCLAHE(clip_limit, Size(tiles_x, tiles_y))->apply(src, dst)` on an
/// 8-bit image (imgproc/src/clahe.cpp, CPU path):
///
/// * if the size is not a multiple of the grid, the image used for the histograms is padded with
///   `BORDER_REFLECT_101` by `tiles_y − h mod tiles_y` rows at the bottom and
///   `tiles_x − w mod tiles_x` columns on the right (OpenCV pads both, even when one of them
///   divides — by a whole extra tile then), which also covers images smaller than the grid;
/// * per tile, a clipped histogram gives a table (see `tile_lut`) with the integer clip limit
///   `max(int(clip · tile_area / 256), 1)` (x86 conversion semantics);
/// * each pixel is the bilinear blend of the four neighbouring tiles' tables, computed in float in
///   OpenCV's operation order, `((l11·xa1 + l12·xa)·ya1 + (l21·xa1 + l22·xa)·ya)`, rounded half to
///   even.
///
/// With the `parallel` feature the tiles and rows are spread over rayon's threads (OpenCV uses
/// `parallel_for_` for both); the result does not depend on it.
pub fn clahe(image: &GrayImage, params: &ClaheParams) -> Result<GrayImage, Error> {
    clahe_with(image, params, true)
}

/// [`clahe`], with the packed tables (one look-up per pixel) only where `pack` allows them
/// (the tests compare both forms).
fn clahe_with(image: &GrayImage, params: &ClaheParams, pack: bool) -> Result<GrayImage, Error> {
    let (tx, ty) = (params.tiles_x, params.tiles_y);
    if params.clip_limit.is_nan() || params.clip_limit < 0.0 || params.clip_limit.is_infinite() {
        return Err(Error::InvalidArgument(format!(
            "CLAHE clip limit {} must be a finite number ≥ 0",
            params.clip_limit
        )));
    }
    if tx == 0 || ty == 0 || u64::from(tx) * u64::from(ty) > MAX_TILES {
        return Err(Error::InvalidArgument(format!(
            "CLAHE tile grid {tx}x{ty} must have at least 1 tile each way and at most {MAX_TILES} tiles"
        )));
    }
    let (w, h) = (image.width() as usize, image.height() as usize);
    if w == 0 || h == 0 {
        return Ok(image.clone());
    }
    let (tx, ty) = (tx as usize, ty as usize);
    let src = image.as_raw();

    // The image the histograms are taken from.
    let padded;
    let (lut_src, lw): (&[u8], usize) = if w % tx == 0 && h % ty == 0 {
        (src, w)
    } else {
        let pw = w + tx - w % tx;
        let ph = h + ty - h % ty;
        let cols: Vec<usize> = (0..pw)
            .map(|x| border_interpolate(x as i64, w as i64, Border::Reflect101))
            .collect();
        let mut p = Vec::with_capacity(pw * ph);
        for y in 0..ph {
            let row = &src[border_interpolate(y as i64, h as i64, Border::Reflect101) * w..][..w];
            p.extend(cols.iter().map(|&c| row[c]));
        }
        padded = p;
        (&padded[..], pw)
    };
    let lh = lut_src.len() / lw;
    let (tw, th) = (lw / tx, lh / ty);
    let tile_area = tw * th;
    let lut_scale = 255.0f32 / tile_area as f32;
    let clip = integer_clip_limit(params.clip_limit, tile_area);

    let mut luts = vec![0u8; tx * ty * 256];
    let make_lut = |k: usize, lut: &mut [u8]| {
        let (tyi, txi) = (k / tx, k % tx);
        let mut parts = [[0u32; 256]; 4];
        for y in tyi * th..(tyi + 1) * th {
            let row = &lut_src[y * lw + txi * tw..][..tw];
            let mut quads = row.chunks_exact(4);
            for q in &mut quads {
                parts[0][usize::from(q[0])] += 1;
                parts[1][usize::from(q[1])] += 1;
                parts[2][usize::from(q[2])] += 1;
                parts[3][usize::from(q[3])] += 1;
            }
            for &v in quads.remainder() {
                parts[0][usize::from(v)] += 1;
            }
        }
        let mut hist = [0u32; 256];
        for (i, h) in hist.iter_mut().enumerate() {
            *h = parts[0][i] + parts[1][i] + parts[2][i] + parts[3][i];
        }
        tile_lut(&mut hist, clip, lut_scale, lut);
    };
    #[cfg(feature = "parallel")]
    luts.par_chunks_mut(256)
        .enumerate()
        .for_each(|(k, l)| make_lut(k, l));
    #[cfg(not(feature = "parallel"))]
    luts.chunks_mut(256)
        .enumerate()
        .for_each(|(k, l)| make_lut(k, l));

    // Per-column interpolation data (CLAHE_Interpolation_Body's constructor), and the runs of
    // columns that share the same pair of tile columns.
    let inv_tw = 1.0f32 / tw as f32;
    let mut xa = Vec::with_capacity(w);
    let mut xa1 = Vec::with_capacity(w);
    let mut runs: Vec<(usize, usize, usize, usize)> = Vec::new(); // (start, end, t1, t2)
    for x in 0..w {
        let txf = x as f32 * inv_tw - 0.5f32;
        let t1 = txf.floor() as i64;
        let a = txf - t1 as f32;
        xa.push(a);
        xa1.push(1.0f32 - a);
        let (c1, c2) = (t1.max(0) as usize, (t1 + 1).min(tx as i64 - 1) as usize);
        match runs.last_mut() {
            Some(r) if (r.2, r.3) == (c1, c2) => r.1 = x + 1,
            _ => runs.push((x, x + 1, c1, c2)),
        }
    }
    let inv_th = 1.0f32 / th as f32;
    let lut_at = |row: usize, col: usize| -> &[u8; 256] {
        let k = (row * tx + col) * 256;
        // Each table is exactly 256 bytes; the conversion cannot fail.
        luts[k..k + 256].try_into().unwrap_or(&[0u8; 256])
    };
    // The tables of the four tiles around a pixel: (r1, c1), (r1, c2), (r2, c1), (r2, c2).
    let corner_luts = |(r1, r2): (usize, usize), (c1, c2): (usize, usize)| {
        [
            lut_at(r1, c1),
            lut_at(r1, c2),
            lut_at(r2, c1),
            lut_at(r2, c2),
        ]
    };
    // The tile rows either side of image row y: band t1 + 1 = 0..=ty (t1 = ⌊y/th − 0.5⌋).
    let band_rows = |band: usize| -> (usize, usize) {
        let t1 = band as i64 - 1;
        (t1.max(0) as usize, (t1 + 1).min(ty as i64 - 1) as usize)
    };
    // The four tables of each band and column run packed into one table of u32 (l11, l12, l21,
    // l22 in its bytes), so that a pixel takes one look-up instead of four; built when they
    // take less memory than the image (always, but for absurd tile grids on small images).
    let packed: Option<Vec<u32>> = (pack && (ty + 1) * runs.len() * 1024 <= w * h).then(|| {
        let mut t = Vec::with_capacity((ty + 1) * runs.len() * 256);
        for band in 0..=ty {
            let (r1, r2) = band_rows(band);
            for &(_, _, c1, c2) in &runs {
                let [l11, l12, l21, l22] = corner_luts((r1, r2), (c1, c2));
                t.extend((0..256).map(|v| u32::from_le_bytes([l11[v], l12[v], l21[v], l22[v]])));
            }
        }
        t
    });
    // `g`: the row's packed table values, a buffer of `w` kept per worker (every value is
    // written before it is read).
    let interpolate_row = |y: usize, out: &mut [u8], g: &mut [u32]| {
        let tyf = y as f32 * inv_th - 0.5f32;
        let t1 = tyf.floor() as i64;
        let ya = tyf - t1 as f32;
        let ya1 = 1.0f32 - ya;
        let band = (t1 + 1) as usize;
        let (r1, r2) = band_rows(band);
        let row = &src[y * w..(y + 1) * w];
        let n = out.len();
        let (xa, xa1) = (&xa[..n], &xa1[..n]);
        // Pass 1 (table look-ups, scalar): the four tiles' values of each pixel, packed into
        // one u32 (l11, l12, l21, l22 in its bytes).
        if let Some(packed) = &packed {
            // One look-up per pixel in the band's packed tables.
            let tables = &packed[band * runs.len() * 256..][..runs.len() * 256];
            for (&(start, end, _, _), table) in runs.iter().zip(tables.chunks_exact(256)) {
                for (g, &v) in g[start..end].iter_mut().zip(&row[start..end]) {
                    *g = table[usize::from(v)];
                }
            }
        } else {
            for &(start, end, c1, c2) in &runs {
                let [l11, l12, l21, l22] = corner_luts((r1, r2), (c1, c2));
                for (g, &v) in g[start..end].iter_mut().zip(&row[start..end]) {
                    let v = usize::from(v);
                    *g = u32::from_le_bytes([l11[v], l12[v], l21[v], l22[v]]);
                }
            }
        }
        // Pass 2 (float blend, vectorised), in OpenCV's operation order.
        crate::simd::widest(PackedBlend {
            quads: &g[..n],
            xa,
            xa1,
            ya,
            ya1,
            out,
        });
    };
    let mut out = vec![0u8; w * h];
    #[cfg(feature = "parallel")]
    out.par_chunks_mut(w)
        .enumerate()
        .for_each_init(|| vec![0u32; w], |g, (y, o)| interpolate_row(y, o, g));
    #[cfg(not(feature = "parallel"))]
    {
        let mut g = vec![0u32; w];
        out.chunks_mut(w)
            .enumerate()
            .for_each(|(y, o)| interpolate_row(y, o, &mut g));
    }
    Ok(super::image_from_vec(image.width(), image.height(), out))
}

/// Pass 2 of the interpolation over packed table values (`l11, l12, l21, l22` in the bytes of
/// each `u32`), as a [`crate::simd::Kernel`]: the float blend of OpenCV's
/// `CLAHE_Interpolation_Body` in its operation order,
/// `(l11·(1−xa) + l12·xa)·(1−ya) + (l21·(1−xa) + l22·xa)·ya`, rounded half to even and
/// saturated. Compiled for AVX2 it does eight pixels per instruction instead of four; the
/// result is the same bytes (IEEE single precision per operation, no fused multiply-add: Rust
/// never contracts `a·b + c`).
struct PackedBlend<'a> {
    quads: &'a [u32],
    xa: &'a [f32],
    xa1: &'a [f32],
    ya: f32,
    ya1: f32,
    out: &'a mut [u8],
}

impl crate::simd::Kernel for PackedBlend<'_> {
    type Output = ();
    #[inline(always)]
    fn run(self, _wide: bool) {
        let (ya, ya1) = (self.ya, self.ya1);
        for (((o, &q), &a), &a1) in self
            .out
            .iter_mut()
            .zip(self.quads)
            .zip(self.xa)
            .zip(self.xa1)
        {
            let [l11, l12, l21, l22] = q.to_le_bytes();
            let res = (f32::from(l11) * a1 + f32::from(l12) * a) * ya1
                + (f32::from(l21) * a1 + f32::from(l22) * a) * ya;
            // res is a blend of values in 0..=255
            *o = super::saturate_u8_small(res);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_limit_conversion_matches_x86() {
        assert_eq!(integer_clip_limit(0.0, 100), 0);
        assert_eq!(integer_clip_limit(2.0, 32400), 253);
        assert_eq!(integer_clip_limit(0.001, 100), 1);
        // out of int range: cvttsd2si gives INT_MIN, then max(.., 1) = 1
        assert_eq!(integer_clip_limit(1e12, 32400), 1);
    }

    #[test]
    fn packed_tables_give_the_same_bytes() {
        for (w, h, tx, ty) in [
            (640, 480, 8, 8),
            (333, 251, 8, 8),
            (640, 97, 3, 5),
            (128, 1000, 1, 1),
        ] {
            let img = GrayImage::from_fn(w, h, |x, y| {
                image::Luma([((x * 7 + y * 13 + (x * y) % 31) % 256) as u8])
            });
            for clip_limit in [0.0, 2.0, 40.0] {
                let p = ClaheParams {
                    clip_limit,
                    tiles_x: tx,
                    tiles_y: ty,
                };
                let packed = clahe_with(&img, &p, true).unwrap();
                let plain = clahe_with(&img, &p, false).unwrap();
                assert_eq!(packed, plain, "{w}x{h} tiles {tx}x{ty} clip {clip_limit}");
            }
        }
    }

    #[test]
    fn packed_blend_is_the_same_on_every_instruction_set() {
        // Random packed table values at the column weights of a 1920-pixel row with 8 tiles,
        // and every 7th row weight of a 1080-row image: the baseline and the dispatched (AVX2)
        // loop agree.
        let w = 1920usize;
        let inv_tw = 1.0f32 / (w / 8) as f32;
        let xa: Vec<f32> = (0..w)
            .map(|x| {
                let t = x as f32 * inv_tw - 0.5f32;
                t - t.floor()
            })
            .collect();
        let xa1: Vec<f32> = xa.iter().map(|a| 1.0f32 - a).collect();
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for y in (0..1080usize).step_by(7) {
            let tyf = y as f32 * (1.0f32 / 135.0) - 0.5f32;
            let ya = tyf - tyf.floor();
            let quads: Vec<u32> = (0..w)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    state as u32
                })
                .collect();
            let run = |wide: bool| {
                let mut out = vec![0u8; w];
                let k = PackedBlend {
                    quads: &quads,
                    xa: &xa,
                    xa1: &xa1,
                    ya,
                    ya1: 1.0f32 - ya,
                    out: &mut out,
                };
                if wide {
                    crate::simd::widest(k)
                } else {
                    crate::simd::baseline(k)
                }
                out
            };
            assert_eq!(run(true), run(false), "row {y}");
        }
    }

    #[test]
    fn residual_redistribution() {
        let mut hist = [0u32; 256];
        hist[0] = 300;
        let mut lut = [0u8; 256];
        // clip at 10: 290 clipped, 1 to every bin, 34 more every 7th bin from 0.
        tile_lut(&mut hist, 10, 1.0, &mut lut);
        assert_eq!(hist[0], 12);
        assert_eq!(hist[1], 1);
        assert_eq!(hist[7], 2);
        assert_eq!(hist.iter().sum::<u32>(), 300);
    }
}
