//! The oracle's random test images (tools/oracle/seamark_oracle/random_images.py), reproduced bit
//! for bit: SplitMix64 streams and unsigned integer arithmetic only.

pub const COUNT: usize = 240;
const SEED_BASE: u64 = 0x5EA3_A4C0_0000_0000;
const PIXEL_STREAM: u64 = 0xA5A5_A5A5;
const BLOCK_STREAM: u64 = 0x5A5A_5A5A;
pub const KINDS: [&str; 7] = [
    "uniform",
    "narrow",
    "gradient",
    "blocks",
    "binary",
    "constant",
    "two_level",
];

/// Word `i` (from 0) of SplitMix64 stream `seed`.
pub fn splitmix64(seed: u64, i: u64) -> u64 {
    let mut z = seed.wrapping_add((i + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn header(i: usize) -> [u64; 6] {
    let seed = SEED_BASE + i as u64;
    std::array::from_fn(|k| splitmix64(seed, k as u64))
}

/// Random image `i` (0..COUNT) and its kind.
pub fn generate(i: usize) -> (image::GrayImage, &'static str) {
    let r = header(i);
    let kind = KINDS[(r[0] % KINDS.len() as u64) as usize];
    let (w, h) = if r[1] % 100 < 15 {
        (1 + r[2] % 8, 1 + r[3] % 8)
    } else {
        (1 + r[2] % 1000, 1 + r[3] % 700)
    };
    let seed = SEED_BASE + i as u64;
    let pixel = |x: u64, y: u64| splitmix64(seed ^ PIXEL_STREAM, y * w + x);
    let bs = 1 + r[4] % 64;
    let bw = w.div_ceil(bs);
    let block = |x: u64, y: u64| splitmix64(seed ^ BLOCK_STREAM, (y / bs) * bw + x / bs);
    let img = image::GrayImage::from_fn(w as u32, h as u32, |x, y| {
        let (x, y) = (x as u64, y as u64);
        let v: u64 = match kind {
            "uniform" => pixel(x, y) & 255,
            "narrow" => (r[4] % 256 + pixel(x, y) % (r[5] % 32 + 1)).min(255),
            "gradient" => {
                (((x * (r[4] % 512) + y * (r[5] % 512)) >> 6) + (pixel(x, y) & 15)).min(255)
            }
            "blocks" => block(x, y) & 255,
            "two_level" => {
                let lo = r[5] % 128;
                let hi = lo + 64 + (r[5] >> 8) % 64;
                let level = if block(x, y) & 1 == 1 { hi } else { lo };
                ((level + (pixel(x, y) & 31)) as i64 - 16).clamp(0, 255) as u64
            }
            "binary" => {
                if pixel(x, y) & 7 < r[4] % 8 {
                    255
                } else {
                    0
                }
            }
            _ => r[4] & 255,
        };
        image::Luma([v as u8])
    });
    (img, kind)
}
