//! The G-buffer: what every shading pass reads, whoever filled it.
//!
//! # Layout
//! | binding | attribute | format | contents |
//! |---|---|---|---|
//! | 0 | position | `R32G32B32A32_SFLOAT` | world position xyz, w unused |
//! | 1 | normal | `R32G32B32A32_SFLOAT` | shading normal xyz (need not be unit), w unused |
//! | 2 | tangent | `R32G32B32A32_SFLOAT` | tangent xyz (need not be unit or ⟂ n), w = handedness: bitangent = sign(w)·cross(n, t), w = 0 counts as +1 |
//! | 3 | material | `R32_UINT` | index into the material table; [`BACKGROUND_ID`] marks background |
//!
//!
//! Two optional images hold per-pixel BRDF parameters of glTF metallic-roughness
//! materials ([`PixelMaterial`], written by the raster pass, [`raster`];
//! [`GBuffer::set_pixel_material`]). Every shading pass declares them at bindings 12
//! and 13; its per-pixel variant (`PER_PIXEL_MATERIAL = 1`, chosen by the frame plan
//! when the G-buffer has them) reads them where `pixel_mra.a = 1`, mapping them as
//! the loader maps a material's factors (`pixel_material` in
//! `shaders/include/shading.glsl`; occlusion scales the environment passes' result
//! only). Without them, 1×1 placeholders are bound and never read.
//!
//! | binding | attribute | format | contents |
//! |---|---|---|---|
//! | 12 | pixel_base | `R16G16B16A16_SFLOAT` | linear base colour rgb, a = occlusion |
//! | 13 | pixel_mra | `R16G16B16A16_SFLOAT` | metallic, roughness, anisotropy strength; a = 1 where the pixel's material is metallic-roughness, 0 where its material-table entry applies |
//!
//! 16-bit floats keep 8-bit texture data exactly (11-bit mantissa); these are not
//! compared against f64 geometry, so the 32-bit argument below does not apply.
//!
//! All images stay in `GENERAL` layout. 32-bit floats throughout: the passes are
//! tested against f64 references to 1e-3 and 16-bit attributes would use up that
//! budget on quantization alone.
//!
//! # Invalid pixels
//! A pixel whose position, normal or tangent has a NaN or infinite component, or whose
//! normal or tangent has zero length, shades to radiance 0 (alpha 1); its neighbours are
//! unaffected. A tangent parallel to the normal is replaced by a fallback tangent
//! built from the normal alone (see `shaders/include/frame.glsl`). A material id that
//! is neither background nor in the table shades to magenta (1, 0, 1).
//!
//! One exception, by design: a planned direct pass whose materials are all isotropic
//! (`TANGENT_FRAME = 0`, see [`crate::plan`]) does not read the tangent at all, so a
//! bad tangent does not zero its pixels there; nothing it computes depends on the
//! tangent. The uber pass, and every environment pass, apply the rule above.
//!
//! The analytic generator ([`analytic`]) fills it with exact test geometry; users
//! with their own renderer can [`GBuffer::upload`] theirs or hand their own images
//! of these formats to [`crate::embed::ShadingPass::record`], which moves them to
//! `GENERAL` for its passes and back to the layouts the caller asks for.

pub mod analytic;
pub mod raster;

pub use crate::gpu::BACKGROUND_ID;
use crate::vk::{raw, Context, Image};
use crate::{Error, Result};

/// The G-buffer's images on the device.
pub struct GBuffer {
    /// World position (binding 0).
    pub position: Image,
    /// Shading normal (binding 1).
    pub normal: Image,
    /// Tangent and handedness (binding 2).
    pub tangent: Image,
    /// Material id (binding 3).
    pub material: Image,
    /// The optional per-pixel material images (bindings 12–13), if this G-buffer has
    /// them ([`GBuffer::set_pixel_material`]).
    pixel: Option<PixelMaterial>,
    width: u32,
    height: u32,
}

/// Format of both [`PixelMaterial`] images.
pub const PIXEL_MATERIAL_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;

/// The G-buffer's optional per-pixel material images (module table, bindings 12–13).
pub struct PixelMaterial {
    /// Linear base colour rgb, occlusion in a.
    pub base: Image,
    /// Metallic, roughness, anisotropy strength; a = 1 for a metallic-roughness pixel.
    pub mra: Image,
}

