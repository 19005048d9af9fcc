//! An environment map on the GPU: an RGBA32F image with its full mip chain, built on the
//! GPU by `shaders/pass/env_downsample.comp`, and the equirect sampler.
//!
//! # Choices
//!
//! * **RGBA32F, not RGBA16F.** Real maps exceed f16's range (the sun of
//!   `chinese_garden_1k.hdr` peaks at 6.8e4 > 65504, which f16 turns into infinity), and
//!   f16's 11-bit mantissa (~5e-4 relative) would dominate the error of every estimator
//!   compared against the f64 references. Memory is no concern at 1k–4k maps (a 2k×1k map
//!   with its chain is 43 MB). The device must support linear filtering of RGBA32F
//!   (checked in [`GpuEnvMap::upload`]; lavapipe and desktop GPUs do).
//! * **Solid-angle weighted downsampling.** Each level's texel is the solid-angle
//!   weighted mean of the level-0 region under it ([`super::MipLevel::downsample`]), so
//!   every level integrates to the same total radiance and a constant map is the same
//!   constant at every level. Odd sizes use fractional coverage weights.
//! * **Layout GENERAL** throughout (see [`crate::vk::Image`]).
//!
//! In GLSL, bind [`GpuEnvMap::image`] as a [`BindingKind::SampledImage`] and
//! [`GpuEnvMap::sampler`] as a [`BindingKind::Sampler`] and look up with
//! `textureLod(sampler2D(env_tex, env_smp), env_direction_to_uv(d), lod)`
//! (`shaders/include/env.glsl`). Near the u seam, pass an explicit `lod`: implicit
//! derivatives do not exist in compute shaders anyway.

use super::EnvMap;
use crate::gpu::GpuEnvDownsample;
use crate::shader::kernel::{groups_2d, load_pipeline};
use crate::shader::Variant;
use crate::vk::{raw, Binding, BindingKind, Context, Image, Sampler};
use crate::{Error, Result};

/// The shader file of the mip-chain pass.
pub const DOWNSAMPLE_SHADER: &str = "pass/env_downsample.comp";

/// The image format of [`GpuEnvMap::image`].
pub const FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;

const DOWNSAMPLE_BINDINGS: [BindingKind; 2] =
    [BindingKind::StorageImage, BindingKind::StorageImage];

/// An environment map on the GPU. Destroy it with [`GpuEnvMap::destroy`].
#[derive(Debug)]
pub struct GpuEnvMap {
    /// RGBA32F (alpha = 1), `levels` mip levels, every level in layout GENERAL.
    pub image: Image,
    /// The equirect sampler: linear, mip-linear, u repeat, v clamp ([`Sampler::equirect`]).
    pub sampler: Sampler,
    /// Number of mip levels: the full chain down to 1×1.
    pub levels: u32,
    /// Level-0 extent (width, height).
    pub size: (u32, u32),
}

impl GpuEnvMap {
    /// Uploads `map` as level 0 and builds the rest of the mip chain on the GPU (one
    /// submission, one dispatch per level).
    pub fn upload(ctx: &Context, map: &EnvMap) -> Result<GpuEnvMap> {
        check_linear_filtering(ctx)?;
        let (w, h) = (map.width(), map.height());
        let levels = Image::full_mip_count(w, h);
        let image = Image::new_2d_mipped(ctx, w, h, FORMAT, levels, "env map")?;
        let built = build_chain(ctx, &image, map);
        let sampler = built.and_then(|()| Sampler::equirect(ctx, "env map sampler"));
        match sampler {
            Ok(sampler) => Ok(GpuEnvMap {
                image,
                sampler,
                levels,
                size: (w, h),
            }),
            Err(e) => {
                image.destroy(ctx);
                Err(e)
            }
        }
    }

