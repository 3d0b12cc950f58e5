//! The YUV4MPEG2 reader: round trips through the writer for every colour space, odd sizes with
//! rounded-up chroma, truncation, bad markers, chunked (pipe-like) readers, and streams written
//! by ffmpeg's own yuv4mpegpipe muxer (tests/fixtures/y4m/, see the README there), and seeking
//! to a frame of a file.

use crate::common;

use common::random_images::splitmix64;
use image::GrayImage;
use seamark::Error;
use seamark::y4m::{ColorSpace, Interlace, Ratio, Y4mHeader, Y4mLimits, Y4mReader, Y4mWriter};
use std::io::{self, Read};

fn random_bytes(seed: u64, n: usize) -> Vec<u8> {
    (0..n as u64).map(|i| splitmix64(seed, i) as u8).collect()
}

fn random_luma(seed: u64, w: u32, h: u32) -> GrayImage {
    GrayImage::from_raw(w, h, random_bytes(seed, (w * h) as usize)).unwrap()
}

/// A stream of `frames` random frames (luma and the other planes random too); returns the bytes
/// and the luma planes written.
fn stream(header: &Y4mHeader, frames: u64, seed: u64) -> (Vec<u8>, Vec<GrayImage>) {
    let mut w = Y4mWriter::new(Vec::new(), header.clone()).unwrap();
    let extra_len = header
        .color_space
        .extra_plane_bytes(header.width, header.height) as usize;
    let mut lumas = Vec::new();
    for k in 0..frames {
        let luma = random_luma(seed * 1000 + k, header.width, header.height);
        let extra = random_bytes(seed * 1000 + k + 500, extra_len);
        w.write_frame(&luma, &extra).unwrap();
        lumas.push(luma);
    }
    (w.into_inner().unwrap(), lumas)
}

fn decode_message(e: Error) -> String {
    match e {
        Error::Decode(m) => m,
        other => panic!("expected Error::Decode, got {other:?}"),
    }
}

#[test]
fn round_trip_every_colour_space() {
    for (n, cs) in ColorSpace::ALL.iter().enumerate() {
        let mut header = Y4mHeader::new(16, 9);
        header.color_space = *cs;
        header.frame_rate = Some(Ratio {
            num: 30000,
            den: 1001,
        });
        header.interlace = Some(Interlace::Progressive);
        header.aspect = Some(Ratio { num: 1, den: 1 });
        header.x_tags = vec!["COLORRANGE=FULL".into()];
        let (bytes, lumas) = stream(&header, 4, n as u64 + 1);
        let expected_len = header.to_line().len() as u64 + 4 * (6 + header.frame_bytes());
        assert_eq!(bytes.len() as u64, expected_len, "{cs:?}");

        let mut reader = Y4mReader::new(&bytes[..]).unwrap();
        assert_eq!(reader.header(), &header, "{cs:?}");
        for (k, luma) in lumas.iter().enumerate() {
            let f = reader.read_frame().unwrap().unwrap();
            assert_eq!(f.index, k as u64);
            assert_eq!(f.time_s, Some(k as f64 * 1001.0 / 30000.0));
            assert_eq!(&f.luma, luma, "{cs:?} frame {k}");
        }
        assert_eq!(reader.read_frame().unwrap(), None, "{cs:?}: clean end");
        assert_eq!(reader.read_frame().unwrap(), None, "{cs:?}: stays ended");
    }
}

#[test]
fn odd_sizes_round_chroma_up() {
    // Sizes where ⌈W/2⌉·⌈H/2⌉ differs from W·H/4: a wrong chroma size shifts every later frame.
    for (w, h) in [
        (1, 1),
        (1, 2),
        (2, 1),
        (3, 3),
        (5, 3),
        (7, 2),
        (2, 7),
        (17, 11),
    ] {
        for cs in [
            ColorSpace::C420Jpeg,
            ColorSpace::C420Mpeg2,
            ColorSpace::C420Paldv,
            ColorSpace::C420,
        ] {
            let mut header = Y4mHeader::new(w, h);
            header.color_space = cs;
            let chroma = u64::from(w.div_ceil(2) * h.div_ceil(2));
            assert_eq!(header.frame_bytes(), u64::from(w * h) + 2 * chroma);
            let (bytes, lumas) = stream(&header, 3, u64::from(w * 100 + h));
            let frames: Vec<_> = Y4mReader::new(&bytes[..])
                .unwrap()
                .collect::<Result<_, _>>()
                .unwrap();
            assert_eq!(frames.len(), 3, "{w}x{h}");
            for (f, luma) in frames.iter().zip(&lumas) {
                assert_eq!(&f.luma, luma, "{w}x{h} {cs:?} frame {}", f.index);
            }
        }
    }
    // 4:2:2 and 4:1:1 round the width only.
    let mut h = Y4mHeader::new(5, 3);
    h.color_space = ColorSpace::C422;
    assert_eq!(h.frame_bytes(), 15 + 2 * 3 * 3);
    h.color_space = ColorSpace::C411;
    assert_eq!(h.frame_bytes(), 15 + 2 * 2 * 3);
}

