//! The raster G-buffer pass (`shaders/pass/gbuffer_raster.vert` + `.frag`): triangle
//! meshes (from glTF, [`crate::scene::gltf`]) drawn with a depth test into the G-buffer
//! of the module table, the same contents the analytic generator writes: world
//! position (w = 1), unit shading normal, tangent (the anisotropy direction) with the
//! bitangent sign in w, material id; [`super::BACKGROUND_ID`] where nothing is drawn.
//!
//! Shape of the pass, like the shading pass of [`crate::embed`]: [`RasterGBufferPass`]
//! is created once; [`RasterGBufferPass::record`] records into a given command buffer,
//! over given G-buffer images (in GENERAL, left in GENERAL). It renders into its own
//! colour attachments ([`RasterTargets`]) and copies them into the G-buffer images, so
//! those stay plain storage images.
//!
//! Textures: a draw's normal texture (glTF `normalTexture`) and anisotropy texture
//! (KHR_materials_anisotropy's direction, RG) are sampled here, with their
//! KHR_texture_transform and UV set, and change the normal and tangent written; they
//! are RGBA8 images with a box-filtered mip chain made on the host, sampled linearly
//! with repeat (glTF's sampler objects are not read).
//!
//! Per-pixel BRDF parameters: the fragment stage also writes the two optional G-buffer
//! images of [`super::PixelMaterial`] (base colour and occlusion; metallic, roughness,
//! anisotropy strength and a "metallic-roughness material" flag) from each draw's
//! factors and its base colour, metallic-roughness, occlusion and anisotropy (B)
//! textures. The push block is full (128 bytes, the common `maxPushConstantsSize`), so
//! these per-draw values live in a per-draw table image ([`RASTER_DRAW_TABLE_BINDING`],
//! one row per draw, found through the draw's `firstInstance`). Base colour textures
//! are sRGB: decoded to linear `R32G32B32A32_SFLOAT` on the host, their mip chain
//! filtered in linear space.
//!
//! Camera: the projection reproduces [`Camera::to_gpu`]'s rays exactly (pixel centres,
//! row 0 at the top), so a mesh and the analytic primitive it approximates land on the
//! same pixels. Depth runs over the scene's bounds (`depth_range`).

use glam::{Mat4, Vec3, Vec4};

use super::{GBuffer, PixelMaterial};
use crate::gpu::{
    RASTER_ANISOTROPY_MAP, RASTER_ANISOTROPY_TEXTURE_BINDING, RASTER_ANISOTROPY_UV1,
    RASTER_BASE_COLOR_TEXTURE_BINDING, RASTER_DOUBLE_SIDED, RASTER_DRAW_TABLE_BINDING,
    RASTER_DRAW_TEXELS, RASTER_MATERIAL_BITS, RASTER_METALLIC_ROUGHNESS_TEXTURE_BINDING,
    RASTER_NORMAL_MAP, RASTER_NORMAL_TEXTURE_BINDING, RASTER_NORMAL_UV1,
    RASTER_OCCLUSION_TEXTURE_BINDING, RASTER_ROW_BASE_MAP, RASTER_ROW_BASE_UV1,
    RASTER_ROW_METALLIC_ROUGHNESS, RASTER_ROW_MR_MAP, RASTER_ROW_MR_UV1, RASTER_ROW_OCCLUSION_MAP,
    RASTER_ROW_OCCLUSION_UV1, RASTER_SAMPLER_BINDING,
};
use crate::scene::Camera;
use crate::shader;
use crate::vk::{
    raw, AddressMode, Attachment, Buffer, Context, Framebuffer, GraphicsDesc, GraphicsPipeline,
    Image, Sampler, VertexAttribute,
};
use crate::{Error, Result};

/// The vertex shader of this pass.
pub const VERTEX_SHADER: &str = "pass/gbuffer_raster.vert";
/// The fragment shader of this pass.
pub const FRAGMENT_SHADER: &str = "pass/gbuffer_raster.frag";
/// Its variant without the per-pixel material attachments (the same source,
/// `shaders/include/gbuffer_raster.glsl`, with `RASTER_GEOMETRY_ONLY`).
pub const GEOMETRY_FRAGMENT_SHADER: &str = "pass/gbuffer_raster_geometry.frag";
/// Colour attachments of the pipeline without the per-pixel material ones.
const GEOMETRY_COLORS: usize = 4;

const RGBA: raw::Format = raw::Format::R32G32B32A32_SFLOAT;
const COLOR_FORMATS: [raw::Format; 6] = [
    RGBA,
    RGBA,
    RGBA,
    raw::Format::R32_UINT,
    super::PIXEL_MATERIAL_FORMAT,
    super::PIXEL_MATERIAL_FORMAT,
];
const DEPTH_FORMAT: raw::Format = raw::Format::D32_SFLOAT;

/// One world-space vertex.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// World position.
    pub position: [f32; 3],
    /// World normal (need not be unit).
    pub normal: [f32; 3],
    /// World tangent xyz, w = bitangent sign (glTF's TANGENT convention).
    pub tangent: [f32; 4],
    /// TEXCOORD_0 in xy, TEXCOORD_1 in zw (0 where absent).
    pub uv: [f32; 4],
}

/// A texture in host memory: RGBA8 texels, row 0 at the top (glTF's UV (0, 0)),
/// read as linear values (normal, anisotropy, metallic-roughness and occlusion data)
/// or, with `srgb`, as sRGB-encoded colours (base colour).
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// `width × height × 4` bytes.
    pub rgba: Vec<u8>,
    /// RGB is sRGB-encoded (alpha linear): decoded to linear on upload.
    pub srgb: bool,
}

