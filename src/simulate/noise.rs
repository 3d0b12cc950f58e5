//! Value noise (a smoothly interpolated random lattice, Perlin's "An image synthesizer",
//! SIGGRAPH 1985, in its simplest form) for textures and fouling patches. Lattice values come from
//! a SplitMix64 hash of the cell and the seed, so a texture is the same on every target.

use super::model::V3;

fn lattice(seed: u64, i: i64, j: i64, k: i64) -> f64 {
    let mut h = seed
        ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (k as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    h = (h ^ (h >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^= h >> 31;
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

fn smooth(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

/// Value noise in `[0, 1]` at `p` (lattice spacing 1).
pub fn value3(seed: u64, p: V3) -> f64 {
    let (fx, fy, fz) = (p.x.floor(), p.y.floor(), p.z.floor());
    let (i, j, k) = (fx as i64, fy as i64, fz as i64);
    let (u, v, w) = (smooth(p.x - fx), smooth(p.y - fy), smooth(p.z - fz));
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let c = |di: i64, dj: i64, dk: i64| lattice(seed, i + di, j + dj, k + dk);
    let x00 = lerp(c(0, 0, 0), c(1, 0, 0), u);
    let x10 = lerp(c(0, 1, 0), c(1, 1, 0), u);
    let x01 = lerp(c(0, 0, 1), c(1, 0, 1), u);
    let x11 = lerp(c(0, 1, 1), c(1, 1, 1), u);
    lerp(lerp(x00, x10, v), lerp(x01, x11, v), w)
}

/// Three octaves of [`value3`] (each half the size and half the weight of the last), in `[0, 1]`.
pub fn fractal3(seed: u64, p: V3) -> f64 {
    let mut sum = 0.0;
    let mut weight = 0.0;
    let (mut amp, mut freq) = (1.0, 1.0);
    for octave in 0..3u64 {
        sum += amp * value3(seed.wrapping_add(octave), p * freq);
        weight += amp;
        amp *= 0.5;
        freq *= 2.0;
    }
    sum / weight
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_bounded_continuous_and_seeded() {
        let mut prev = value3(5, V3::new(0.0, 0.3, 0.7));
        for i in 1..2000 {
            let p = V3::new(i as f64 * 0.001, 0.3, 0.7);
            let v = value3(5, p);
            assert!((0.0..=1.0).contains(&v));
            assert!((v - prev).abs() < 0.01, "jump at {p:?}");
            prev = v;
            assert!((0.0..=1.0).contains(&fractal3(5, p * 3.0)));
        }
        let p = V3::new(1.5, 2.5, 3.5);
        assert_ne!(value3(1, p), value3(2, p));
        assert_eq!(value3(1, p), value3(1, p));
    }
}
