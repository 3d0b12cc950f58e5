//! DetectorParameters files written by OpenCV's `writeDetectorParameters` (YAML and JSON, plain
//! and named) are read back with the values OpenCV wrote.

use crate::common;

use seamark::DetectorParameters;
use std::collections::BTreeMap;

#[test]
fn reads_every_file_opencv_wrote() {
    let listing: BTreeMap<String, BTreeMap<String, serde_json::Value>> =
        common::read_golden("detect_params.json");
    assert_eq!(listing.len(), 20);
    for (file, overrides) in &listing {
        let path = common::root().join("tests/fixtures/params").join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut p = DetectorParameters::default();
        p.read_opencv_file(&text, file)
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        // The fields the file holds (writeDetectorParameters writes 25 of the 35).
        let root = seamark::filestorage::parse(&text, file).unwrap();
        let mut map = root.as_map().unwrap();
        if map.len() == 1 {
            map = map[0].1.as_map().unwrap();
        }
        assert_eq!(map.len(), 25, "{file}");
        let mut expected = DetectorParameters::default();
        for (k, v) in overrides {
            if map.iter().any(|(key, _)| key == k) {
                expected.set(k, &v.to_string()).unwrap();
            }
        }
        assert_eq!(p, expected, "{file}");
    }
}

#[test]
fn bad_files_are_errors_naming_file_and_field() {
    let mut p = DetectorParameters::default();
    let e = p
        .read_opencv_file("%YAML:1.0\n---\nadaptiveThreshWinSizeMin: abc\n", "p.yml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("p.yml") && e.contains("adaptiveThreshWinSizeMin") && e.contains("abc"),
        "{e}"
    );
    let e = p
        .read_opencv_file("%YAML:1.0\n---\nminOtsuStdDv: 3\n", "p.yml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("minOtsuStdDv"), "{e}");
    let e = p
        .read_opencv_file("{ \"minOtsuStdDev\": [1, 2] }", "p.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("p.json") && e.contains("minOtsuStdDev"), "{e}");
    assert!(
        p.read_opencv_file("{ \"minOtsuStdDev\": 1", "p.json")
            .is_err()
    );
}
