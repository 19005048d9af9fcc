//! Environment maps: equirectangular radiance images, their GPU form with a mip chain,
//! and the tables for importance-sampling them.
//!
//! # Convention (used everywhere: here, [`sampling`], [`gpu`], `shaders/include/env.glsl`)
//!
//! World space is right-handed with **+Y up**. A unit direction `d` has polar angle
//! θ = acos(d.y) ∈ [0, π] (θ = 0 straight up) and azimuth φ = atan2(d.x, −d.z) ∈ [0, 2π)
//! (φ = 0 towards −Z, φ = π/2 towards +X). The map's texture coordinates are
//!
//! * u = φ / (2π), wrapped to [0, 1): the column, left to right;
//! * v = θ / π ∈ [0, 1]: the row, **row 0 at the top** (the zenith), as stored in the file.
//!
//! So −Z is at u = 0, +X at u = 0.25, +Z at u = 0.5, −X at u = 0.75, +Y at v = 0 and
//! −Y at v = 1. The inverse is d = (sin θ sin φ, cos θ, −sin θ cos φ)
//! ([`direction_to_uv`], [`uv_to_direction`]). At the poles (d.x = d.z = 0) u = 0.
//!
//! Texel (x, y) of a W×H map covers u ∈ [x/W, (x+1)/W), v ∈ [y/H, (y+1)/H) and the solid
//! angle Ω(y) = (2π/W)·(cos θ0 − cos θ1) with θ0 = πy/H, θ1 = π(y+1)/H
//! ([`texel_solid_angle`]); the texels of a map sum to exactly 4π. Its value is the
//! radiance (W·sr⁻¹·m⁻², linear, per rgb channel) arriving *from* direction d.
//!
//! Luminance, used for importance sampling, is Rec. 709 / sRGB:
//! Y = 0.2126 R + 0.7152 G + 0.0722 B ([`luminance`]).

pub mod build;
pub mod gpu;
pub mod prefilter;
pub mod reference;
pub mod sampling;
pub mod split;

use std::f64::consts::PI;
use std::path::Path;

use glam::{DVec2, DVec3};

use crate::{Error, Result};

pub use gpu::{GpuEnvMap, GpuEnvironment, GpuSplit};
pub use sampling::{EnvSample, EnvSampling};
pub use split::EnvSplit;

/// Maps a direction (need not be normalized, must be non-zero) to equirectangular
/// (u, v) per the module convention: u ∈ [0, 1), v ∈ [0, 1].
pub fn direction_to_uv(d: DVec3) -> DVec2 {
    let d = d.normalize();
    // atan2(0, −0) is π, not 0: the poles get u = 0 explicitly (as in env.glsl).
    let mut u = if d.x == 0.0 && d.z == 0.0 {
        0.0
    } else {
        d.x.atan2(-d.z) / (2.0 * PI)
    };
    // atan2 is in [−π, π]; wrap to [0, 1). `u + 1` can round to exactly 1 for tiny
    // negative u, which is the same column as 0.
    if u < 0.0 {
        u += 1.0;
    }
    if u >= 1.0 {
        u = 0.0;
    }
    DVec2::new(u, d.y.clamp(-1.0, 1.0).acos() / PI)
}

/// Maps equirectangular (u, v) to the unit direction per the module convention.
pub fn uv_to_direction(uv: DVec2) -> DVec3 {
    let phi = 2.0 * PI * uv.x;
    let theta = PI * uv.y;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    DVec3::new(st * sp, ct, -st * cp)
}

/// cos θ0 − cos θ1 for 0 ≤ θ0 ≤ θ1 ≤ π, computed as 2 sin((θ0+θ1)/2) sin((θ1−θ0)/2):
/// the direct difference cancels catastrophically for thin bands near the poles (in f32
/// on the GPU it would lose most digits of a 1k map's top row).
pub fn cos_difference(theta0: f64, theta1: f64) -> f64 {
    2.0 * (0.5 * (theta0 + theta1)).sin() * (0.5 * (theta1 - theta0)).sin()
}

