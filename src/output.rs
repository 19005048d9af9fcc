//! Writing frames: linear OpenEXR, and tone-mapped sRGB PNG.
//!
//! Tone mapping for PNG: per channel x ↦ x / (1 + x) (Reinhard) after multiplying by
//! the exposure (default 1), then the sRGB transfer function, 8 bits. Background
//! (alpha 0) stays transparent. The EXR keeps the linear radiance untouched.

use std::path::{Path, PathBuf};

use crate::render::Frame;
use crate::{Error, Result};

/// Writes the frame's linear radiance as a 32-bit float RGBA OpenEXR file.
pub fn write_exr(path: &Path, frame: &Frame) -> Result<()> {
    let data: Vec<f32> = frame.pixels.iter().flatten().copied().collect();
    let img = image::Rgba32FImage::from_raw(frame.width, frame.height, data).ok_or_else(|| {
        Error::InvalidArgument(format!(
            "frame buffer does not match {}x{}",
            frame.width, frame.height
        ))
    })?;
    create_parent(path)?;
    img.save_with_format(path, image::ImageFormat::OpenExr)
        .map_err(|source| Error::Image {
            path: path.to_path_buf(),
            source,
        })
}

/// Writes the frame tone-mapped (see the module docs) as an 8-bit sRGB PNG.
pub fn write_png(path: &Path, frame: &Frame, exposure: f32) -> Result<()> {
    let data: Vec<u8> = frame
        .pixels
        .iter()
        .flat_map(|p| {
            let c = |x: f32| (tone_map(x, exposure) * 255.0 + 0.5) as u8;
            [c(p[0]), c(p[1]), c(p[2]), if p[3] > 0.0 { 255 } else { 0 }]
        })
        .collect();
    let img = image::RgbaImage::from_raw(frame.width, frame.height, data).ok_or_else(|| {
        Error::InvalidArgument(format!(
            "frame buffer does not match {}x{}",
            frame.width, frame.height
        ))
    })?;
    create_parent(path)?;
    img.save_with_format(path, image::ImageFormat::Png)
        .map_err(|source| Error::Image {
            path: path.to_path_buf(),
            source,
        })
}

/// The PNG tone map of one linear channel value: Reinhard after the exposure, then
/// sRGB, in [0, 1] (see the module docs). Negative values and NaN map to 0.
pub fn tone_map(x: f32, exposure: f32) -> f32 {
    // NaN never reaches here from the passes; max() maps it to 0 anyway.
    let x = (x * exposure).max(0.0);
    srgb_oetf(x / (1.0 + x))
}

pub use crate::color::srgb_oetf;

/// The EXR and PNG paths for an output path: `out/x.exr` or `out/x.png` → (`out/x.exr`,
/// `out/x.png`). Only those two extensions (any case) are replaced; anything else after
/// a dot is part of the name: `out/alpha_0.05` → `out/alpha_0.05.exr`.
pub fn output_paths(path: &Path) -> (PathBuf, PathBuf) {
    let ours = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("exr") || e.eq_ignore_ascii_case("png"));
    let stem = if ours {
        path.with_extension("")
    } else {
        path.to_path_buf()
    };
    let with = |ext: &str| {
        let mut name = stem.clone().into_os_string();
        name.push(".");
        name.push(ext);
        PathBuf::from(name)
    };
    (with("exr"), with("png"))
}

fn create_parent(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_is_continuous_and_monotone() {
        let a = srgb_oetf(0.003_130_8);
        let b = 1.055 * 0.003_130_8_f32.powf(1.0 / 2.4) - 0.055;
        assert!((a - b).abs() < 1e-4);
        assert!(srgb_oetf(1.0) > 0.999 && srgb_oetf(1.0) < 1.001);
        let mut prev = -1.0;
        for i in 0..=100 {
            let v = srgb_oetf(i as f32 / 100.0);
            assert!(v > prev);
            prev = v;
        }
    }

    #[test]
    fn output_paths_replace_only_exr_and_png() {
        for (given, exr, png) in [
            ("out/a.png", "out/a.exr", "out/a.png"),
            ("out/a.EXR", "out/a.exr", "out/a.png"),
            ("a", "a.exr", "a.png"),
            ("out/alpha_0.05", "out/alpha_0.05.exr", "out/alpha_0.05.png"),
            ("out/v1.2.exr", "out/v1.2.exr", "out/v1.2.png"),
            ("out/x.hdr", "out/x.hdr.exr", "out/x.hdr.png"),
        ] {
            let (e, p) = output_paths(Path::new(given));
            assert_eq!((e.as_path(), p.as_path()), (Path::new(exr), Path::new(png)));
        }
    }
}
