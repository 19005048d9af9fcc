//! Loading environment maps from files: round trips through .hdr and .exr, and bad
//! files (empty, truncated, not an image, non-finite texels) written to a tempdir.

use burnish::env::EnvMap;
use burnish::Error;

fn rgb32f(w: u32, h: u32, texels: &[[f32; 3]]) -> image::Rgb32FImage {
    image::Rgb32FImage::from_raw(w, h, texels.iter().flatten().copied().collect()).unwrap()
}

fn sample_texels(w: u32, h: u32) -> Vec<[f32; 3]> {
    (0..w * h)
        .map(|i| [i as f32 * 0.25, 1.0 + (i % 3) as f32, 1.0e3])
        .collect()
}

#[test]
fn exr_round_trip_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("map.exr");
    let texels = sample_texels(8, 4);
    rgb32f(8, 4, &texels).save(&path).unwrap();
    let (map, report) = EnvMap::load(&path).unwrap();
    assert_eq!(report.replaced(), 0);
    assert_eq!((map.width(), map.height()), (8, 4));
    assert_eq!(map.texels(), &texels[..]);
}

#[test]
fn hdr_round_trip_is_within_rgbe_precision() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("map.hdr");
    let texels = sample_texels(8, 4);
    rgb32f(8, 4, &texels).save(&path).unwrap();
    let (map, _) = EnvMap::load(&path).unwrap();
    assert_eq!((map.width(), map.height()), (8, 4));
    for (got, want) in map.texels().iter().zip(&texels) {
        let scale = want.iter().fold(0.0f32, |m, &v| m.max(v));
        for c in 0..3 {
            // RGBE shares one exponent: 8-bit mantissas relative to the largest channel.
            assert!(
                (got[c] - want[c]).abs() <= scale / 128.0,
                "{got:?} vs {want:?}"
            );
        }
    }
}

#[test]
fn non_finite_and_negative_texels_are_replaced_on_load() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad_texels.exr");
    let mut texels = sample_texels(4, 2);
    texels[1] = [f32::NAN, 0.0, 0.0];
    texels[2] = [0.0, f32::INFINITY, 0.0];
    texels[5] = [0.0, 0.0, -3.0];
    rgb32f(4, 2, &texels).save(&path).unwrap();
    let (map, report) = EnvMap::load(&path).unwrap();
    assert_eq!((report.nan, report.infinite, report.negative), (1, 1, 1));
    for i in [1, 2, 5] {
        assert_eq!(map.texels()[i], [0.0; 3]);
    }
    assert_eq!(map.texels()[0], texels[0]);
    let warning = report.warning(&path.display().to_string()).unwrap();
    assert!(
        warning.contains("bad_texels.exr") && warning.contains("3 texel"),
        "{warning}"
    );
}

fn load_error(name: &str, bytes: &[u8]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    let err = EnvMap::load(&path).expect_err("loading must fail");
    let msg = err.to_string();
    assert!(msg.contains(name), "error must name the file: {msg}");
    msg
}

#[test]
fn empty_file_is_an_error_naming_it() {
    load_error("empty.hdr", &[]);
    load_error("empty.exr", &[]);
}

#[test]
fn truncated_hdr_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("full.hdr");
    rgb32f(64, 32, &sample_texels(64, 32)).save(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    load_error("truncated.hdr", &bytes[..bytes.len() / 2]);
    let exr = dir.path().join("full.exr");
    rgb32f(64, 32, &sample_texels(64, 32)).save(&exr).unwrap();
    let bytes = std::fs::read(&exr).unwrap();
    load_error("truncated.exr", &bytes[..bytes.len() / 2]);
}

#[test]
fn non_image_bytes_are_an_error_naming_the_file() {
    load_error(
        "garbage.hdr",
        b"this is not an image at all, just some text\n",
    );
    load_error("noext", &[0x13, 0x37, 0, 1, 2, 3, 4, 5, 6, 7]);
}

#[test]
fn ldr_image_is_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("photo.png");
    image::RgbImage::new(4, 2).save(&path).unwrap();
    let err = EnvMap::load(&path).unwrap_err();
    assert!(matches!(err, Error::EnvMap { .. }), "{err}");
    assert!(err.to_string().contains("photo.png"), "{err}");
}

#[test]
fn missing_file_is_an_io_error_naming_it() {
    let err = EnvMap::load(std::path::Path::new("/nonexistent/dir/sky.hdr")).unwrap_err();
    assert!(
        matches!(err, Error::Io { .. }) && err.to_string().contains("sky.hdr"),
        "{err}"
    );
}
