//! The y4m reader on an arbitrary stream: header, frame headers, planes of every colour space,
//! truncation, reading and skipping frames.
#![no_main]

use libfuzzer_sys::fuzz_target;
use seamark::y4m::{Y4mLimits, Y4mReader};

fuzz_target!(|data: &[u8]| {
    let limits = Y4mLimits {
        max_pixels: 1 << 20,
        ..Y4mLimits::default()
    };
    let Ok(mut reader) = Y4mReader::with_limits(std::io::Cursor::new(data), limits) else {
        return;
    };
    let (w, h) = (reader.header().width, reader.header().height);
    for k in 0..64 {
        let r = if k % 3 == 2 {
            reader.skip_frame().map(|f| f.map(|_| ()))
        } else {
            reader
                .read_frame()
                .map(|f| f.map(|f| assert_eq!((f.luma.width(), f.luma.height()), (w, h))))
        };
        if !matches!(r, Ok(Some(()))) {
            break;
        }
    }
});