#[test]
fn truncated_last_frame_is_an_error_after_the_good_frames() {
    let header = Y4mHeader::new(8, 6);
    let (bytes, lumas) = stream(&header, 3, 7);
    let frame_len = 6 + header.frame_bytes() as usize;
    let header_len = header.to_line().len();
    // Cut inside the luma, inside the chroma, and inside the `FRAME` line of the last frame.
    for cut in [frame_len - 1, frame_len - 20, 6 + 10, 3] {
        let end = header_len + 2 * frame_len + cut;
        let mut reader = Y4mReader::new(&bytes[..end]).unwrap();
        for luma in &lumas[..2] {
            assert_eq!(&reader.read_frame().unwrap().unwrap().luma, luma);
        }
        let msg = decode_message(reader.read_frame().unwrap_err());
        assert!(msg.contains("frame 2"), "{msg}");
        if cut > 6 {
            assert!(
                msg.contains("truncated")
                    && msg.contains(&format!("{} of {}", cut - 6, header.frame_bytes())),
                "{msg}"
            );
        } else {
            assert!(msg.contains("ends inside the header line"), "{msg}");
        }
        assert_eq!(
            reader.read_frame().unwrap(),
            None,
            "no frames after an error"
        );
    }
    // Through the iterator: two frames, then one error, then the end.
    let items: Vec<_> = Y4mReader::new(&bytes[..bytes.len() - 1]).unwrap().collect();
    assert_eq!(items.len(), 3);
    assert!(items[0].is_ok() && items[1].is_ok() && items[2].is_err());
}

#[test]
fn frame_markers_and_parameters() {
    let header = Y4mHeader::new(4, 2);
    let luma = random_luma(3, 4, 2);
    let mut w = Y4mWriter::new(Vec::new(), header.clone()).unwrap();
    w.write_gray_frame(&luma).unwrap();
    let extra = vec![128u8; 4];
    w.write_frame_with_params(&luma, &extra, "Ip XFOO=1")
        .unwrap();
    let mut bytes = w.into_inner().unwrap();
    let frames: Vec<_> = Y4mReader::new(&bytes[..])
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(frames.len(), 2);
    assert_eq!(frames[1].luma, luma);

    // A bad marker after the good frames.
    bytes.extend_from_slice(b"FRAMX\n");
    bytes.extend_from_slice(&[0u8; 12]);
    let mut r = Y4mReader::new(&bytes[..]).unwrap();
    r.read_frame().unwrap().unwrap();
    r.read_frame().unwrap().unwrap();
    let msg = decode_message(r.read_frame().unwrap_err());
    assert!(
        msg.contains("frame 2") && msg.contains("expected a `FRAME` header"),
        "{msg}"
    );

    // Data where a header should be (wrong size in the header): refused at frame 1.
    let mut wrong = b"YUV4MPEG2 W4 H1 Cmono\n".to_vec();
    wrong.extend_from_slice(b"FRAME\n");
    wrong.extend_from_slice(&[9u8; 8]);
    let mut r = Y4mReader::new(&wrong[..]).unwrap();
    assert_eq!(
        r.read_frame().unwrap().unwrap().luma.as_raw(),
        &vec![9u8; 4]
    );
    let msg = decode_message(r.read_frame().unwrap_err());
    assert!(
        msg.contains("frame 1") && msg.contains(r"found `\t`"),
        "{msg}"
    );
    // `FRAMES` is not a frame header either.
    let mut r = Y4mReader::new(&b"YUV4MPEG2 W1 H1 Cmono\nFRAMES\n\x01"[..]).unwrap();
    assert!(decode_message(r.read_frame().unwrap_err()).contains("FRAMES"));
}