/// The solid angle (sr) of one texel in row `row` of a `width`×`height` equirectangular
/// map: (2π/W)·(cos θ0 − cos θ1) for the row's polar range [πy/H, π(y+1)/H].
pub fn texel_solid_angle(row: u32, width: u32, height: u32) -> f64 {
    let h = f64::from(height);
    let t0 = PI * f64::from(row) / h;
    let t1 = PI * f64::from(row + 1) / h;
    2.0 * PI / f64::from(width) * cos_difference(t0, t1)
}

/// Rec. 709 luminance of linear rgb.
pub fn luminance(rgb: [f32; 3]) -> f64 {
    0.2126 * f64::from(rgb[0]) + 0.7152 * f64::from(rgb[1]) + 0.0722 * f64::from(rgb[2])
}

/// What loading (or building) a map had to fix: texels whose channels were NaN,
/// infinite or negative are replaced by 0 (the whole texel, so no hue shift is
/// invented) and counted here. Callers print [`LoadReport::warning`] when it is `Some`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadReport {
    /// Texels with at least one NaN channel.
    pub nan: usize,
    /// Texels with an infinite channel (and no NaN).
    pub infinite: usize,
    /// Texels with a negative channel (and no NaN or infinity).
    pub negative: usize,
}

impl LoadReport {
    /// Number of texels replaced by 0.
    pub fn replaced(&self) -> usize {
        self.nan + self.infinite + self.negative
    }

    /// A one-line warning naming `what` (e.g. the file), or `None` if nothing was replaced.
    pub fn warning(&self, what: &str) -> Option<String> {
        (self.replaced() > 0).then(|| {
            format!(
                "warning: environment map {what}: replaced {} texel(s) by 0 ({} NaN, {} infinite, {} negative)",
                self.replaced(),
                self.nan,
                self.infinite,
                self.negative
            )
        })
    }
}

/// An equirectangular environment map on the CPU: linear rgb radiance, rows top (v = 0)
/// to bottom, every texel finite and non-negative.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvMap {
    width: u32,
    height: u32,
    texels: Vec<[f32; 3]>,
}

/// Longest side of an environment map burnish loads (Vulkan's common
/// `maxImageDimension2D`; the device's own limit is checked again at upload).
pub const MAX_ENV_SIDE: u32 = 16384;

/// Most texels of an environment map burnish loads: 16384×8192, an equirectangular
/// map at the longest side. (The `image` crate's default 512 MiB allocation limit
/// also applies while decoding.)
pub const MAX_ENV_TEXELS: u64 = 16384 * 8192;

impl EnvMap {
    /// Builds a map from row-major texels (row 0 at the top), replacing NaN, infinite or
    /// negative texels by 0 and reporting how many there were. Fails with
    /// [`Error::InvalidArgument`] for a zero extent or a length that is not width × height.
    pub fn from_texels(
        width: u32,
        height: u32,
        mut texels: Vec<[f32; 3]>,
    ) -> Result<(EnvMap, LoadReport)> {
        if width == 0 || height == 0 || texels.len() as u64 != u64::from(width) * u64::from(height)
        {
            return Err(Error::InvalidArgument(format!(
                "environment map of {width}x{height} texels given {} texels",
                texels.len()
            )));
        }
        let mut report = LoadReport::default();
        for t in &mut texels {
            let counter = if t.iter().any(|c| c.is_nan()) {
                &mut report.nan
            } else if t.iter().any(|c| c.is_infinite()) {
                &mut report.infinite
            } else if t.iter().any(|&c| c < 0.0) {
                &mut report.negative
            } else {
                continue;
            };
            *counter += 1;
            *t = [0.0; 3];
        }
        Ok((
            EnvMap {
                width,
                height,
                texels,
            },
            report,
        ))
    }