/// A draw's use of a texture: which one, from which UV set, through which
/// KHR_texture_transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`Mesh::textures`].
    pub texture: u32,
    /// UV set: 0 (TEXCOORD_0) or 1 (TEXCOORD_1).
    pub tex_coord: u32,
    /// KHR_texture_transform as a 2×3 matrix: uv' = (row 0 · (u, v, 1), row 1 · (u, v, 1)).
    pub transform: [[f32; 3]; 2],
}

impl TextureRef {
    /// KHR_texture_transform's matrix T·R·S (the extension's specification: translation
    /// `offset`, rotation by `rotation` radians, `scale`) for `texture`.
    pub fn new(
        texture: u32,
        tex_coord: u32,
        offset: [f32; 2],
        rotation: f32,
        scale: [f32; 2],
    ) -> Self {
        let (s, c) = rotation.sin_cos();
        TextureRef {
            texture,
            tex_coord,
            transform: [
                [c * scale[0], s * scale[1], offset[0]],
                [-s * scale[0], c * scale[1], offset[1]],
            ],
        }
    }
}

/// A range of the index buffer drawn with one material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Draw {
    /// First index.
    pub first_index: u32,
    /// Number of indices (a multiple of 3).
    pub index_count: u32,
    /// Material id written to the G-buffer.
    pub material: u32,
    /// Anisotropy direction: the tangent rotated by this angle (radians) towards the
    /// bitangent (KHR_materials_anisotropy's `anisotropyRotation`).
    pub rotation: f32,
    /// Back faces drawn with reversed normals (glTF `doubleSided`) or discarded.
    pub double_sided: bool,
    /// Normal texture (glTF `normalTexture`), if any.
    pub normal: Option<TextureRef>,
    /// The normal texture's `scale`.
    pub normal_scale: f32,
    /// Anisotropy texture (its RG is the direction, B scales the strength), if any.
    pub anisotropy: Option<TextureRef>,
    /// Base colour texture (glTF `baseColorTexture`, an sRGB [`Texture`]), if any.
    pub base_color: Option<TextureRef>,
    /// Metallic-roughness texture (G roughness, B metallic), if any.
    pub metallic_roughness: Option<TextureRef>,
    /// Occlusion texture (R), if any.
    pub occlusion: Option<TextureRef>,
    /// The factors the per-pixel parameters start from.
    pub factors: PixelFactors,
}

/// A draw's glTF metallic-roughness factors (glTF 2.0 §3.9.2, §3.9.4,
/// KHR_materials_anisotropy), multiplied by its textures into the per-pixel parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelFactors {
    /// `baseColorFactor` rgb (linear).
    pub base_color: [f32; 3],
    /// `metallicFactor`.
    pub metallic: f32,
    /// `roughnessFactor`.
    pub roughness: f32,
    /// `anisotropyStrength`.
    pub anisotropy_strength: f32,
    /// The occlusion texture's `strength`.
    pub occlusion_strength: f32,
    /// The material is glTF metallic-roughness (not an `extras.burnish` BRDF): its
    /// pixels are marked for the per-pixel shading variant; others keep their table entry.
    pub metallic_roughness: bool,
}

impl Default for PixelFactors {
    /// glTF's defaults, not marked metallic-roughness.
    fn default() -> Self {
        PixelFactors {
            base_color: [1.0; 3],
            metallic: 1.0,
            roughness: 1.0,
            anisotropy_strength: 0.0,
            occlusion_strength: 1.0,
            metallic_roughness: false,
        }
    }
}

/// Triangle meshes in world space, ready to upload.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertices.
    pub vertices: Vec<Vertex>,
    /// Triangle-list indices into `vertices`.
    pub indices: Vec<u32>,
    /// Draws over `indices`.
    pub draws: Vec<Draw>,
    /// Textures the draws refer to.
    pub textures: Vec<Texture>,
}

impl Mesh {
    /// Whether a frame of this mesh needs the per-pixel material images
    /// ([`super::PixelMaterial`]): some draw of a glTF metallic-roughness material
    /// (the only ones marked for per-pixel parameters) has a base colour,
    /// metallic-roughness or occlusion texture, or an anisotropy texture (whose B
    /// scales a non-zero anisotropy strength). Without textures the factors are
    /// constant over the draw and its material-table entry is already their mapping
    /// (`metallic_roughness` in `src/scene/gltf.rs`), so nothing varies per pixel.
    pub fn needs_pixel_material(&self) -> bool {
        self.draws.iter().any(|d| {
            d.factors.metallic_roughness
                && d.index_count > 0
                && (d.base_color.is_some()
                    || d.metallic_roughness.is_some()
                    || d.occlusion.is_some()
                    || (d.anisotropy.is_some() && d.factors.anisotropy_strength > 0.0))
        })
    }

