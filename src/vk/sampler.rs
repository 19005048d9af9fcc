//! Samplers for [`super::Binding::Sampler`] slots (separate from the sampled images they
//! are used with, GLSL `sampler2D(texture, sampler)`).

use ash::vk;

use super::Context;
use crate::error::VkResultExt;
use crate::Result;

/// How a [`Sampler`] treats coordinates outside [0, 1] on one axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AddressMode {
    /// Wrap around (the azimuth of an equirectangular map).
    Repeat,
    /// Clamp to the edge texel (the polar angle of an equirectangular map, lookup tables).
    ClampToEdge,
}

impl AddressMode {
    fn raw(self) -> vk::SamplerAddressMode {
        match self {
            AddressMode::Repeat => vk::SamplerAddressMode::REPEAT,
            AddressMode::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
        }
    }
}

/// A bilinear, mip-linear (trilinear) sampler with every level available
/// (`minLod = 0`, `maxLod = VK_LOD_CLAMP_NONE`) and no anisotropy. Destroy it with
/// [`Sampler::destroy`].
#[derive(Debug)]
pub struct Sampler {
    raw: vk::Sampler,
    name: String,
}

impl Sampler {
    /// Creates a linear/mip-linear sampler with the given address modes for u and v.
    pub fn new(ctx: &Context, u: AddressMode, v: AddressMode, name: &str) -> Result<Sampler> {
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .mipmap_mode(vk::SamplerMipmapMode::LINEAR)
            .address_mode_u(u.raw())
            .address_mode_v(v.raw())
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .min_lod(0.0)
            .max_lod(vk::LOD_CLAMP_NONE)
            .unnormalized_coordinates(false);
        // SAFETY: valid device; anisotropy and compare are off, so no feature is needed.
        let raw = unsafe { ctx.device().create_sampler(&info, None) }.vk("vkCreateSampler")?;
        ctx.set_name(raw, name);
        ctx.resource_created();
        Ok(Sampler {
            raw,
            name: name.into(),
        })
    }

    /// The sampler for equirectangular environment maps: u (azimuth) repeats, v (polar
    /// angle) clamps to the edge, so lookups at the seam blend across it and lookups at
    /// the poles do not wrap to the other pole.
    pub fn equirect(ctx: &Context, name: &str) -> Result<Sampler> {
        Self::new(ctx, AddressMode::Repeat, AddressMode::ClampToEdge, name)
    }

    /// A sampler clamping both axes, for lookup tables.
    pub fn clamped(ctx: &Context, name: &str) -> Result<Sampler> {
        Self::new(
            ctx,
            AddressMode::ClampToEdge,
            AddressMode::ClampToEdge,
            name,
        )
    }

    /// The sampler handle.
    pub fn raw(&self) -> vk::Sampler {
        self.raw
    }

    /// The debug name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Destroys the sampler. The GPU must be done with it.
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: the caller guarantees no pending work uses the sampler.
        unsafe { ctx.device().destroy_sampler(self.raw, None) };
        ctx.resource_destroyed();
    }
}