    /// Downloads mip level `level` as rgba texels (row 0 at the top).
    pub fn download_level(&self, ctx: &Context, level: u32) -> Result<Vec<[f32; 4]>> {
        let bytes = self.image.download_level(ctx, level)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// Destroys the sampler and the image (reverse creation order).
    pub fn destroy(self, ctx: &Context) {
        self.sampler.destroy(ctx);
        self.image.destroy(ctx);
    }
}

pub(crate) fn check_linear_filtering(ctx: &Context) -> Result<()> {
    // SAFETY: a plain query on this context's physical device.
    let props = unsafe {
        ctx.instance()
            .get_physical_device_format_properties(ctx.physical_device(), FORMAT)
    };
    let needed = raw::FormatFeatureFlags::SAMPLED_IMAGE
        | raw::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR;
    if props.optimal_tiling_features.contains(needed) {
        Ok(())
    } else {
        Err(Error::InvalidArgument(format!(
            "{} cannot linearly filter {FORMAT:?} images, which environment maps need",
            ctx.device_name()
        )))
    }
}

fn build_chain(ctx: &Context, image: &Image, map: &EnvMap) -> Result<()> {
    let rgba: Vec<[f32; 4]> = map
        .texels()
        .iter()
        .map(|t| [t[0], t[1], t[2], 1.0])
        .collect();
    image.upload_level(ctx, 0, bytemuck::cast_slice(&rgba))?;
    if image.mip_levels() == 1 {
        return Ok(());
    }
    let pipeline = load_pipeline(
        ctx,
        DOWNSAMPLE_SHADER,
        &Variant::default(),
        &DOWNSAMPLE_BINDINGS,
        std::mem::size_of::<GpuEnvDownsample>() as u32,
    )?;
    let recorded = ctx.one_shot("env map mip chain", |cmd| {
        for level in 1..image.mip_levels() {
            let (src_width, src_height) = image.level_extent(level - 1)?;
            let (dst_width, dst_height) = image.level_extent(level)?;
            let push = GpuEnvDownsample {
                src_width,
                src_height,
                dst_width,
                dst_height,
            };
            pipeline.dispatch(
                ctx,
                cmd,
                &[
                    Binding::ImageLevel(image, level - 1),
                    Binding::ImageLevel(image, level),
                ],
                bytemuck::bytes_of(&push),
                groups_2d(dst_width, dst_height),
            )?;
            // Level k is the source of level k + 1 (and everything after reads it).
            ctx.compute_barrier(cmd);
        }
        Ok(())
    });
    pipeline.destroy(ctx);
    recorded
}

/// An environment ready for every strategy: the mip-chained map and its
/// importance-sampling table ([`super::EnvSampling`], for `mis` and `reference`).
#[derive(Debug)]
pub struct GpuEnvironment {
    /// The map with its mip chain and sampler.
    pub map: GpuEnvMap,
    /// The luminance × solid-angle sampling table of the bilinear lookup's footprint
    /// ([`super::EnvSampling::build_bilinear`]), a storage buffer.
    pub sampling: crate::vk::Buffer,
    /// Split-sum data for the `prefiltered` strategy, when built
    /// ([`GpuEnvironment::upload_with_prefiltered`]).
    pub prefiltered: Option<super::prefilter::Prefiltered>,
    /// The `split` strategy's lights and residual, when the map has bright regions
    /// ([`super::EnvSplit::build`]).
    pub split: Option<GpuSplit>,
}

/// The `split` strategy's data on the GPU ([`super::split`]).
#[derive(Debug)]
pub struct GpuSplit {
    /// The residual map with its own mip chain (read by FIS).
    pub residual: GpuEnvMap,
    /// The light map (read at level 0).
    pub lights: GpuEnvMap,
    /// The light map's bilinear-footprint sampling table, followed by the cells of the
    /// per-pixel sampler (`shaders/include/split_lights.glsl`).
    pub light_sampling: crate::vk::Buffer,
    /// Fraction of the map's power in the lights (splits N, [`super::split::sample_counts`]).
    pub light_fraction: f64,
    /// Number of lights.
    pub light_count: usize,
    /// The per-pixel product sampler's blocks where the lights fit it
    /// ([`super::split::LightCells::is_compact`]), else `None`.
    pub compact_cells: Option<u32>,
}

/// The light table's buffer: [`super::EnvSampling::upload`]'s header and table, then
/// the cells of the per-pixel sampler ([`super::split::LightCells::floats`]), then the
/// guide tables (the header's `guide_base`).
fn upload_light_table(
    ctx: &Context,
    table: &super::EnvSampling,
    cells: &super::split::LightCells,
) -> Result<crate::vk::Buffer> {
    let cell_floats = cells.floats();
    // The guide tables after the cells (no alias tables here: split never reads them).
    let header = table.header(table.table().len() + cell_floats.len())?;
    let mut bytes = bytemuck::bytes_of(&header).to_vec();
    bytes.extend_from_slice(bytemuck::cast_slice(table.table()));
    bytes.extend_from_slice(bytemuck::cast_slice(&cell_floats));
    bytes.extend_from_slice(bytemuck::cast_slice(table.guide_floats()));
    crate::vk::Buffer::from_slice(
        ctx,
        &bytes,
        crate::vk::raw::BufferUsageFlags::STORAGE_BUFFER,
        "split light table",
    )
}

impl GpuSplit {
    /// Uploads both parts of `split` and the lights' table.
    pub fn upload(ctx: &Context, split: &super::EnvSplit) -> Result<GpuSplit> {
        let residual = GpuEnvMap::upload(ctx, &split.residual)?;
        let lights = match GpuEnvMap::upload(ctx, &split.light_map) {
            Ok(l) => l,
            Err(e) => {
                residual.destroy(ctx);
                return Err(e);
            }
        };
        let table = super::EnvSampling::build_bilinear(&split.light_map);
        let cells = super::split::LightCells::build(&split.light_map);
        match upload_light_table(ctx, &table, &cells) {
            Ok(light_sampling) => Ok(GpuSplit {
                residual,
                lights,
                light_sampling,
                light_fraction: split.light_fraction,
                light_count: split.lights.len(),
                compact_cells: cells.compact_cells(),
            }),
            Err(e) => {
                lights.destroy(ctx);
                residual.destroy(ctx);
                Err(e)
            }
        }
    }