#[test]
fn stream_header_errors() {
    let cases: [(&[u8], &str); 9] = [
        (b"", "empty stream"),
        (b"\x89PNG\r\n\x1a\n", "bad magic"),
        (b"YUV4MPEG W2 H2\n", "bad magic"),
        (b"YUV4MPEG2 W2 H2", "ends inside the header line"),
        (b"YUV4MPEG2 W0 H2\n", "W (width) is zero"),
        (b"YUV4MPEG2 W2\n", "no H (height)"),
        (b"YUV4MPEG2 W2 H2 C420p10 XYSCSS=420P10\n", "10-bit"),
        (b"YUV4MPEG2 W2 H2 Cmono12\n", "12-bit"),
        (b"YUV4MPEG2 W65536 H65536\n", "exceeds"),
    ];
    for (bytes, want) in cases {
        let msg = decode_message(Y4mReader::new(bytes).unwrap_err());
        assert!(
            msg.starts_with("y4m: ") && msg.contains(want),
            "{:?}: {msg}",
            bytes.escape_ascii().to_string()
        );
    }
    // A header line without a newline is refused at the length limit, not read forever.
    let mut long = b"YUV4MPEG2 W2 H2 X".to_vec();
    long.extend(std::iter::repeat_n(b'a', 10_000));
    let msg = decode_message(Y4mReader::new(&long[..]).unwrap_err());
    assert!(msg.contains("longer than 4096"), "{msg}");
    // Custom limits.
    let limits = Y4mLimits {
        max_pixels: 100,
        ..Y4mLimits::default()
    };
    let msg =
        decode_message(Y4mReader::with_limits(&b"YUV4MPEG2 W20 H20\n"[..], limits).unwrap_err());
    assert!(
        msg.contains("400 pixels") && msg.contains("limit of 100"),
        "{msg}"
    );
}

#[test]
fn huge_declared_frame_in_a_tiny_stream() {
    // The largest accepted frame (16384×8192) declared, 10 bytes present: a clean error.
    let bytes = b"YUV4MPEG2 W16384 H8192 C444\nFRAME\n0123456789";
    let mut r = Y4mReader::new(&bytes[..]).unwrap();
    let msg = decode_message(r.read_frame().unwrap_err());
    assert!(msg.contains("truncated: 10 of 402653184 bytes"), "{msg}");
}

/// A reader that hands out its data in small uneven pieces and is sometimes interrupted, as a
/// pipe from ffmpeg does.
struct Trickle<'a> {
    data: &'a [u8],
    calls: u64,
}

impl Read for Trickle<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.calls += 1;
        let r = splitmix64(99, self.calls);
        if r.is_multiple_of(7) {
            return Err(io::Error::new(io::ErrorKind::Interrupted, "signal"));
        }
        let n = ((r >> 8) % 13) as usize + 1;
        let n = n.min(buf.len()).min(self.data.len());
        buf[..n].copy_from_slice(&self.data[..n]);
        self.data = &self.data[n..];
        Ok(n)
    }
}

#[test]
fn pipe_like_reader_gives_the_same_frames() {
    let mut header = Y4mHeader::new(13, 7);
    header.frame_rate = Some(Ratio { num: 25, den: 1 });
    header.color_space = ColorSpace::C422;
    let (bytes, lumas) = stream(&header, 5, 42);
    let reader = Y4mReader::new(io::BufReader::with_capacity(
        16,
        Trickle {
            data: &bytes,
            calls: 0,
        },
    ))
    .unwrap();
    let frames: Vec<_> = reader.collect::<Result<_, _>>().unwrap();
    assert_eq!(frames.len(), 5);
    for (k, (f, luma)) in frames.iter().zip(&lumas).enumerate() {
        assert_eq!(f.index, k as u64);
        assert_eq!(f.time_s, Some(k as f64 / 25.0));
        assert_eq!(&f.luma, luma);
    }
    // Unbuffered too.
    let frames: Vec<_> = Y4mReader::new(Trickle {
        data: &bytes,
        calls: 0,
    })
    .unwrap()
    .collect::<Result<_, _>>()
    .unwrap();
    assert_eq!(
        frames.iter().map(|f| &f.luma).collect::<Vec<_>>(),
        lumas.iter().collect::<Vec<_>>()
    );
}