    /// Axis-aligned bounds of the vertices drawn (`None` for no triangles).
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut it = self.indices.iter().map(|&i| {
            let p = self.vertices[i as usize].position;
            Vec3::from(p)
        });
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }

    /// Checks that every index and draw is in range.
    pub fn validate(&self) -> Result<()> {
        let n = self.vertices.len() as u32;
        if let Some(i) = self.indices.iter().position(|&i| i >= n) {
            return Err(Error::InvalidArgument(format!(
                "mesh index {i} is {}, but there are {n} vertices",
                self.indices[i]
            )));
        }
        for (k, d) in self.draws.iter().enumerate() {
            if d.material >= 1 << RASTER_MATERIAL_BITS {
                return Err(Error::InvalidArgument(format!(
                    "draw {k}: material id {} exceeds the raster pass's {RASTER_MATERIAL_BITS} bits",
                    d.material
                )));
            }
            let end = u64::from(d.first_index) + u64::from(d.index_count);
            if end > self.indices.len() as u64 || !d.index_count.is_multiple_of(3) {
                return Err(Error::InvalidArgument(format!(
                    "draw {k} covers indices {}..{end} of {} (must be whole triangles)",
                    d.first_index,
                    self.indices.len()
                )));
            }
            let maps = [
                d.normal,
                d.anisotropy,
                d.base_color,
                d.metallic_roughness,
                d.occlusion,
            ];
            for t in maps.into_iter().flatten() {
                if t.texture as usize >= self.textures.len() || t.tex_coord > 1 {
                    return Err(Error::InvalidArgument(format!(
                        "draw {k} uses texture {} of {} with UV set {} (0 or 1)",
                        t.texture,
                        self.textures.len(),
                        t.tex_coord
                    )));
                }
            }
        }
        for (k, t) in self.textures.iter().enumerate() {
            if t.width == 0
                || t.height == 0
                || t.rgba.len() != 4 * t.width as usize * t.height as usize
            {
                return Err(Error::InvalidArgument(format!(
                    "texture {k} is {}x{} with {} bytes (needs 4 per texel)",
                    t.width,
                    t.height,
                    t.rgba.len()
                )));
            }
        }
        Ok(())
    }
}

/// Push constants of both stages (the `Push` block of the two shaders).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct RasterPush {
    view_proj: [[f32; 4]; 4],
    /// Normal texture transform rows; w: cos and sin of the anisotropy rotation.
    normal_uv: [[f32; 4]; 2],
    /// Anisotropy texture transform row 0; w: the normal texture's scale.
    aniso_uv0: [f32; 4],
    aniso_uv1: [f32; 3],
    /// Material id and `RASTER_*` flags.
    packed: u32,
}

/// A texture's transform (identity when there is none).
fn uv_matrix(t: Option<TextureRef>) -> [[f32; 3]; 2] {
    t.map_or([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], |t| t.transform)
}

/// A draw's row of the per-draw table (`draw_row` in `gbuffer_raster.frag`), texels:
/// base colour factor rgb and occlusion strength; metallic, roughness, anisotropy
/// strength and the `RASTER_ROW_*` flags; then the base colour, metallic-roughness and
/// occlusion texture transforms, two rows each (xyz).
fn draw_row(d: &Draw) -> [[f32; 4]; RASTER_DRAW_TEXELS as usize] {
    let f = &d.factors;
    let mut flags = if f.metallic_roughness {
        RASTER_ROW_METALLIC_ROUGHNESS
    } else {
        0
    };
    for (t, map, uv1) in [
        (d.base_color, RASTER_ROW_BASE_MAP, RASTER_ROW_BASE_UV1),
        (d.metallic_roughness, RASTER_ROW_MR_MAP, RASTER_ROW_MR_UV1),
        (
            d.occlusion,
            RASTER_ROW_OCCLUSION_MAP,
            RASTER_ROW_OCCLUSION_UV1,
        ),
    ] {
        if let Some(t) = t {
            flags |= map | if t.tex_coord == 1 { uv1 } else { 0 };
        }
    }
    let rows = |t: Option<TextureRef>| {
        let m = uv_matrix(t);
        [
            [m[0][0], m[0][1], m[0][2], 0.0],
            [m[1][0], m[1][1], m[1][2], 0.0],
        ]
    };
    let ([b0, b1], [m0, m1], [o0, o1]) = (
        rows(d.base_color),
        rows(d.metallic_roughness),
        rows(d.occlusion),
    );
    let [r, g, b] = f.base_color;
    [
        [r, g, b, f.occlusion_strength],
        // The flags are small integers, exact in an f32.
        [f.metallic, f.roughness, f.anisotropy_strength, flags as f32],
        b0,
        b1,
        m0,
        m1,
        o0,
        o1,
    ]
}

/// sRGB-encoded 8-bit value → linear ([`crate::color::srgb_eotf`]).
fn srgb_to_linear(v: u8) -> f32 {
    crate::color::srgb_eotf(f32::from(v) / 255.0)
}

/// The mip chain of an sRGB texture as linear RGBA32F bytes (level 0 first), box
/// filtered in linear space; odd edges clamp.
fn linear_mip_chain(t: &Texture) -> Vec<Vec<u8>> {
    let mut level: Vec<f32> = t
        .rgba
        .chunks_exact(4)
        .flat_map(|p| {
            [
                srgb_to_linear(p[0]),
                srgb_to_linear(p[1]),
                srgb_to_linear(p[2]),
                f32::from(p[3]) / 255.0,
            ]
        })
        .collect();
    let mut levels = vec![bytemuck::cast_slice(&level).to_vec()];
    let (mut w, mut h) = (t.width as usize, t.height as usize);
    while w > 1 || h > 1 {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let mut next = vec![0f32; nw * nh * 4];
        for y in 0..nh {
            for x in 0..nw {
                for c in 0..4 {
                    let mut sum = 0.0;
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let sx = (2 * x + dx).min(w - 1);
                        let sy = (2 * y + dy).min(h - 1);
                        sum += level[(sy * w + sx) * 4 + c];
                    }
                    next[(y * nw + x) * 4 + c] = 0.25 * sum;
                }
            }
        }
        levels.push(bytemuck::cast_slice(&next).to_vec());
        level = next;
        (w, h) = (nw, nh);
    }
    levels
}

