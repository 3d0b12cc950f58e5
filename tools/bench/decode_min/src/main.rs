//! `decode-min N gray|color FILE...`: decodes each file `N` times from memory with
//! `seamark::decode::decode_with` (the read OpenCV's `imread` flags name) and prints the fastest,
//! first-quartile and median time of one decode, in milliseconds.

use seamark::decode::{DecodeParams, Read, decode_with};
use std::process::ExitCode;
use std::time::Instant;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: decode-min N gray|color FILE...";
    let (Some(n), Some(read), files) = (
        args.first()
            .and_then(|a| a.parse::<usize>().ok())
            .filter(|&n| n > 0),
        args.get(1).and_then(|a| match a.as_str() {
            "gray" => Some(Read::Grayscale),
            "color" => Some(Read::Color),
            _ => None,
        }),
        args.get(2..).unwrap_or(&[]),
    ) else {
        eprintln!("{usage}");
        return ExitCode::from(2);
    };
    if files.is_empty() {
        eprintln!("{usage}");
        return ExitCode::from(2);
    }
    let params = DecodeParams {
        read: Some(read),
        ..DecodeParams::default()
    };
    for file in files {
        let bytes = match std::fs::read(file) {
            Ok(b) => b,
            Err(e) => {
                eprintln!("{file}: {e}");
                return ExitCode::FAILURE;
            }
        };
        let mut ms = Vec::with_capacity(n);
        for _ in 0..n {
            let start = Instant::now();
            let image = match decode_with(std::hint::black_box(&bytes), &params) {
                Ok(image) => image,
                Err(e) => {
                    eprintln!("{file}: {e}");
                    return ExitCode::FAILURE;
                }
            };
            ms.push(start.elapsed().as_secs_f64() * 1e3);
            std::hint::black_box(image);
        }
        ms.sort_by(f64::total_cmp);
        let name = file.rsplit('/').next().unwrap_or(file);
        println!(
            "{name}: min {:.3} ms, p25 {:.3} ms, median {:.3} ms ({n} decodes)",
            ms[0],
            ms[n / 4],
            ms[n / 2]
        );
    }
    ExitCode::SUCCESS
}