    /// Destroys the table and both maps (reverse creation order).
    pub fn destroy(self, ctx: &Context) {
        self.light_sampling.destroy(ctx);
        self.lights.destroy(ctx);
        self.residual.destroy(ctx);
    }
}

impl GpuEnvironment {
    /// Uploads `map` and builds its mip chain and sampling table, and the `split`
    /// strategy's parts where the map has bright regions.
    pub fn upload(ctx: &Context, map: &EnvMap) -> Result<GpuEnvironment> {
        let gpu_map = GpuEnvMap::upload(ctx, map)?;
        let mut env = match super::EnvSampling::build_bilinear(map).upload(ctx) {
            Ok(sampling) => GpuEnvironment {
                map: gpu_map,
                sampling,
                prefiltered: None,
                split: None,
            },
            Err(e) => {
                gpu_map.destroy(ctx);
                return Err(e);
            }
        };
        let split = super::EnvSplit::build(map)
            .and_then(|s| s.map(|s| GpuSplit::upload(ctx, &s)).transpose());
        match split {
            Ok(s) => env.split = s,
            Err(e) => {
                env.destroy(ctx);
                return Err(e);
            }
        }
        Ok(env)
    }

    /// Like [`GpuEnvironment::upload`], also building the prefiltered radiance chain,
    /// DFG table and irradiance that the `prefiltered` strategy reads (about a second
    /// on lavapipe, so only when asked for).
    pub fn upload_with_prefiltered(ctx: &Context, map: &EnvMap) -> Result<GpuEnvironment> {
        let mut env = Self::upload(ctx, map)?;
        match super::prefilter::Prefiltered::build(ctx, &env.map, map) {
            Ok(p) => env.prefiltered = Some(p),
            Err(e) => {
                env.destroy(ctx);
                return Err(e);
            }
        }
        Ok(env)
    }

    /// Destroys the prefiltered data, the split, the table and the map (reverse creation order).
    pub fn destroy(self, ctx: &Context) {
        if let Some(p) = self.prefiltered {
            p.destroy(ctx);
        }
        if let Some(s) = self.split {
            s.destroy(ctx);
        }
        self.sampling.destroy(ctx);
        self.map.destroy(ctx);
    }
}