/// A box-filtered mip chain of `t` (level 0 first), down to 1×1; odd edges clamp.
fn mip_chain(t: &Texture) -> Vec<Vec<u8>> {
    let mut levels = vec![t.rgba.clone()];
    let (mut w, mut h) = (t.width as usize, t.height as usize);
    while w > 1 || h > 1 {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let prev = &levels[levels.len() - 1];
        let mut next = vec![0u8; nw * nh * 4];
        for y in 0..nh {
            for x in 0..nw {
                for c in 0..4 {
                    let mut sum = 0u32;
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let sx = (2 * x + dx).min(w - 1);
                        let sy = (2 * y + dy).min(h - 1);
                        sum += u32::from(prev[(sy * w + sx) * 4 + c]);
                    }
                    next[(y * nw + x) * 4 + c] = ((sum + 2) / 4) as u8;
                }
            }
        }
        levels.push(next);
        (w, h) = (nw, nh);
    }
    levels
}

/// A mesh uploaded for the pass.
pub struct RasterGeometry {
    vertices: Buffer,
    indices: Buffer,
    /// The mesh's textures, then a 1×1 placeholder bound where a draw has none.
    textures: Vec<Image>,
    /// The per-draw table (one row per draw; one row of defaults for no draws).
    draw_table: Option<Image>,
    sampler: Option<Sampler>,
    draws: Vec<Draw>,
    bounds: Option<(Vec3, Vec3)>,
}

impl RasterGeometry {
    /// Uploads `mesh` (validated first).
    pub fn new(ctx: &Context, mesh: &Mesh) -> Result<RasterGeometry> {
        mesh.validate()?;
        // A buffer must not be empty: a mesh without triangles uploads one dummy entry.
        let vertices: &[Vertex] = if mesh.vertices.is_empty() {
            &[Vertex::default()]
        } else {
            &mesh.vertices
        };
        let indices: &[u32] = if mesh.indices.is_empty() {
            &[0]
        } else {
            &mesh.indices
        };
        let vb = Buffer::from_slice(
            ctx,
            vertices,
            raw::BufferUsageFlags::VERTEX_BUFFER,
            "raster.vertices",
        )?;
        let ib = match Buffer::from_slice(
            ctx,
            indices,
            raw::BufferUsageFlags::INDEX_BUFFER,
            "raster.indices",
        ) {
            Ok(b) => b,
            Err(e) => {
                vb.destroy(ctx);
                return Err(e);
            }
        };
        let mut geometry = RasterGeometry {
            vertices: vb,
            indices: ib,
            textures: Vec::new(),
            draw_table: None,
            sampler: None,
            draws: mesh.draws.clone(),
            bounds: mesh.bounds(),
        };
        if let Err(e) = geometry.upload_textures(ctx, mesh) {
            geometry.destroy(ctx);
            return Err(e);
        }
        Ok(geometry)
    }

    fn upload_textures(&mut self, ctx: &Context, mesh: &Mesh) -> Result<()> {
        let placeholder = Texture {
            width: 1,
            height: 1,
            rgba: vec![128, 128, 255, 255],
            srgb: false,
        };
        for (k, t) in mesh.textures.iter().chain([&placeholder]).enumerate() {
            let (levels, format) = if t.srgb {
                (linear_mip_chain(t), RGBA)
            } else {
                (mip_chain(t), raw::Format::R8G8B8A8_UNORM)
            };
            let image = Image::new_2d_mipped(
                ctx,
                t.width,
                t.height,
                format,
                levels.len() as u32,
                &format!("raster.texture{k}"),
            )?;
            let uploaded = (0u32..)
                .zip(&levels)
                .try_for_each(|(l, bytes)| image.upload_level(ctx, l, bytes));
            self.textures.push(image);
            uploaded?;
        }
        let rows: Vec<[[f32; 4]; RASTER_DRAW_TEXELS as usize]> = if mesh.draws.is_empty() {
            vec![draw_row(&Draw {
                first_index: 0,
                index_count: 0,
                material: 0,
                rotation: 0.0,
                double_sided: false,
                normal: None,
                normal_scale: 1.0,
                anisotropy: None,
                base_color: None,
                metallic_roughness: None,
                occlusion: None,
                factors: PixelFactors::default(),
            })]
        } else {
            mesh.draws.iter().map(draw_row).collect()
        };
        let table = Image::new_2d(
            ctx,
            RASTER_DRAW_TEXELS,
            rows.len() as u32,
            RGBA,
            "raster.draw_table",
        )?;
        let uploaded = table.upload(ctx, bytemuck::cast_slice(&rows));
        self.draw_table = Some(table);
        uploaded?;
        self.sampler = Some(Sampler::new(
            ctx,
            AddressMode::Repeat,
            AddressMode::Repeat,
            "raster.sampler",
        )?);
        Ok(())
    }

    /// Bounds of the drawn vertices.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.bounds
    }

    /// Frees the buffers, in reverse creation order.
    pub fn destroy(self, ctx: &Context) {
        if let Some(s) = self.sampler {
            s.destroy(ctx);
        }
        if let Some(t) = self.draw_table {
            t.destroy(ctx);
        }
        self.textures.into_iter().rev().for_each(|t| t.destroy(ctx));
        self.indices.destroy(ctx);
        self.vertices.destroy(ctx);
    }
}

/// The pass's own render targets for one G-buffer extent: six colour attachments
/// and depth, with a framebuffer for each pipeline (the one without the per-pixel
/// material attachments uses the first four).
pub struct RasterTargets {
    colors: Vec<Attachment>,
    depth: Attachment,
    framebuffer: Framebuffer,
    geometry_framebuffer: Framebuffer,
}

