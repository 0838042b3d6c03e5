//! The malformed-file corpus (`tests/fixtures/malformed/`, rebuilt by its `make.sh`): each file
//! must give exactly the message in `expected.tsv` — never a panic, never a huge allocation from a
//! header's claims — or, for `OK n points`, read with that many points.

use std::path::Path;

#[test]
fn every_malformed_file_gives_its_message() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/malformed");
    let expected = std::fs::read_to_string(dir.join("expected.tsv")).unwrap();
    let mut checked = 0;
    for line in expected.lines().filter(|l| !l.is_empty()) {
        let (file, want) = line.split_once('\t').expect("file<TAB>message");
        let got = match tankseg_formats::read_path(
            &dir.join(file),
            &Default::default(),
            &mut |_, _| {},
        ) {
            Ok(cloud) => format!("OK {} points", cloud.points.len()),
            Err(e) => e.to_string(),
        };
        assert_eq!(got, want, "{file}");
        checked += 1;
    }
    assert!(checked >= 14, "only {checked} files in the corpus");
}