impl PixelMaterial {
    /// Allocates both images, `width` × `height`.
    pub fn new(ctx: &Context, width: u32, height: u32) -> Result<PixelMaterial> {
        let base = Image::new_2d(
            ctx,
            width,
            height,
            PIXEL_MATERIAL_FORMAT,
            "gbuffer.pixel_base",
        )?;
        match Image::new_2d(
            ctx,
            width,
            height,
            PIXEL_MATERIAL_FORMAT,
            "gbuffer.pixel_mra",
        ) {
            Ok(mra) => Ok(PixelMaterial { base, mra }),
            Err(e) => {
                base.destroy(ctx);
                Err(e)
            }
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.base.width()
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.base.height()
    }

    /// Reads both images back as f32 RGBA (base, mra), row-major, row 0 at the top.
    pub fn download(&self, ctx: &Context) -> Result<(RgbaTexels, RgbaTexels)> {
        let read = |img: &Image| -> Result<Vec<[f32; 4]>> {
            let halves: Vec<u16> = bytemuck::pod_collect_to_vec(&img.download(ctx)?);
            Ok(halves
                .chunks_exact(4)
                .map(|c| {
                    [
                        f16_to_f32(c[0]),
                        f16_to_f32(c[1]),
                        f16_to_f32(c[2]),
                        f16_to_f32(c[3]),
                    ]
                })
                .collect())
        };
        Ok((read(&self.base)?, read(&self.mra)?))
    }

    /// Destroys both images, in reverse creation order.
    pub fn destroy(self, ctx: &Context) {
        self.mra.destroy(ctx);
        self.base.destroy(ctx);
    }
}

/// RGBA texels as f32, row-major.
pub type RgbaTexels = Vec<[f32; 4]>;

/// IEEE 754 binary16 → f32 (subnormals, infinities and NaN included).
fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let frac = f32::from(h & 0x3ff);
    sign * match exp {
        0 => frac * (-24f32).exp2(),
        31 if frac == 0.0 => f32::INFINITY,
        31 => f32::NAN,
        e => (1.0 + frac / 1024.0) * ((e - 15) as f32).exp2(),
    }
}

/// A G-buffer in host memory, row-major with row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct CpuGBuffer {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// World positions.
    pub position: Vec<[f32; 4]>,
    /// Shading normals.
    pub normal: Vec<[f32; 4]>,
    /// Tangents, w = handedness.
    pub tangent: Vec<[f32; 4]>,
    /// Material ids.
    pub material: Vec<u32>,
}

impl CpuGBuffer {
    /// An all-background G-buffer.
    pub fn background(width: u32, height: u32) -> CpuGBuffer {
        let n = (width * height) as usize;
        CpuGBuffer {
            width,
            height,
            position: vec![[0.0; 4]; n],
            normal: vec![[0.0; 4]; n],
            tangent: vec![[0.0; 4]; n],
            material: vec![BACKGROUND_ID; n],
        }
    }

    fn check(&self) -> Result<()> {
        let n = self.width as usize * self.height as usize;
        let lens = [
            self.position.len(),
            self.normal.len(),
            self.tangent.len(),
            self.material.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(Error::InvalidArgument(format!(
                "G-buffer of {}x{} needs {n} texels per attribute, got {lens:?} (position, normal, tangent, material)",
                self.width, self.height
            )));
        }
        Ok(())
    }
}

impl GBuffer {
    /// Allocates a G-buffer of `width` × `height`.
    pub fn new(ctx: &Context, width: u32, height: u32) -> Result<GBuffer> {
        let rgba = raw::Format::R32G32B32A32_SFLOAT;
        // Created in binding order; destroyed in reverse by `destroy`, or here when a
        // later one fails (running out of memory must leak nothing).
        let specs = [
            (rgba, "gbuffer.position"),
            (rgba, "gbuffer.normal"),
            (rgba, "gbuffer.tangent"),
            (raw::Format::R32_UINT, "gbuffer.material"),
        ];
        let mut images = Vec::with_capacity(specs.len());
        for (format, name) in specs {
            match Image::new_2d(ctx, width, height, format, name) {
                Ok(image) => images.push(image),
                Err(e) => {
                    for image in images.into_iter().rev() {
                        image.destroy(ctx);
                    }
                    return Err(e);
                }
            }
        }
        let Ok([position, normal, tangent, material]) = <[Image; 4]>::try_from(images) else {
            // The loop above pushed one image per spec or returned.
            return Err(Error::InvalidArgument(
                "G-buffer: an image is missing".into(),
            ));
        };
        Ok(GBuffer {
            position,
            normal,
            tangent,
            material,
            pixel: None,
            width,
            height,
        })
    }

