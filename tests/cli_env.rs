//! `burnish render --env`, run as a user would: every strategy renders, bad maps and
//! bad options get errors that name the problem, and NaN texels never reach the image.

use std::path::Path;
#[path = "common/cli.rs"]
mod cli_support;

use cli_support::{assert_clean_failure, burnish, stderr};

/// A small EXR map with a NaN, an infinite and a negative texel.
fn write_bad_texel_map(path: &Path) {
    let (w, h) = (32u32, 16u32);
    let mut data = vec![0.5f32; (w * h * 4) as usize];
    data[4 * 5] = f32::NAN;
    data[4 * 40 + 1] = f32::INFINITY;
    data[4 * 77 + 2] = -3.0;
    image::Rgba32FImage::from_raw(w, h, data)
        .unwrap()
        .save(path)
        .unwrap();
}

#[test]
fn every_strategy_renders_a_finite_image_from_a_map_with_bad_texels() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("bad_texels.exr");
    write_bad_texel_map(&map);
    for strategy in ["prefiltered", "grid", "mc", "fis", "mis", "reference"] {
        let out = dir.path().join(format!("{strategy}.exr"));
        let samples = if strategy == "reference" { "256" } else { "16" };
        let o = burnish(&[
            "render",
            "--scene",
            "sphere",
            "--brdf",
            "ggx_aniso",
            "--size",
            "24x24",
            "--env",
            map.to_str().unwrap(),
            "--strategy",
            strategy,
            "--samples",
            samples,
            "--output",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{strategy}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("replaced 3 texel(s)"),
            "{strategy}: warns about the bad texels: {}",
            stderr(&o)
        );
        let img = image::open(&out).unwrap().into_rgba32f();
        assert!(
            img.pixels()
                .all(|p| p.0.iter().all(|v| v.is_finite() && *v >= 0.0)),
            "{strategy}: finite output"
        );
        assert!(
            img.pixels().any(|p| p.0[0] > 0.0),
            "{strategy}: the sphere is lit"
        );
    }
}

#[test]
fn bad_maps_and_options_get_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.hdr");
    std::fs::write(&empty, b"").unwrap();
    let truncated = dir.path().join("truncated.hdr");
    std::fs::write(
        &truncated,
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 16 +X 32\n\x02\x02",
    )
    .unwrap();
    let text = dir.path().join("notes.hdr");
    std::fs::write(&text, b"these are not pixels").unwrap();
    let render = |env: &Path, extra: &[&str]| {
        let mut args = vec![
            "render",
            "--scene",
            "sphere",
            "--size",
            "16x16",
            "--env",
            env.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--output", "/tmp/burnish-cli-env-unused.exr"]);
        burnish(&args)
    };
    assert_clean_failure(&render(&empty, &[]), "empty.hdr");
    assert_clean_failure(&render(&truncated, &[]), "truncated.hdr");
    assert_clean_failure(&render(&text, &[]), "notes.hdr");
    assert_clean_failure(&render(&dir.path().join("missing.hdr"), &[]), "missing.hdr");
    let good = dir.path().join("good.exr");
    write_bad_texel_map(&good);
    assert_clean_failure(
        &render(&good, &["--strategy", "magic"]),
        "unknown strategy 'magic'",
    );
    assert_clean_failure(&render(&good, &["--samples", "0"]), "--samples 0");
    assert_clean_failure(&render(&good, &["--samples", "100000"]), "--samples 100000");
    assert_clean_failure(&render(&good, &["--lod-bias", "NaN"]), "--lod-bias");
}