impl RasterTargets {
    /// Attachments and framebuffer of `width` × `height`.
    pub fn new(
        ctx: &Context,
        pass: &RasterGBufferPass,
        width: u32,
        height: u32,
    ) -> Result<RasterTargets> {
        let mut colors = Vec::new();
        let names = [
            "raster.position",
            "raster.normal",
            "raster.tangent",
            "raster.material",
            "raster.pixel_base",
            "raster.pixel_mra",
        ];
        for (format, name) in COLOR_FORMATS.iter().zip(names) {
            match Attachment::new(ctx, width, height, *format, name) {
                Ok(a) => colors.push(a),
                Err(e) => {
                    colors.into_iter().rev().for_each(|a| a.destroy(ctx));
                    return Err(e);
                }
            }
        }
        let depth = match Attachment::new(ctx, width, height, DEPTH_FORMAT, "raster.depth") {
            Ok(d) => d,
            Err(e) => {
                colors.into_iter().rev().for_each(|a| a.destroy(ctx));
                return Err(e);
            }
        };
        let refs: Vec<&Attachment> = colors.iter().collect();
        let framebuffers =
            Framebuffer::new(ctx, &pass.pipeline, &refs, &depth, "raster.framebuffer").and_then(
                |full| match Framebuffer::new(
                    ctx,
                    &pass.geometry,
                    &refs[..GEOMETRY_COLORS],
                    &depth,
                    "raster.geometry_framebuffer",
                ) {
                    Ok(geometry) => Ok((full, geometry)),
                    Err(e) => {
                        full.destroy(ctx);
                        Err(e)
                    }
                },
            );
        match framebuffers {
            Ok((framebuffer, geometry_framebuffer)) => Ok(RasterTargets {
                colors,
                depth,
                framebuffer,
                geometry_framebuffer,
            }),
            Err(e) => {
                depth.destroy(ctx);
                colors.into_iter().rev().for_each(|a| a.destroy(ctx));
                Err(e)
            }
        }
    }

    /// Destroys the framebuffers, then the attachments in reverse creation order.
    pub fn destroy(self, ctx: &Context) {
        self.geometry_framebuffer.destroy(ctx);
        self.framebuffer.destroy(ctx);
        self.depth.destroy(ctx);
        self.colors.into_iter().rev().for_each(|a| a.destroy(ctx));
    }
}

/// The raster pass's pipelines: with the per-pixel material attachments, and without
/// them (for frames without [`PixelMaterial`] images: two fewer colour attachments,
/// and no base colour, metallic-roughness or occlusion texture read).
pub struct RasterGBufferPass {
    pipeline: GraphicsPipeline,
    geometry: GraphicsPipeline,
}

impl RasterGBufferPass {
    /// Compiles the stages through naga and builds both pipelines.
    pub fn new(ctx: &Context) -> Result<RasterGBufferPass> {
        let vertex = shader::compile(VERTEX_SHADER, &Default::default())?;
        let fragment = shader::compile(FRAGMENT_SHADER, &Default::default())?;
        let geometry_fragment = shader::compile(GEOMETRY_FRAGMENT_SHADER, &Default::default())?;
        let f = raw::Format::R32G32B32_SFLOAT;
        let attributes = [
            VertexAttribute {
                location: 0,
                format: f,
                offset: 0,
            },
            VertexAttribute {
                location: 1,
                format: f,
                offset: 12,
            },
            VertexAttribute {
                location: 2,
                format: RGBA,
                offset: 24,
            },
            VertexAttribute {
                location: 3,
                format: RGBA,
                offset: 40,
            },
        ];
        // One entry per fragment binding, in binding order: true = sampled image.
        let mut fragment_images = [true; 7];
        fragment_images[RASTER_SAMPLER_BINDING as usize] = false;
        let desc = GraphicsDesc {
            name: "gbuffer_raster",
            vertex: &vertex,
            fragment: &fragment,
            vertex_stride: std::mem::size_of::<Vertex>() as u32,
            attributes: &attributes,
            color_formats: &COLOR_FORMATS,
            depth_format: DEPTH_FORMAT,
            push_constant_size: std::mem::size_of::<RasterPush>() as u32,
            fragment_images: &fragment_images,
        };
        let pipeline = GraphicsPipeline::new(ctx, &desc)?;
        let geometry = GraphicsPipeline::new(
            ctx,
            &GraphicsDesc {
                name: "gbuffer_raster_geometry",
                fragment: &geometry_fragment,
                color_formats: &COLOR_FORMATS[..GEOMETRY_COLORS],
                ..desc
            },
        );
        match geometry {
            Ok(geometry) => Ok(RasterGBufferPass { pipeline, geometry }),
            Err(e) => {
                pipeline.destroy(ctx);
                Err(e)
            }
        }
    }

    /// Records the drawing of `geometry` seen by `camera` into `gbuffer` (whose images
    /// are in GENERAL and stay there; earlier compute/transfer work on them is waited
    /// for, and later compute/transfer work sees the result), with the pipeline without
    /// the per-pixel material attachments.
    pub fn record(
        &self,
        ctx: &Context,
        cmd: raw::CommandBuffer,
        geometry: &RasterGeometry,
        camera: &Camera,
        targets: &RasterTargets,
        gbuffer: &GBuffer,
    ) -> Result<()> {
        self.record_with_material(ctx, cmd, geometry, camera, targets, gbuffer, None)
    }

