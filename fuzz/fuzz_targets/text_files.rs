//! The text parsers on arbitrary input: OpenCV FileStorage YAML/JSON, camera files (FileStorage
//! and ROS camera_info), rig files, `--params` files (DetectorParameters).
#![no_main]

use libfuzzer_sys::fuzz_target;
use seamark::DetectorParameters;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let _ = seamark::filestorage::parse(text, "fuzz.yml");
    let _ = seamark::pose::parse_camera_file(text, "fuzz.yml");
    let _ = seamark::pose::parse_rig_file(text, "fuzz.json");
    let mut params = DetectorParameters::default();
    if params.read_opencv_file(text, "fuzz.yml").is_ok() {
        let _ = params.validate();
    }
});
