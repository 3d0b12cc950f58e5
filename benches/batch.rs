//! Batch-input throughput that can be measured before the detector exists: parsing a 1080p
//! YUV4MPEG2 stream (4:2:0, as `ffmpeg -f yuv4mpegpipe` writes it) from memory, keeping every
//! luma plane (`read_frame`): one allocation and copy per frame, chroma read and dropped.
//! (`skip_frame`, used for `--every`, is not benchmarked: from an in-memory slice the compiler
//! elides the copy into the discard buffer, so the number would say nothing about a pipe.)
//! The detection throughput benchmark (1080p frames, 2 threads vs 1, vs OpenCV) is added when
//! `detect` is wired.
//!
//! Run: `cargo bench -p seamark-benches --bench batch`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use image::GrayImage;
use seamark::y4m::{ColorSpace, Ratio, Y4mHeader, Y4mReader, Y4mWriter};
use std::hint::black_box;

const W: u32 = 1920;
const H: u32 = 1080;
const FRAMES: u64 = 20;

fn stream(cs: ColorSpace) -> Vec<u8> {
    let mut header = Y4mHeader::new(W, H);
    header.color_space = cs;
    header.frame_rate = Some(Ratio {
        num: 30000,
        den: 1001,
    });
    let mut w = Y4mWriter::new(Vec::new(), header).unwrap();
    for k in 0..FRAMES {
        let luma = GrayImage::from_fn(W, H, |x, y| image::Luma([(x + y + k as u32) as u8]));
        w.write_gray_frame(&luma).unwrap();
    }
    w.into_inner().unwrap()
}

fn y4m(c: &mut Criterion) {
    for cs in [ColorSpace::C420Jpeg, ColorSpace::Mono] {
        let bytes = stream(cs);
        let mut g = c.benchmark_group(format!("y4m_1080p_{}", cs.tag()));
        g.throughput(Throughput::Bytes(bytes.len() as u64));
        g.sample_size(20);
        g.bench_function("read_frame", |b| {
            b.iter(|| {
                let mut r = Y4mReader::new(black_box(&bytes[..])).unwrap();
                let mut sum = 0u64;
                while let Some(f) = r.read_frame().unwrap() {
                    sum += u64::from(f.luma.as_raw()[f.luma.as_raw().len() / 2]);
                }
                black_box(sum)
            })
        });
        g.finish();
    }
}

criterion_group!(benches, y4m);
criterion_main!(benches);