    /// [`RasterGBufferPass::record`], also filling the optional per-pixel material
    /// images `pixel` (same extent, GENERAL, like the G-buffer's) when given: then
    /// with the pipeline that writes them (six colour attachments), else with the one
    /// without ([`Mesh::needs_pixel_material`] says when a frame needs them).
    #[allow(clippy::too_many_arguments)]
    pub fn record_with_material(
        &self,
        ctx: &Context,
        cmd: raw::CommandBuffer,
        geometry: &RasterGeometry,
        camera: &Camera,
        targets: &RasterTargets,
        gbuffer: &GBuffer,
        pixel: Option<&PixelMaterial>,
    ) -> Result<()> {
        if let Some(p) = pixel {
            if (p.width(), p.height()) != (gbuffer.width(), gbuffer.height()) {
                return Err(Error::InvalidArgument(format!(
                    "per-pixel material images are {}x{}, the G-buffer {}x{}",
                    p.width(),
                    p.height(),
                    gbuffer.width(),
                    gbuffer.height()
                )));
            }
        }
        let (w, h) = (gbuffer.width(), gbuffer.height());
        let (pipeline, framebuffer) = match pixel {
            Some(_) => (&self.pipeline, &targets.framebuffer),
            None => (&self.geometry, &targets.geometry_framebuffer),
        };
        if framebuffer.extent()
            != (raw::Extent2D {
                width: w,
                height: h,
            })
        {
            return Err(Error::InvalidArgument(format!(
                "raster targets are {:?}, the G-buffer {w}x{h}",
                framebuffer.extent()
            )));
        }
        let (near, far) = depth_range(camera, geometry.bounds);
        let view_proj = view_projection(camera, w, h, near, far).to_cols_array_2d();
        let device = ctx.device();
        let f4 = |v: [f32; 4]| raw::ClearValue {
            color: raw::ClearColorValue { float32: v },
        };
        let depth_clear = raw::ClearValue {
            depth_stencil: raw::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        };
        let all_clears = [
            f4([0.0; 4]),
            f4([0.0; 4]),
            f4([0.0; 4]),
            raw::ClearValue {
                color: raw::ClearColorValue {
                    uint32: [super::BACKGROUND_ID, 0, 0, 0],
                },
            },
            // No material parameters, a = 0: the table's entry (background anyway).
            f4([0.0; 4]),
            f4([0.0; 4]),
            depth_clear,
        ];
        let geometry_clears = [
            all_clears[0],
            all_clears[1],
            all_clears[2],
            all_clears[3],
            depth_clear,
        ];
        let clears: &[raw::ClearValue] = match pixel {
            Some(_) => &all_clears,
            None => &geometry_clears,
        };
        let extent = framebuffer.extent();
        let area = raw::Rect2D {
            offset: raw::Offset2D { x: 0, y: 0 },
            extent,
        };
        let begin = raw::RenderPassBeginInfo::default()
            .render_pass(pipeline.render_pass())
            .framebuffer(framebuffer.raw())
            .render_area(area)
            .clear_values(clears);
        let viewport = raw::Viewport {
            x: 0.0,
            y: 0.0,
            width: w as f32,
            height: h as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        // SAFETY: `cmd` is recording outside a render pass; every bound object is alive
        // until the caller's submission completes; indices were validated against the
        // vertex count in `RasterGeometry::new`.
        unsafe {
            device.cmd_begin_render_pass(cmd, &begin, raw::SubpassContents::INLINE);
            device.cmd_bind_pipeline(cmd, raw::PipelineBindPoint::GRAPHICS, pipeline.raw());
            device.cmd_set_viewport(cmd, 0, &[viewport]);
            device.cmd_set_scissor(cmd, 0, &[area]);
            device.cmd_bind_vertex_buffers(cmd, 0, &[geometry.vertices.raw()], &[0]);
            device.cmd_bind_index_buffer(cmd, geometry.indices.raw(), 0, raw::IndexType::UINT32);
        }
        let Some(sampler) = geometry.sampler.as_ref() else {
            return Err(Error::InvalidArgument(
                "raster geometry has no sampler".into(),
            ));
        };
        let texture = |t: Option<TextureRef>| {
            let last = geometry.textures.len().saturating_sub(1);
            t.and_then(|t| geometry.textures.get(t.texture as usize))
                .or_else(|| geometry.textures.get(last))
        };
        let Some(table) = geometry.draw_table.as_ref() else {
            return Err(Error::InvalidArgument(
                "raster geometry has no draw table".into(),
            ));
        };
        for (row, d) in (0u32..)
            .zip(&geometry.draws)
            .filter(|(_, d)| d.index_count > 0)
        {
            let maps = [
                texture(d.normal),
                texture(d.anisotropy),
                texture(d.base_color),
                texture(d.metallic_roughness),
                texture(d.occlusion),
            ];
            let [Some(normal), Some(aniso), Some(base), Some(mr), Some(occlusion)] = maps else {
                return Err(Error::InvalidArgument(
                    "raster geometry has no textures".into(),
                ));
            };
            // Binding order is the pipeline's: the images, then the sampler.
            let mut bound = [
                (RASTER_NORMAL_TEXTURE_BINDING, normal),
                (RASTER_ANISOTROPY_TEXTURE_BINDING, aniso),
                (RASTER_BASE_COLOR_TEXTURE_BINDING, base),
                (RASTER_METALLIC_ROUGHNESS_TEXTURE_BINDING, mr),
                (RASTER_OCCLUSION_TEXTURE_BINDING, occlusion),
                (RASTER_DRAW_TABLE_BINDING, table),
            ];
            bound.sort_by_key(|b| b.0);
            let images = bound.map(|b| b.1);
            pipeline.push_textures(ctx, cmd, &images, &[sampler])?;
            let mut flags = if d.double_sided {
                RASTER_DOUBLE_SIDED
            } else {
                0
            };
            if let Some(t) = d.normal {
                flags |= RASTER_NORMAL_MAP
                    | if t.tex_coord == 1 {
                        RASTER_NORMAL_UV1
                    } else {
                        0
                    };
            }
            if let Some(t) = d.anisotropy {
                flags |= RASTER_ANISOTROPY_MAP
                    | if t.tex_coord == 1 {
                        RASTER_ANISOTROPY_UV1
                    } else {
                        0
                    };
            }
            let (n, a) = (uv_matrix(d.normal), uv_matrix(d.anisotropy));
            let (sin, cos) = d.rotation.sin_cos();
            let push = RasterPush {
                view_proj,
                normal_uv: [
                    [n[0][0], n[0][1], n[0][2], cos],
                    [n[1][0], n[1][1], n[1][2], sin],
                ],
                aniso_uv0: [a[0][0], a[0][1], a[0][2], d.normal_scale],
                aniso_uv1: a[1],
                packed: d.material | flags,
            };
            // SAFETY: as above; the pipeline is bound and the push range is both stages'.
            unsafe {
                device.cmd_push_constants(
                    cmd,
                    pipeline.layout(),
                    raw::ShaderStageFlags::VERTEX | raw::ShaderStageFlags::FRAGMENT,
                    0,
                    bytemuck::bytes_of(&push),
                );
                // firstInstance = the draw's row of the table (gl_InstanceIndex).
                device.cmd_draw_indexed(cmd, d.index_count, 1, d.first_index, 0, row);
            }
        }
        // SAFETY: the render pass begun above is still open on `cmd`.
        unsafe {
            device.cmd_end_render_pass(cmd);
        }
        // The G-buffer images go GENERAL → TRANSFER_DST_OPTIMAL for the copies (the
        // layout copies want) and back, after earlier shader/transfer accesses and before
        // later ones. The attachments are ordered by the render pass's external dependency.
        let any = raw::AccessFlags::SHADER_READ
            | raw::AccessFlags::SHADER_WRITE
            | raw::AccessFlags::TRANSFER_READ
            | raw::AccessFlags::TRANSFER_WRITE;
        let stages = raw::PipelineStageFlags::COMPUTE_SHADER | raw::PipelineStageFlags::TRANSFER;
        let mut dst = vec![
            &gbuffer.position,
            &gbuffer.normal,
            &gbuffer.tangent,
            &gbuffer.material,
        ];
        if let Some(p) = pixel {
            dst.extend([&p.base, &p.mra]);
        }
        let range = raw::ImageSubresourceRange {
            aspect_mask: raw::ImageAspectFlags::COLOR,
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        };
        let barrier = |img: raw::Image, from: raw::ImageLayout, to: raw::ImageLayout, src, dst| {
            raw::ImageMemoryBarrier::default()
                .src_access_mask(src)
                .dst_access_mask(dst)
                .old_layout(from)
                .new_layout(to)
                .src_queue_family_index(raw::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(raw::QUEUE_FAMILY_IGNORED)
                .image(img)
                .subresource_range(range)
        };
        let (general, transfer) = (
            raw::ImageLayout::GENERAL,
            raw::ImageLayout::TRANSFER_DST_OPTIMAL,
        );
        let before: Vec<_> = dst
            .iter()
            .map(|i| {
                barrier(
                    i.raw(),
                    general,
                    transfer,
                    any,
                    raw::AccessFlags::TRANSFER_WRITE,
                )
            })
            .collect();
        let after: Vec<_> = dst
            .iter()
            .map(|i| {
                barrier(
                    i.raw(),
                    transfer,
                    general,
                    raw::AccessFlags::TRANSFER_WRITE,
                    any,
                )
            })
            .collect();
        let layers = raw::ImageSubresourceLayers {
            aspect_mask: raw::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        };
        let region = raw::ImageCopy {
            src_subresource: layers,
            src_offset: raw::Offset3D::default(),
            dst_subresource: layers,
            dst_offset: raw::Offset3D::default(),
            extent: raw::Extent3D {
                width: w,
                height: h,
                depth: 1,
            },
        };
        // SAFETY: `cmd` is recording outside a render pass; the attachments are in
        // TRANSFER_SRC_OPTIMAL (the render pass's final layout), the G-buffer images in
        // GENERAL (moved to TRANSFER_DST_OPTIMAL and back here), of the same extent and
        // format.
        unsafe {
            device.cmd_pipeline_barrier(
                cmd,
                stages,
                raw::PipelineStageFlags::TRANSFER,
                raw::DependencyFlags::empty(),
                &[],
                &[],
                &before,
            );
            for (src, dst) in targets.colors.iter().zip(&dst) {
                device.cmd_copy_image(
                    cmd,
                    src.raw(),
                    raw::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    dst.raw(),
                    transfer,
                    &[region],
                );
            }
            device.cmd_pipeline_barrier(
                cmd,
                raw::PipelineStageFlags::TRANSFER,
                stages,
                raw::DependencyFlags::empty(),
                &[],
                &[],
                &after,
            );
        }
        Ok(())
    }

    /// Destroys the pipelines, in reverse creation order.
    pub fn destroy(self, ctx: &Context) {
        self.geometry.destroy(ctx);
        self.pipeline.destroy(ctx);
    }
}

/// Near and far distances along the view direction that enclose `bounds`: for an
/// orthographic camera near is its image plane (as the analytic generator, which sees
/// only what lies in front of it); for a pinhole the nearest corner (at least 1e-5 of
/// far, when the eye is inside the bounds).
pub fn depth_range(camera: &Camera, bounds: Option<(Vec3, Vec3)>) -> (f32, f32) {
    let (origin, forward, ortho) = match *camera {
        Camera::Orthographic {
            center, forward, ..
        } => (center, forward.normalize(), true),
        Camera::Pinhole { eye, target, .. } => (eye, (target - eye).normalize(), false),
    };
    let Some((lo, hi)) = bounds else {
        return (if ortho { 0.0 } else { 1e-3 }, 1.0);
    };
    let depths = (0..8).map(|i| {
        let c = Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        (c - origin).dot(forward)
    });
    let (dmin, dmax) = depths.fold((f32::MAX, f32::MIN), |(a, b), d| (a.min(d), b.max(d)));
    let far = (dmax * 1.01).max(1e-3) + 1e-3;
    let near = if ortho {
        0.0
    } else {
        (dmin * 0.99).max(far * 1e-5)
    };
    (near, far)
}

/// World → Vulkan clip space for `camera` on a `width` × `height` image, depth 0 at
/// `near` and 1 at `far` along the view direction. Pixel centres map to the rays of
/// [`Camera::to_gpu`]: clip y is negated because Vulkan's framebuffer y points down
/// while burnish's image-plane `up` points up (row 0 at the top).
pub fn view_projection(camera: &Camera, width: u32, height: u32, near: f32, far: f32) -> Mat4 {
    let g = camera.to_gpu(width, height, 0);
    let v3 = |v: [f32; 4]| Vec3::new(v[0], v[1], v[2]);
    let (o, f, r, u) = (v3(g.origin), v3(g.forward), v3(g.right), v3(g.up));
    // `right`/`up` are the half-extent vectors: a point at o + a·right + b·up (+ depth)
    // is at screen (a, b).
    let row = |axis: Vec3, scale: f32, w: f32| {
        let a = axis * scale;
        Vec4::new(a.x, a.y, a.z, -a.dot(o) + w)
    };
    let rows = match camera {
        Camera::Orthographic { .. } => {
            let depth = far - near;
            [
                row(r, 1.0 / r.length_squared(), 0.0),
                row(u, -1.0 / u.length_squared(), 0.0),
                row(f, 1.0 / depth, -near / depth),
                Vec4::new(0.0, 0.0, 0.0, 1.0),
            ]
        }
        Camera::Pinhole { .. } => {
            // x_c = dot(d, r̂)/|r|, y_c = -dot(d, û)/|u|, w_c = dot(d, f), d = p − eye;
            // z_c = far (w_c − near) / (far − near), so z/w runs 0 at near to 1 at far.
            let k = far / (far - near);
            [
                row(r, 1.0 / r.length_squared(), 0.0),
                row(u, -1.0 / u.length_squared(), 0.0),
                row(f, k, -k * near),
                row(f, 1.0, 0.0),
            ]
        }
    };
    Mat4::from_cols(rows[0], rows[1], rows[2], rows[3]).transpose()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A world point at the ray through a pixel centre lands on that pixel centre.
    #[test]
    fn projection_matches_the_ray_camera() {
        let cams = [
            Camera::Orthographic {
                center: Vec3::new(0.3, 0.1, 10.0),
                forward: Vec3::NEG_Z,
                up: Vec3::Y,
                half_width: 1.1,
                half_height: 0.7,
            },
            Camera::Pinhole {
                eye: Vec3::new(0.0, 2.0, 3.0),
                target: Vec3::ZERO,
                up: Vec3::Y,
                fov_y_deg: 45.0,
            },
        ];
        let (w, h) = (64u32, 48u32);
        for cam in cams {
            let g = cam.to_gpu(w, h, 0);
            let v3 = |v: [f32; 4]| Vec3::new(v[0], v[1], v[2]);
            let m = view_projection(&cam, w, h, 0.5, 20.0);
            for (px, py) in [(0u32, 0u32), (63, 47), (10, 30)] {
                // The analytic generator's ray (shaders/pass/gbuffer_analytic.comp).
                let sx = 2.0 * (px as f32 + 0.5) / w as f32 - 1.0;
                let sy = 1.0 - 2.0 * (py as f32 + 0.5) / h as f32;
                let (o, d) = if g.kind == 0 {
                    (
                        v3(g.origin) + sx * v3(g.right) + sy * v3(g.up),
                        v3(g.forward),
                    )
                } else {
                    let d = v3(g.forward) + sx * v3(g.right) + sy * v3(g.up);
                    (v3(g.origin), d.normalize())
                };
                let p = o + 3.0 * d;
                let c = m * p.extend(1.0);
                let (nx, ny, nz) = (c.x / c.w, c.y / c.w, c.z / c.w);
                // Vulkan viewport: pixel x = (nx + 1) w / 2, y = (ny + 1) h / 2.
                let fx = (nx + 1.0) * 0.5 * w as f32;
                let fy = (ny + 1.0) * 0.5 * h as f32;
                assert!(
                    (fx - (px as f32 + 0.5)).abs() < 1e-3,
                    "{cam:?} x {fx} vs {px}"
                );
                assert!(
                    (fy - (py as f32 + 0.5)).abs() < 1e-3,
                    "{cam:?} y {fy} vs {py}"
                );
                assert!((0.0..1.0).contains(&nz), "{cam:?} depth {nz}");
            }
        }
    }
}