    /// Loads an equirectangular Radiance `.hdr` or OpenEXR `.exr` file (the format is
    /// detected from the contents, falling back to the extension; EXR alpha is dropped).
    ///
    /// Errors name the file: [`Error::Io`] when it cannot be opened, [`Error::Image`]
    /// when it is empty, truncated or not decodable, [`Error::EnvMap`] when it decodes
    /// but is not an HDR/EXR image.
    pub fn load(path: &Path) -> Result<(EnvMap, LoadReport)> {
        let io = |source| Error::Io {
            path: path.to_path_buf(),
            source,
        };
        let reader = image::ImageReader::open(path)
            .map_err(io)?
            .with_guessed_format()
            .map_err(io)?;
        Self::decode(reader, path, MAX_ENV_TEXELS)
    }

    /// Like [`EnvMap::load`] for the contents of a file named `path` (format from the
    /// contents, falling back to the name's extension).
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<(EnvMap, LoadReport)> {
        Self::from_bytes_within(bytes, path, MAX_ENV_TEXELS)
    }

    /// [`EnvMap::from_bytes`] refusing, from the header and before decoding, a map of
    /// more than `max_texels` texels; the entry point of the `env_hdr` and `env_exr`
    /// fuzz targets (`fuzz/`), which pass a small cap so that a few bytes declaring a
    /// large image (legal, but slow to decode) do not read as a hang.
    pub fn from_bytes_within(
        bytes: &[u8],
        path: &Path,
        max_texels: u64,
    ) -> Result<(EnvMap, LoadReport)> {
        let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|source| Error::Io {
                path: path.to_path_buf(),
                source,
            })?;
        if reader.format().is_none() {
            if let Ok(format) = image::ImageFormat::from_path(path) {
                reader.set_format(format);
            }
        }
        Self::decode(reader, path, max_texels)
    }

    fn decode<R: std::io::BufRead + std::io::Seek>(
        reader: image::ImageReader<R>,
        path: &Path,
        max_texels: u64,
    ) -> Result<(EnvMap, LoadReport)> {
        match reader.format() {
            Some(image::ImageFormat::Hdr | image::ImageFormat::OpenExr) => {}
            other => {
                return Err(Error::EnvMap {
                    path: path.to_path_buf(),
                    message: match other {
                        Some(f) => format!("is {f:?}, not a Radiance .hdr or OpenEXR file"),
                        None => "is not a recognisable Radiance .hdr or OpenEXR file".into(),
                    },
                })
            }
        }
        let image_error = |source| Error::Image {
            path: path.to_path_buf(),
            source,
        };
        let decoder = reader.into_decoder().map_err(image_error)?;
        let (w, h) = image::ImageDecoder::dimensions(&decoder);
        let max_side = MAX_ENV_SIDE.min(max_texels.min(u64::from(u32::MAX)) as u32);
        if w > max_side || h > max_side || u64::from(w) * u64::from(h) > max_texels {
            return Err(Error::EnvMap {
                path: path.to_path_buf(),
                message: format!(
                    "is {w}x{h}: burnish loads maps of at most {max_side} texels a side and \
                     {max_texels} texels in all"
                ),
            });
        }
        let decoded = image::DynamicImage::from_decoder(decoder).map_err(image_error)?;
        let rgb = decoded.into_rgb32f();
        let (width, height) = rgb.dimensions();
        let texels: Vec<[f32; 3]> = rgb.pixels().map(|p| p.0).collect();
        Self::from_texels(width, height, texels).map_err(|e| Error::EnvMap {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// A map of constant radiance `radiance` (negative or non-finite channels become 0).
    pub fn constant(radiance: [f32; 3], width: u32, height: u32) -> Result<EnvMap> {
        let n = u64::from(width) * u64::from(height);
        Self::from_texels(width, height, vec![radiance; n as usize]).map(|(m, _)| m)
    }

    /// The synthetic sun map the tests and built-in benchmark suites use: 128×64, a
    /// sun of radiance 6.8e4 (about chinese_garden's) and angular radius 0.01 in
    /// direction (0.3, 0.8, 0.5), over a dim blue sky (0.02, 0.03, 0.05). Its energy
    /// is concentrated in one texel, the hard case for every strategy.
    pub fn synthetic_sun() -> Result<EnvMap> {
        Self::sun(
            128,
            64,
            glam::DVec3::new(0.3, 0.8, 0.5),
            0.01,
            [6.8e4; 3],
            [0.02, 0.03, 0.05],
        )
    }

    /// The `split` strategy's sun map (issue 15): 256×128, a sun of radiance 1e4 and
    /// angular radius 2° towards (0.3, 0.8, 0.5) over a dim sky gradient with five soft
    /// coloured patches (radiance up to ~6), so the residual has structure to filter.
    pub fn synthetic_sun_sky() -> Result<EnvMap> {
        let (w, h) = (256u32, 128u32);
        let patches = [
            (DVec3::new(0.0, 0.2, 1.0), DVec3::new(6.0, 1.0, 0.3), 0.05),
            (DVec3::new(0.7, 0.4, 0.5), DVec3::new(0.4, 4.0, 0.8), 0.03),
            (DVec3::new(-0.6, 0.5, 0.4), DVec3::new(0.5, 0.8, 5.0), 0.04),
            (DVec3::new(0.3, -0.6, 0.7), DVec3::new(3.0, 3.0, 0.5), 0.03),
            (DVec3::new(-0.2, 0.9, -0.3), DVec3::new(2.0, 2.0, 2.0), 0.06),
        ];
        let sun = DVec3::new(0.3, 0.8, 0.5).normalize();
        let cos_r = 2.0f64.to_radians().cos();
        let mut texels = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let d = uv_to_direction(DVec2::new(
                    (f64::from(x) + 0.5) / f64::from(w),
                    (f64::from(y) + 0.5) / f64::from(h),
                ));
                let mut l = if d.dot(sun) >= cos_r {
                    DVec3::splat(1e4)
                } else {
                    DVec3::new(0.1, 0.15, 0.25) * (0.5 + 0.5 * d.y.max(0.0))
                };
                for (c, rgb, width) in patches {
                    l += rgb * (-(1.0 - d.dot(c.normalize())) / width).exp();
                }
                texels.push([l.x as f32, l.y as f32, l.z as f32]);
            }
        }
        Self::from_texels(w, h, texels).map(|(m, _)| m)
    }

    /// A synthetic sun for tests: radiance `sky` everywhere except a disc of angular
    /// radius `radius` (radians) around `direction`, which has radiance `sun`. A texel is
    /// in the disc when its centre is; the texel containing `direction` always is, so a
    /// disc smaller than a texel is still one texel.
    pub fn sun(
        width: u32,
        height: u32,
        direction: DVec3,
        radius: f64,
        sun: [f32; 3],
        sky: [f32; 3],
    ) -> Result<EnvMap> {
        let mut map = Self::constant(sky, width, height)?;
        let dir = direction.normalize();
        let cos_r = radius.cos();
        for y in 0..height {
            for x in 0..width {
                if map.texel_center_direction(x, y).dot(dir) >= cos_r {
                    map.texels[(y * width + x) as usize] = sun;
                }
            }
        }
        let (x, y) = map.texel_of(dir);
        map.texels[(y * width + x) as usize] = sun;
        Ok(map)
    }

    /// Width (texels along u).
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height (texels along v).
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texels, row-major, row 0 at the top.
    pub fn texels(&self) -> &[[f32; 3]] {
        &self.texels
    }

    /// Texel (x, y).
    pub fn texel(&self, x: u32, y: u32) -> [f32; 3] {
        self.texels[(y * self.width + x) as usize]
    }

    /// The direction through the centre of texel (x, y).
    pub fn texel_center_direction(&self, x: u32, y: u32) -> DVec3 {
        uv_to_direction(DVec2::new(
            (f64::from(x) + 0.5) / f64::from(self.width),
            (f64::from(y) + 0.5) / f64::from(self.height),
        ))
    }

    /// The texel (x, y) whose footprint contains direction `d`.
    pub fn texel_of(&self, d: DVec3) -> (u32, u32) {
        let uv = direction_to_uv(d);
        let x = ((uv.x * f64::from(self.width)) as u32).min(self.width - 1);
        let y = ((uv.y * f64::from(self.height)) as u32).min(self.height - 1);
        (x, y)
    }

    /// Radiance from direction `d` with the filtering the GPU sampler applies at level 0:
    /// bilinear between texel centres, u repeating, v clamped to the edge rows.
    pub fn radiance(&self, d: DVec3) -> DVec3 {
        let uv = direction_to_uv(d);
        let (w, h) = (i64::from(self.width), i64::from(self.height));
        let x = uv.x * w as f64 - 0.5;
        let y = uv.y * h as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let fetch = |xi: i64, yi: i64| {
            let t = self.texel(xi.rem_euclid(w) as u32, yi.clamp(0, h - 1) as u32);
            DVec3::new(f64::from(t[0]), f64::from(t[1]), f64::from(t[2]))
        };
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = fetch(x0, y0).lerp(fetch(x0 + 1, y0), fx);
        let bottom = fetch(x0, y0 + 1).lerp(fetch(x0 + 1, y0 + 1), fx);
        top.lerp(bottom, fy)
    }

    /// The solid-angle-weighted mean radiance over the sphere, (1/4π) ∫ L dω, in f64.
    pub fn mean_radiance(&self) -> DVec3 {
        let mut sum = DVec3::ZERO;
        for y in 0..self.height {
            let omega = texel_solid_angle(y, self.width, self.height);
            for x in 0..self.width {
                let t = self.texel(x, y);
                sum += omega * DVec3::new(f64::from(t[0]), f64::from(t[1]), f64::from(t[2]));
            }
        }
        sum / (4.0 * PI)
    }

    /// The f64 CPU reference of the mip chain [`GpuEnvMap::upload`] builds: level 0 is
    /// the map, each further level the solid-angle-weighted box filter of the previous
    /// one (see [`gpu`]), down to 1×1.
    pub fn mip_chain_reference(&self) -> Vec<MipLevel> {
        let level0 = MipLevel {
            width: self.width,
            height: self.height,
            texels: self
                .texels
                .iter()
                .map(|t| [f64::from(t[0]), f64::from(t[1]), f64::from(t[2])])
                .collect(),
        };
        let mut chain = vec![level0];
        while let Some(next) = chain.last().and_then(MipLevel::downsample) {
            chain.push(next);
        }
        chain
    }
}