    /// A G-buffer of given images (e.g. a caller's, wrapped by [`Image::borrowed`]),
    /// checked to be of one extent and of the formats of the module table.
    pub fn from_images(
        position: Image,
        normal: Image,
        tangent: Image,
        material: Image,
    ) -> Result<GBuffer> {
        let (width, height) = (position.width(), position.height());
        let rgba = raw::Format::R32G32B32A32_SFLOAT;
        for (img, format) in [
            (&position, rgba),
            (&normal, rgba),
            (&tangent, rgba),
            (&material, raw::Format::R32_UINT),
        ] {
            if (img.width(), img.height()) != (width, height) || img.format() != format {
                return Err(Error::InvalidArgument(format!(
                    "G-buffer image '{}' is {}x{} {:?}; expected {width}x{height} {format:?}",
                    img.name(),
                    img.width(),
                    img.height(),
                    img.format()
                )));
            }
        }
        Ok(GBuffer {
            position,
            normal,
            tangent,
            material,
            pixel: None,
            width,
            height,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Gives the G-buffer its optional per-pixel material images (`None` takes them
    /// away, returning them), checked to be of its extent and of
    /// [`PIXEL_MATERIAL_FORMAT`]. The shading passes of a frame over a G-buffer with
    /// them run their per-pixel variant (`PER_PIXEL_MATERIAL = 1`, [`crate::plan`]).
    pub fn set_pixel_material(
        &mut self,
        pixel: Option<PixelMaterial>,
    ) -> Result<Option<PixelMaterial>> {
        if let Some(p) = &pixel {
            for img in [&p.base, &p.mra] {
                if (img.width(), img.height()) != (self.width, self.height)
                    || img.format() != PIXEL_MATERIAL_FORMAT
                {
                    return Err(Error::InvalidArgument(format!(
                        "per-pixel material image '{}' is {}x{} {:?}; expected {}x{} {PIXEL_MATERIAL_FORMAT:?}",
                        img.name(),
                        img.width(),
                        img.height(),
                        img.format(),
                        self.width,
                        self.height
                    )));
                }
            }
        }
        Ok(std::mem::replace(&mut self.pixel, pixel))
    }

    /// The per-pixel material images, if the G-buffer has them.
    pub fn pixel_material(&self) -> Option<&PixelMaterial> {
        self.pixel.as_ref()
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Uploads a host G-buffer of the same size.
    pub fn upload(&self, ctx: &Context, cpu: &CpuGBuffer) -> Result<()> {
        cpu.check()?;
        if (cpu.width, cpu.height) != (self.width, self.height) {
            return Err(Error::InvalidArgument(format!(
                "G-buffer is {}x{} but the data is {}x{}",
                self.width, self.height, cpu.width, cpu.height
            )));
        }
        self.position
            .upload(ctx, bytemuck::cast_slice(&cpu.position))?;
        self.normal.upload(ctx, bytemuck::cast_slice(&cpu.normal))?;
        self.tangent
            .upload(ctx, bytemuck::cast_slice(&cpu.tangent))?;
        self.material
            .upload(ctx, bytemuck::cast_slice(&cpu.material))
    }

    /// Reads the G-buffer back to host memory.
    pub fn download(&self, ctx: &Context) -> Result<CpuGBuffer> {
        Ok(CpuGBuffer {
            width: self.width,
            height: self.height,
            position: bytemuck::pod_collect_to_vec(&self.position.download(ctx)?),
            normal: bytemuck::pod_collect_to_vec(&self.normal.download(ctx)?),
            tangent: bytemuck::pod_collect_to_vec(&self.tangent.download(ctx)?),
            material: bytemuck::pod_collect_to_vec(&self.material.download(ctx)?),
        })
    }

    /// Destroys the images (the per-pixel ones first, if any), in reverse creation order.
    pub fn destroy(self, ctx: &Context) {
        if let Some(p) = self.pixel {
            p.destroy(ctx);
        }
        self.material.destroy(ctx);
        self.tangent.destroy(ctx);
        self.normal.destroy(ctx);
        self.position.destroy(ctx);
    }
}
