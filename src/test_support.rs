//! Helpers of the crate's own tests (the integration tests have theirs in `tests/common`).

use std::path::{Path, PathBuf};

use crate::scenario::LoadedScenario;

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A bundled scenario with text edits applied, parsed as if it were the file `as_name` in
/// `scenarios/`. Every pattern must occur: an edit that no longer matches the bundled file fails
/// the test instead of silently testing the unedited scenario.
pub fn edited_scenario(file: &str, edits: &[(&str, &str)], as_name: &str) -> LoadedScenario {
    let mut text = std::fs::read_to_string(repo().join("scenarios").join(file)).unwrap();
    for (from, to) in edits {
        assert!(
            text.contains(from),
            "scenarios/{file} no longer contains {from:?}"
        );
        text = text.replacen(from, to, 1);
    }
    LoadedScenario::parse(&text, &repo().join("scenarios").join(as_name)).unwrap()
}

/// A PNG file decoded: (width, height, RGB bytes); the pictures are written as RGB.
pub fn png_rgb(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).expect("the PNG exists");
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("a size")];
    let info = reader.next_frame(&mut buf).expect("one frame");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}