/// One level of [`EnvMap::mip_chain_reference`]: rgb in f64, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct MipLevel {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// rgb texels.
    pub texels: Vec<[f64; 3]>,
}

impl MipLevel {
    /// The next level (`None` at 1×1): extent `max(1, d / 2)` per axis, each texel the
    /// solid-angle-weighted average of the source region its footprint covers, with
    /// fractional weights where the footprint cuts a source texel (odd sizes), clamped to
    /// the range of the texels it averages. Mirrors `shaders/pass/env_downsample.comp`.
    pub fn downsample(&self) -> Option<MipLevel> {
        let (sw, sh) = (self.width, self.height);
        if sw == 1 && sh == 1 {
            return None;
        }
        let (dw, dh) = crate::vk::Image::mip_extent(sw, sh, 1);
        let mut texels = Vec::with_capacity((dw * dh) as usize);
        // Integer footprints as in the shader: destination texel i covers
        // [i·sw, (i+1)·sw) in units of 1/dw source texels.
        let unit_theta = PI / (f64::from(sh) * f64::from(dh));
        for j in 0..dh {
            let (fy0, fy1) = (j * sh, (j + 1) * sh);
            for i in 0..dw {
                let (fx0, fx1) = (i * sw, (i + 1) * sw);
                let mut sum = [0.0f64; 3];
                let mut wsum = 0.0;
                let mut lo = [f64::INFINITY; 3];
                let mut hi = [f64::NEG_INFINITY; 3];
                for y in (fy0 / dh..sh).take_while(|y| y * dh < fy1) {
                    let a = fy0.max(y * dh);
                    let b = fy1.min((y + 1) * dh);
                    let wy = cos_difference(unit_theta * f64::from(a), unit_theta * f64::from(b));
                    for x in (fx0 / dw..sw).take_while(|x| x * dw < fx1) {
                        let wx = f64::from(fx1.min((x + 1) * dw) - fx0.max(x * dw));
                        let w = wx * wy;
                        if w <= 0.0 {
                            continue;
                        }
                        let t = self.texels[(y * sw + x) as usize];
                        for c in 0..3 {
                            sum[c] += w * t[c];
                            lo[c] = lo[c].min(t[c]);
                            hi[c] = hi[c].max(t[c]);
                        }
                        wsum += w;
                    }
                }
                texels.push(std::array::from_fn(|c| (sum[c] / wsum).clamp(lo[c], hi[c])));
            }
        }
        Some(MipLevel {
            width: dw,
            height: dh,
            texels,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-12
    }

    #[test]
    fn convention_axes() {
        let uv = |x, y, z| direction_to_uv(DVec3::new(x, y, z));
        assert!((uv(0.0, 0.0, -1.0) - DVec2::new(0.0, 0.5)).length() < 1e-15);
        assert!((uv(1.0, 0.0, 0.0) - DVec2::new(0.25, 0.5)).length() < 1e-15);
        assert!((uv(0.0, 0.0, 1.0) - DVec2::new(0.5, 0.5)).length() < 1e-15);
        assert!((uv(-1.0, 0.0, 0.0) - DVec2::new(0.75, 0.5)).length() < 1e-15);
        assert_eq!(uv(0.0, 1.0, 0.0), DVec2::new(0.0, 0.0));
        assert_eq!(uv(0.0, -1.0, 0.0), DVec2::new(0.0, 1.0));
        // Just left of the seam wraps into [0, 1).
        let u = uv(-1e-9, 0.0, -1.0).x;
        assert!((0.0..1.0).contains(&u) && u > 0.999, "{u}");
        assert!(close(
            uv_to_direction(DVec2::new(0.25, 0.5)),
            DVec3::new(1.0, 0.0, 0.0)
        ));
        assert!(close(
            uv_to_direction(DVec2::new(0.0, 0.0)),
            DVec3::new(0.0, 1.0, 0.0)
        ));
    }

    #[test]
    fn uv_and_direction_are_inverses() {
        let mut state = 0x1234_5678_9abc_def0u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..10_000 {
            let uv = DVec2::new(next(), next() * 0.998 + 0.001);
            let d = uv_to_direction(uv);
            assert!((d.length() - 1.0).abs() < 1e-14);
            let back = direction_to_uv(d);
            let du = (back.x - uv.x).abs();
            assert!(du.min(1.0 - du) < 1e-12 && (back.y - uv.y).abs() < 1e-12);
            let d2 = DVec3::new(next() - 0.5, next() - 0.5, next() - 0.5);
            assert!(close(uv_to_direction(direction_to_uv(d2)), d2.normalize()));
        }
    }

    #[test]
    fn texel_solid_angles_sum_to_the_sphere() {
        for (w, h) in [(1, 1), (8, 4), (7, 3), (1024, 512)] {
            let total: f64 = (0..h).map(|y| texel_solid_angle(y, w, h)).sum::<f64>() * w as f64;
            assert!((total - 4.0 * PI).abs() < 1e-12, "{w}x{h}: {total}");
        }
        // The product form agrees with the direct difference where that is accurate.
        let direct = (2.0 * PI / 8.0) * ((PI / 4.0).cos() - (PI / 2.0).cos());
        assert!((texel_solid_angle(1, 8, 4) - direct).abs() < 1e-15);
    }

    #[test]
    fn non_finite_and_negative_texels_are_replaced_and_counted() {
        let texels = vec![
            [1.0, 2.0, 3.0],
            [f32::NAN, 1.0, 1.0],
            [f32::INFINITY, 1.0, 1.0],
            [1.0, f32::NEG_INFINITY, f32::NAN],
            [-0.5, 1.0, 1.0],
            [0.0, 0.0, 0.0],
        ];
        let (map, report) = EnvMap::from_texels(3, 2, texels).unwrap();
        assert_eq!(
            report,
            LoadReport {
                nan: 2,
                infinite: 1,
                negative: 1
            }
        );
        assert_eq!(report.replaced(), 4);
        assert!(report.warning("x.exr").unwrap().contains("x.exr"));
        assert_eq!(map.texel(0, 0), [1.0, 2.0, 3.0]);
        assert!(map.texels()[1..5].iter().all(|t| *t == [0.0; 3]));
        assert!(EnvMap::from_texels(3, 2, vec![[0.0; 3]; 5]).is_err());
        assert!(EnvMap::from_texels(0, 2, vec![]).is_err());
        assert_eq!(LoadReport::default().warning("x"), None);
    }

    #[test]
    fn sun_map_has_a_bright_disc() {
        let dir = DVec3::new(0.3, 0.8, -0.2);
        let map = EnvMap::sun(64, 32, dir, 0.001, [1e5; 3], [0.1; 3]).unwrap();
        let bright = map.texels().iter().filter(|t| t[0] > 1.0).count();
        assert_eq!(bright, 1, "a disc smaller than a texel is one texel");
        let (x, y) = map.texel_of(dir);
        assert_eq!(map.texel(x, y), [1e5; 3]);
        let wide = EnvMap::sun(64, 32, dir, 0.3, [1e5; 3], [0.1; 3]).unwrap();
        assert!(wide.texels().iter().filter(|t| t[0] > 1.0).count() > 10);
    }

    #[test]
    fn bilinear_radiance_matches_texels_at_centres_and_wraps() {
        let texels: Vec<[f32; 3]> = (0..8).map(|i| [i as f32, 0.0, 1.0]).collect();
        let (map, _) = EnvMap::from_texels(4, 2, texels).unwrap();
        for y in 0..2 {
            for x in 0..4 {
                let got = map.radiance(map.texel_center_direction(x, y));
                assert!((got.x - f64::from(map.texel(x, y)[0])).abs() < 1e-9);
            }
        }
        // On the seam (u = 0), between columns 3 and 0 of row 0: (3 + 0) / 2.
        let seam = map.radiance(uv_to_direction(DVec2::new(0.0, 0.25)));
        assert!((seam.x - 1.5).abs() < 1e-9, "{seam}");
        // Above row 0's centres v is clamped to row 0.
        let top = map.radiance(uv_to_direction(DVec2::new(0.125, 0.05)));
        assert!((top.x - 0.0).abs() < 1e-9, "{top}");
    }

    #[test]
    fn mip_reference_of_constant_map_is_constant() {
        for (w, h) in [(16, 8), (7, 5), (1, 3)] {
            let map = EnvMap::constant([0.3, 1.7, 2.5e4], w, h).unwrap();
            let chain = map.mip_chain_reference();
            assert_eq!(
                chain.len() as u32,
                crate::vk::Image::full_mip_count(w, h),
                "{w}x{h}"
            );
            for level in &chain {
                for t in &level.texels {
                    assert_eq!(*t, [0.3f32 as f64, 1.7f32 as f64, 2.5e4], "{w}x{h}");
                }
            }
        }
    }

    #[test]
    fn mip_reference_preserves_the_mean_for_odd_sizes() {
        // Exact coverage weights make every level integrate to the same total.
        let texels: Vec<[f32; 3]> = (0..7 * 5).map(|i| [(i % 11) as f32, 1.0, 0.0]).collect();
        let (map, _) = EnvMap::from_texels(7, 5, texels).unwrap();
        let mean = map.mean_radiance().x;
        for level in map.mip_chain_reference() {
            let m: f64 = (0..level.height)
                .map(|y| {
                    texel_solid_angle(y, level.width, level.height)
                        * (0..level.width)
                            .map(|x| level.texels[(y * level.width + x) as usize][0])
                            .sum::<f64>()
                })
                .sum::<f64>()
                / (4.0 * PI);
            // The min/max clamp never engages here, so the mean is preserved exactly.
            assert!(
                (m - mean).abs() < 1e-12 * mean,
                "{}x{}: {m} vs {mean}",
                level.width,
                level.height
            );
        }
    }
}
