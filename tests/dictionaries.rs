//! Every marker of every predefined dictionary, in all four rotations, equals OpenCV's `bytesList`
//! (exported by tools/oracle into tests/fixtures/golden/dictionaries.json).

use seamark::PredefinedDictionary;
use serde::Deserialize;
use std::collections::BTreeMap;

#[derive(Deserialize)]
struct Golden {
    marker_size: usize,
    max_correction_bits: u32,
    nbytes: usize,
    bytes_list: Vec<String>,
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn all_rotations_of_all_dictionaries_match_opencv() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/golden/dictionaries.json"
    ))
    .expect("golden dictionaries.json");
    let golden: BTreeMap<String, Golden> = serde_json::from_str(&text).unwrap();
    assert_eq!(golden.len(), PredefinedDictionary::ALL.len());
    let mut checked = 0;
    for d in PredefinedDictionary::ALL {
        let g = &golden[d.name()];
        let dict = d.get();
        assert_eq!(dict.marker_size(), g.marker_size, "{d}");
        assert_eq!(dict.max_correction_bits(), g.max_correction_bits, "{d}");
        assert_eq!(dict.bytes_per_rotation(), g.nbytes, "{d}");
        assert_eq!(dict.len(), g.bytes_list.len(), "{d}");
        for (id, expected) in g.bytes_list.iter().enumerate() {
            // The library computes rotations 1..3 itself from the rotation-0 bits in dictionaries/.
            let bits = dict.marker_bits(id, 0);
            let computed = seamark::dictionary::pack_rotations(&bits, dict.marker_size());
            for r in 0..4 {
                let n = g.nbytes;
                assert_eq!(
                    hex(&computed[r * n..(r + 1) * n]),
                    expected[2 * r * n..2 * (r + 1) * n],
                    "{d} marker {id} rotation {r}"
                );
            }
            assert_eq!(hex(dict.bytes_list_row(id)), *expected, "{d} marker {id}");
            checked += 1;
        }
    }
    // 50+100+250+1000 (4x4) + the same for 5x5, 6x6, 7x7, 1024 original, 30+35+2320+587 AprilTag, 250 MIP.
    assert_eq!(checked, 4 * 1400 + 1024 + 30 + 35 + 2320 + 587 + 250);
}