#[test]
fn read_errors_are_reported() {
    struct Failing(usize);
    impl Read for Failing {
        fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
            let head = b"YUV4MPEG2 W4 H4 Cmono\nFRAME\n";
            if self.0 < head.len() {
                buf[0] = head[self.0];
                self.0 += 1;
                Ok(1)
            } else {
                Err(io::Error::other("device gone"))
            }
        }
    }
    let mut r = Y4mReader::new(Failing(0)).unwrap();
    let msg = decode_message(r.read_frame().unwrap_err());
    assert!(
        msg.contains("frame 0") && msg.contains("device gone"),
        "{msg}"
    );
}

/// A reader over a byte slice that counts the bytes it hands out (seeks are free).
struct CountingCursor {
    inner: io::Cursor<Vec<u8>>,
    read: std::rc::Rc<std::cell::Cell<u64>>,
}

impl Read for CountingCursor {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.read.set(self.read.get() + n as u64);
        Ok(n)
    }
}

impl io::Seek for CountingCursor {
    fn seek(&mut self, pos: io::SeekFrom) -> io::Result<u64> {
        self.inner.seek(pos)
    }
}

#[test]
fn seek_to_frame_jumps_over_bare_frames_and_refuses_otherwise() {
    let mut header = Y4mHeader::new(7, 5);
    header.frame_rate = Some(Ratio { num: 25, den: 1 });
    let (bytes, lumas) = stream(&header, 10, 9);
    let frame = 6 + header.frame_bytes();
    let read = std::rc::Rc::new(std::cell::Cell::new(0u64));
    let open = |bytes: Vec<u8>| {
        Y4mReader::new(CountingCursor {
            inner: io::Cursor::new(bytes),
            read: read.clone(),
        })
        .unwrap()
    };
    let mut r = open(bytes.clone());
    assert_eq!(r.frame_count_estimate().unwrap(), 10);
    assert!(r.seek_to_frame(6).unwrap());
    assert_eq!(r.next_index(), 6);
    let f = r.read_frame().unwrap().unwrap();
    assert_eq!((f.index, f.time_s), (6, Some(6.0 / 25.0)));
    assert_eq!(f.luma, lumas[6]);
    // From the middle too, and the estimate counts from there.
    assert_eq!(r.frame_count_estimate().unwrap(), 10);
    assert!(r.seek_to_frame(9).unwrap());
    assert_eq!(r.read_frame().unwrap().unwrap().luma, lumas[9]);
    assert_eq!(r.read_frame().unwrap(), None);
    // Behind the reader, past the end or at the next frame: no move (or no need).
    let mut r = open(bytes.clone());
    assert!(!r.seek_to_frame(10).unwrap());
    assert!(r.seek_to_frame(0).unwrap());
    assert_eq!(r.read_frame().unwrap().unwrap().index, 0);
    assert!(!r.seek_to_frame(0).unwrap());
    assert_eq!(r.read_frame().unwrap().unwrap().luma, lumas[1]);
    // Frame parameters: refused, the position kept (the frames then read in order).
    let mut w = Y4mWriter::new(Vec::new(), header.clone()).unwrap();
    let extra = vec![128u8; header.color_space.extra_plane_bytes(7, 5) as usize];
    for luma in &lumas {
        w.write_frame_with_params(luma, &extra, "Ip").unwrap();
    }
    let mut r = open(w.into_inner().unwrap());
    assert!(r.frame_count_estimate().unwrap() >= 10);
    assert!(!r.seek_to_frame(4).unwrap());
    assert_eq!(r.read_frame().unwrap().unwrap().luma, lumas[0]);
    // A truncated stream: frames up to the damage can be reached, not past it.
    let cut = bytes[..bytes.len() - frame as usize / 2].to_vec();
    let mut r = open(cut);
    assert_eq!(r.frame_count_estimate().unwrap(), 9);
    assert!(r.seek_to_frame(8).unwrap());
    assert_eq!(r.read_frame().unwrap().unwrap().luma, lumas[8]);
    assert!(decode_message(r.read_frame().unwrap_err()).contains("frame 9 is truncated"));
    // A seek reads only the frame headers it checks, not the frames before.
    let mut r = open(bytes);
    let before = read.get();
    assert!(r.seek_to_frame(8).unwrap());
    r.read_frame().unwrap().unwrap();
    let used = read.get() - before;
    assert!(
        used < 2 * frame,
        "{used} bytes read for one frame of {frame}"
    );
}

