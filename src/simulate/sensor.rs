//! From radiance to an 8-bit image: forward scattering (a Gaussian blur of the whole frame),
//! marine snow (bright out-of-focus particles near the camera), automatic exposure, sensor noise,
//! the sRGB transfer curve and quantisation.

use super::render::Rgb;
use super::rng::Rng;
use crate::math;
use image::RgbImage;

/// The camera's optics and electronics after the ray caster.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Forward-scatter blur, Gaussian σ in pixels (0: none).
    pub blur_sigma: f64,
    /// Marine-snow particles per megapixel.
    pub snow_per_mpx: f64,
    /// Exposure relative to the automatic one (the brightest 0.5 % of pixels at 85 % white).
    pub exposure: f64,
    /// Noise σ in grey levels (8-bit) at mid-grey; shot noise grows with the signal.
    pub noise_sigma: f64,
}

/// A separable Gaussian blur of an RGB buffer (border: clamp).
fn gaussian_blur(px: &mut [Rgb], w: usize, h: usize, sigma: f64) {
    if sigma <= 0.05 || w == 0 || h == 0 {
        return;
    }
    let r = (3.0 * sigma).ceil() as isize;
    let mut k: Vec<f64> = (-r..=r)
        .map(|i| math::exp(-(i * i) as f64 / (2.0 * sigma * sigma)))
        .collect();
    let s: f64 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= s);
    // One pass along rows (x), one along columns (y); `at(line, i)` is the buffer index of
    // sample i of a line.
    let pass = |src: &[Rgb],
                dst: &mut [Rgb],
                lines: usize,
                len: usize,
                at: &dyn Fn(usize, usize) -> usize| {
        for line in 0..lines {
            for i in 0..len {
                let mut acc = [0.0; 3];
                for (j, kv) in k.iter().enumerate() {
                    let ii = (i as isize + j as isize - r).clamp(0, len as isize - 1) as usize;
                    let p = src[at(line, ii)];
                    for c in 0..3 {
                        acc[c] += kv * p[c];
                    }
                }
                dst[at(line, i)] = acc;
            }
        }
    };
    let mut tmp = vec![[0.0; 3]; w * h];
    pass(px, &mut tmp, h, w, &|y, x| y * w + x);
    pass(&tmp, px, w, h, &|x, y| y * w + x);
}

/// Adds marine snow: particles lit by the light near the camera, soft discs of 0.5–8 px radius
/// (the larger ones out of focus and fainter), brightness relative to `white`.
fn add_snow(px: &mut [Rgb], w: usize, h: usize, per_mpx: f64, white: f64, rng: &mut Rng) {
    let count = (per_mpx * (w * h) as f64 / 1e6).round() as usize;
    for _ in 0..count {
        let cx = rng.uniform(0.0, w as f64);
        let cy = rng.uniform(0.0, h as f64);
        let radius = rng.log_uniform(0.5, 8.0);
        let level = white * rng.uniform(0.15, 0.9) / (1.0 + radius * 0.25);
        let reach = (radius * 2.5).ceil() as isize;
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let (x, y) = (cx as isize + dx, cy as isize + dy);
                if x < 0 || y < 0 || x >= w as isize || y >= h as isize {
                    continue;
                }
                let fx = x as f64 - cx;
                let fy = y as f64 - cy;
                let a = math::exp(-(fx * fx + fy * fy) / (2.0 * radius * radius));
                let p = &mut px[y as usize * w + x as usize];
                for c in p.iter_mut() {
                    *c += level * a;
                }
            }
        }
    }
}

/// The sRGB transfer function (IEC 61966-2-1), linear `[0, 1]` to encoded `[0, 1]`.
fn srgb(v: f64) -> f64 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * math::pow(v, 1.0 / 2.4) - 0.055
    }
}

/// The image the camera records of `radiance` (`w × h`, row-major).
pub fn expose(mut radiance: Vec<Rgb>, w: u32, h: u32, sensor: &Sensor, rng: &mut Rng) -> RgbImage {
    let (w, h) = (w as usize, h as usize);
    gaussian_blur(&mut radiance, w, h, sensor.blur_sigma);
    // Automatic exposure on the brightest 0.5 % of the scene (before the snow's specks).
    let mut lum: Vec<f64> = radiance.iter().map(|p| p[0].max(p[1]).max(p[2])).collect();
    let k = ((lum.len() as f64 * 0.995) as usize).min(lum.len().saturating_sub(1));
    let bright = if lum.is_empty() {
        1.0
    } else {
        *lum.select_nth_unstable_by(k, |a, b| a.total_cmp(b)).1
    };
    let gain = 0.85 * sensor.exposure / bright.max(1e-12);
    add_snow(&mut radiance, w, h, sensor.snow_per_mpx, bright, rng);
    let mut img = RgbImage::new(w as u32, h as u32);
    for (p, out) in radiance.iter().zip(img.pixels_mut()) {
        for c in 0..3 {
            let v = srgb(p[c] * gain) * 255.0;
            // Read noise plus shot noise (variance proportional to the signal).
            let sigma = sensor.noise_sigma * (0.5 + v / 255.0).sqrt();
            let noisy = v + sigma * rng.normal();
            out[c] = noisy.round().clamp(0.0, 255.0) as u8;
        }
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blur_keeps_the_mean_and_spreads_an_impulse() {
        let (w, h) = (21, 15);
        let mut px = vec![[0.0; 3]; w * h];
        px[7 * w + 10] = [1.0, 2.0, 3.0];
        gaussian_blur(&mut px, w, h, 1.5);
        let sum: f64 = px.iter().map(|p| p[1]).sum();
        assert!((sum - 2.0).abs() < 1e-9, "{sum}");
        assert!(px[7 * w + 10][1] < 0.2 && px[7 * w + 11][1] > 0.05);
    }

    #[test]
    fn exposure_maps_the_highlights_to_85_percent() {
        let rad = vec![[0.5, 0.25, 0.125]; 100];
        let sensor = Sensor {
            blur_sigma: 0.0,
            snow_per_mpx: 0.0,
            exposure: 1.0,
            noise_sigma: 0.0,
        };
        let img = expose(rad, 10, 10, &sensor, &mut Rng::new(1));
        assert_eq!(img.get_pixel(3, 3)[0], (srgb(0.85) * 255.0).round() as u8);
        assert_eq!(img.get_pixel(3, 3)[1], (srgb(0.425) * 255.0).round() as u8);
    }
}