#[test]
fn skip_frame_keeps_the_stream_in_step() {
    let mut header = Y4mHeader::new(9, 5);
    header.color_space = ColorSpace::C444Alpha;
    header.frame_rate = Some(Ratio { num: 10, den: 1 });
    let (bytes, lumas) = stream(&header, 6, 5);
    let mut r = Y4mReader::new(&bytes[..]).unwrap();
    let mut kept = Vec::new();
    loop {
        match r.skip_frame().unwrap() {
            None => break,
            Some(skipped) => assert_eq!(skipped % 2, 0),
        }
        match r.read_frame().unwrap() {
            None => break,
            Some(f) => kept.push(f),
        }
    }
    assert_eq!(
        kept.iter().map(|f| f.index).collect::<Vec<_>>(),
        vec![1, 3, 5]
    );
    for f in &kept {
        assert_eq!(f.luma, lumas[f.index as usize]);
        assert_eq!(f.time_s, Some(f.index as f64 / 10.0));
    }
}

#[test]
fn writer_refuses_bad_frames() {
    let mut w = Y4mWriter::new(Vec::new(), Y4mHeader::new(4, 4)).unwrap();
    assert!(w.write_frame(&random_luma(1, 4, 3), &[0; 8]).is_err());
    assert!(w.write_frame(&random_luma(1, 4, 4), &[0; 7]).is_err());
    assert!(
        w.write_frame_with_params(&random_luma(1, 4, 4), &[0; 8], "a\nb")
            .is_err()
    );
    assert!(Y4mWriter::new(Vec::new(), Y4mHeader::new(0, 4)).is_err());
    let mut h = Y4mHeader::new(4, 4);
    h.x_tags = vec!["A B".into()];
    assert!(Y4mWriter::new(Vec::new(), h).is_err());
}

/// Streams written by ffmpeg 5.1's yuv4mpegpipe muxer (tools/y4m/make_fixtures.sh): every 8-bit
/// colour space it writes, 17×11 (odd, so chroma sizes round), 3 frames at 30000:1001. Each
/// frame's luma must equal the plane ffmpeg itself extracts (`extractplanes=y`).
#[test]
fn streams_written_by_ffmpeg() {
    let dir = common::root().join("tests/fixtures/y4m");
    let cases = [
        ("mono", ColorSpace::Mono),
        ("420jpeg", ColorSpace::C420Jpeg),
        ("420mpeg2", ColorSpace::C420Mpeg2),
        ("420paldv", ColorSpace::C420Paldv),
        ("411", ColorSpace::C411),
        ("422", ColorSpace::C422),
        ("444", ColorSpace::C444),
        ("444alpha", ColorSpace::C444Alpha),
    ];
    for (name, cs) in cases {
        let bytes = std::fs::read(dir.join(format!("{name}.y4m"))).unwrap();
        let luma = std::fs::read(dir.join(format!("{name}.luma"))).unwrap();
        let reader = Y4mReader::new(&bytes[..]).unwrap();
        let h = reader.header().clone();
        assert_eq!((h.width, h.height, h.color_space), (17, 11, cs), "{name}");
        assert_eq!(
            h.frame_rate,
            Some(Ratio {
                num: 30000,
                den: 1001
            })
        );
        assert_eq!(h.interlace, Some(Interlace::Progressive));
        assert!(
            h.x_tags.iter().any(|x| x.starts_with("COLORRANGE=")),
            "{name}: {:?}",
            h.x_tags
        );
        let frames: Vec<_> = reader.collect::<Result<_, _>>().unwrap();
        assert_eq!(frames.len(), 3, "{name}");
        assert_eq!(luma.len(), 3 * 17 * 11);
        for (k, f) in frames.iter().enumerate() {
            assert_eq!(
                f.luma.as_raw()[..],
                luma[k * 187..(k + 1) * 187],
                "{name} frame {k}"
            );
            assert_eq!(f.time_s, Some(k as f64 * 1001.0 / 30000.0));
        }
        // testsrc moves: the frames differ, so a reader out of step would be caught.
        assert_ne!(frames[0].luma, frames[1].luma, "{name}");
    }
    for (name, bits) in [("420p10", "10-bit"), ("mono16", "16-bit")] {
        let bytes = std::fs::read(dir.join(format!("{name}.y4m"))).unwrap();
        let msg = decode_message(Y4mReader::new(&bytes[..]).unwrap_err());
        assert!(
            msg.contains(&format!("C{name}")) && msg.contains(bits),
            "{msg}"
        );
    }
}
