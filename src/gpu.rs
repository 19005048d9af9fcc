//! Struct layouts shared by the CPU and the GPU, defined once.
//!
//! Each struct is `#[repr(C)]` + [`bytemuck::Pod`] with explicit padding, laid out so
//! that its `repr(C)` layout equals GLSL's std430 layout: only `vec4`-sized (16-byte)
//! or 4-byte scalar fields, every `vec4` at a 16-byte offset, sizes a multiple of 16.
//! Compile-time asserts check sizes and offsets. The GLSL declarations in
//! `shaders/include/layout.glsl` are generated from these definitions by
//! [`glsl_layout`] (`burnish dev generate`), and a test fails when that file is stale.

use bytemuck::{Pod, Zeroable};

/// Declares a GPU-shared struct and its GLSL text from one field list.
macro_rules! gpu_struct {
    (
        $(#[$meta:meta])*
        $name:ident {
            $( $(#[$fmeta:meta])* $field:ident : $rty:ty => $glsl:literal ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
        pub struct $name {
            $( $(#[$fmeta])* pub $field: $rty, )*
        }

        impl $name {
            /// The GLSL declaration of this struct (std430-compatible).
            pub const GLSL: &'static str = concat!(
                "struct ", stringify!($name), " {\n",
                $( "    ", $glsl, " ", stringify!($field), ";\n", )*
                "};\n"
            );
        }

        const _: () = {
            assert!(std::mem::size_of::<$name>() % 16 == 0, "size must be a multiple of 16");
            $(
                assert!(
                    std::mem::size_of::<$rty>() != 16
                        || std::mem::offset_of!($name, $field) % 16 == 0,
                    "vec4 fields must sit at 16-byte offsets"
                );
                assert!(
                    std::mem::size_of::<$rty>() == 16 || std::mem::size_of::<$rty>() == 4,
                    "only vec4 and 4-byte scalars are allowed"
                );
            )*
        };
    };
}

gpu_struct! {
    /// One material-table entry. `kind` selects the BRDF ([`crate::brdf::BrdfKind`]);
    /// the other fields hold that BRDF's parameters (unused ones are 0):
    /// `diffuse` = kd (rd for Ashikhmin–Shirley), `specular` = ks (rs for
    /// Ashikhmin–Shirley, f0 for GGX), `n` = Phong/Blinn-Phong/Banks exponent.
    GpuMaterial {
        /// Diffuse colour, rgb (w unused).
        diffuse: [f32; 4] => "vec4",
        /// Specular colour / reflectance at normal incidence, rgb (w unused).
        specular: [f32; 4] => "vec4",
        /// Cosine-lobe exponent.
        n: f32 => "float",
        /// Roughness along the tangent.
        alpha_x: f32 => "float",
        /// Roughness along the bitangent.
        alpha_y: f32 => "float",
        /// Ashikhmin–Shirley exponent along the tangent.
        nu: f32 => "float",
        /// Ashikhmin–Shirley exponent along the bitangent.
        nv: f32 => "float",
        /// BRDF kind index.
        kind: u32 => "uint",
        /// Word offset of a factorized material's table in the frame's factor buffer
        /// (src/brdf/factorized.rs); 0 for the other kinds.
        factor: u32 => "uint",
        /// Padding.
        pad1: u32 => "uint",
    }
}

gpu_struct! {
    /// A light. Point lights: `position.xyz`, radiant intensity `color` in W/sr.
    /// Directional lights: `position.xyz` is the unit direction *towards* the light,
    /// `color` the irradiance in W/m² on a surface facing it.
    GpuLight {
        /// xyz: position (point, spot) or direction to the light (directional); w unused.
        position: [f32; 4] => "vec4",
        /// rgb: intensity (point, spot: W/sr on the axis) or irradiance (directional,
        /// W/m²); w unused.
        color: [f32; 4] => "vec4",
        /// Spot lights: xyz the unit axis the light shines along, w the cone's
        /// `scale` = 1 / max(0.001, cos inner − cos outer) (KHR_lights_punctual).
        spot: [f32; 4] => "vec4",
        /// 0 = point, 1 = directional, 2 = spot.
        kind: u32 => "uint",
        /// Spot lights: the cone's `offset` = −cos outer · scale.
        spot_offset: f32 => "float",
        /// Padding.
        pad1: u32 => "uint",
        /// Padding.
        pad2: u32 => "uint",
    }
}

gpu_struct! {
    /// The camera the shading passes need: where the viewer is.
    /// `eye.w == 1`: pinhole, `eye.xyz` is the camera position.
    /// `eye.w == 0`: orthographic, `eye.xyz` is the unit direction towards the viewer.
    GpuView {
        /// Viewer position or direction (see above).
        eye: [f32; 4] => "vec4",
        /// Image width in pixels.
        width: u32 => "uint",
        /// Image height in pixels.
        height: u32 => "uint",
        /// Number of lights in the light buffer.
        light_count: u32 => "uint",
        /// Number of materials in the material table.
        material_count: u32 => "uint",
        /// 1: add to the radiance already in the output image (after an environment
        /// pass); 0: overwrite it.
        accumulate: u32 => "uint",
        /// Padding.
        pad0: u32 => "uint",
        /// Padding.
        pad1: u32 => "uint",
        /// Padding.
        pad2: u32 => "uint",
    }
}

gpu_struct! {
    /// An analytic primitive for the G-buffer generator.
    GpuPrimitive {
        /// Sphere: centre; plane/disc: a point on it. w: radius (sphere, disc) or half-size (plane square).
        center: [f32; 4] => "vec4",
        /// Plane/disc normal (unit); unused for spheres.
        normal: [f32; 4] => "vec4",
        /// Plane: constant tangent (unit, ⟂ normal); unused otherwise.
        tangent: [f32; 4] => "vec4",
        /// 0 = sphere, 1 = plane square, 2 = disc.
        kind: u32 => "uint",
        /// Material id written for this primitive.
        material: u32 => "uint",
        /// Padding.
        pad0: u32 => "uint",
        /// Padding.
        pad1: u32 => "uint",
    }
}

gpu_struct! {
    /// Camera for the analytic G-buffer generator.
    /// Orthographic (`kind` 0): rays start on the plane through `origin` spanned by
    /// `right` and `up` (half-extents, world units) and travel along `forward`.
    /// Pinhole (`kind` 1): rays start at `origin` and pass through
    /// `forward + sx * right + sy * up`, with sx, sy in [-1, 1] across the image.
    GpuCamera {
        /// Camera origin.
        origin: [f32; 4] => "vec4",
        /// Viewing direction (unit).
        forward: [f32; 4] => "vec4",
        /// Half-extent vector across the image's width.
        right: [f32; 4] => "vec4",
        /// Half-extent vector up the image's height.
        up: [f32; 4] => "vec4",
        /// 0 = orthographic, 1 = pinhole.
        kind: u32 => "uint",
        /// Number of primitives.
        primitive_count: u32 => "uint",
        /// Image width.
        width: u32 => "uint",
        /// Image height.
        height: u32 => "uint",
    }
}

gpu_struct! {
    /// One query of the BRDF evaluation pass: directions in the local shading frame.
    GpuEvalQuery {
        /// Incident direction (unit, local frame); w unused.
        wi: [f32; 4] => "vec4",
        /// Outgoing direction (unit, local frame); w unused.
        wo: [f32; 4] => "vec4",
        /// Index into the material table.
        material: u32 => "uint",
        /// Padding.
        pad0: u32 => "uint",
        /// Padding.
        pad1: u32 => "uint",
        /// Padding.
        pad2: u32 => "uint",
    }
}

gpu_struct! {
    /// Push constants of `shaders/pass/env_build_copy.comp` and
    /// `shaders/pass/env_build_table.comp` (src/env/build.rs): the map's level-0 extent
    /// and, for the table, its stage (0: row CDFs, 1: marginal and header).
    GpuEnvBuild {
        /// Map width.
        width: u32 => "uint",
        /// Map height.
        height: u32 => "uint",
        /// Table stage.
        stage: u32 => "uint",
        /// Padding.
        pad0: u32 => "uint",
    }
}

gpu_struct! {
    /// Push constants of `shaders/pass/env_downsample.comp`: the extents of the source
    /// and destination mip levels of an environment map.
    GpuEnvDownsample {
        /// Source level width.
        src_width: u32 => "uint",
        /// Source level height.
        src_height: u32 => "uint",
        /// Destination level width.
        dst_width: u32 => "uint",
        /// Destination level height.
        dst_height: u32 => "uint",
    }
}

gpu_struct! {
    /// Header of the environment importance-sampling table (`shaders/include/env_sampling.glsl`,
    /// [`crate::env::EnvSampling`]); the table's floats follow it in the same buffer.
    GpuEnvTableHeader {
        /// Map width W (columns).
        width: u32 => "uint",
        /// Map height H (rows).
        height: u32 => "uint",
        /// 1 when the map has no luminance and the table samples the sphere uniformly.
        uniform_fallback: u32 => "uint",
        /// Float offset (into the floats after the header) of the guide tables
        /// ([`crate::env::EnvSampling::guide_floats`]).
        guide_base: u32 => "uint",
    }
}

gpu_struct! {
    /// Push constants of the environment-lighting passes (`shaders/pass/env_*.comp`).
    GpuEnvParams {
        /// Viewer, as in [`GpuView::eye`].
        eye: [f32; 4] => "vec4",
        /// Image width in pixels.
        width: u32 => "uint",
        /// Image height in pixels.
        height: u32 => "uint",
        /// Number of materials in the material table.
        material_count: u32 => "uint",
        /// Samples (or grid directions) per pixel in this dispatch.
        samples: u32 => "uint",
        /// Filtered importance sampling: added to ½·log2(Ωs/Ωp).
        lod_bias: f32 => "float",
        /// Seed of the per-pixel Cranley–Patterson rotation.
        seed: u32 => "uint",
        /// Index of this dispatch's first sample in the whole sequence (progressive reference).
        first_sample: u32 => "uint",
        /// Length of the whole sequence (progressive reference), else `samples`.
        total_samples: u32 => "uint",
        /// Level-0 width of the environment map.
        env_width: u32 => "uint",
        /// Level-0 height of the environment map.
        env_height: u32 => "uint",
        /// Number of mip levels of the environment map.
        env_levels: u32 => "uint",
        /// MIS heuristic: 0 = balance, 1 = power (β = 2).
        heuristic: u32 => "uint",
        /// `split`: light samples of the `samples` (the rest are BRDF samples).
        light_samples: u32 => "uint",
        /// `split`: 2 (per-pixel light sampler) or 1 (the lights' table) when the map was
        /// split into lights and a residual, else 0 (the pass is then plain `fis`).
        split_lights: u32 => "uint",
        /// `split` with `split_lights` = 2: the per-pixel sampler's blocks
        /// (`crate::env::split::LightCells`, at most `SPLIT_MAX_CELLS`), else 0. Pushed
        /// (it is also in the light table) so the cost model sees the loop's trip count.
        split_cells: u32 => "uint",
        /// Padding.
        pad1: u32 => "uint",
    }
}

gpu_struct! {
    /// One query of the BRDF sampling pass (`shaders/pass/brdf_sample.comp`).
    GpuSampleQuery {
        /// Outgoing direction (unit, local frame); w unused.
        wo: [f32; 4] => "vec4",
        /// Explicit uniform numbers (xy), used instead of the sequence when the pass's
        /// `explicit_u` push constant is 1; zw unused.
        u: [f32; 4] => "vec4",
        /// Index into the material table.
        material: u32 => "uint",
        /// Sequence index i.
        index: u32 => "uint",
        /// Seed (e.g. the pixel) of the hashed sequence and the rotation.
        seed: u32 => "uint",
        /// Padding.
        pad0: u32 => "uint",
    }
}

gpu_struct! {
    /// Push constants of `shaders/pass/env_prefilter.comp`: one level of the GGX-prefiltered
    /// radiance chain ([`crate::env::prefilter`]) from the source environment map.
    GpuPrefilterParams {
        /// Level-0 width of the source map.
        src_width: u32 => "uint",
        /// Level-0 height of the source map.
        src_height: u32 => "uint",
        /// Mip levels of the source map.
        src_levels: u32 => "uint",
        /// Width of the level being written.
        dst_width: u32 => "uint",
        /// Height of the level being written.
        dst_height: u32 => "uint",
        /// GGX importance samples per texel.
        samples: u32 => "uint",
        /// GGX α of this level (0: a plain resampling of the source).
        alpha: f32 => "float",
        /// Padding.
        pad0: u32 => "uint",
    }
}

gpu_struct! {
    /// Push constants of `shaders/pass/env_prefiltered.comp` (split-sum environment lighting).
    GpuPrefilteredParams {
        /// Viewer, as in [`GpuView::eye`].
        eye: [f32; 4] => "vec4",
        /// Image width in pixels.
        width: u32 => "uint",
        /// Image height in pixels.
        height: u32 => "uint",
        /// Number of materials in the material table.
        material_count: u32 => "uint",
        /// Levels of the prefiltered radiance chain.
        levels: u32 => "uint",
    }
}

/// The conversion of a CPU-side (f64) description into the table entry the GPU reads.
///
/// It lives here, with the layouts, so that `brdf/` stays a pure f64 library that
/// knows nothing of the GPU.
pub trait ToGpu {
    /// The GPU layout of the entry.
    type Gpu: Pod;
    /// The entry, rounded to the f32 values the shaders see.
    fn to_gpu(&self) -> Self::Gpu;
}

impl ToGpu for crate::brdf::Material {
    type Gpu = GpuMaterial;

    /// The material-table entry: the model's two colours (diffuse, specular; which
    /// parameters those are depends on the model) and its scalars.
    fn to_gpu(&self) -> GpuMaterial {
        use crate::brdf::BrdfKind;
        let p = &self.params;
        let v4 = |c: glam::DVec3| [c.x as f32, c.y as f32, c.z as f32, 0.0];
        let (diffuse, specular) = match self.kind {
            BrdfKind::AshikhminShirley => (p.rd, p.rs),
            BrdfKind::GgxAniso => (p.kd, p.f0),
            _ => (p.kd, p.ks),
        };
        GpuMaterial {
            diffuse: v4(diffuse),
            specular: v4(specular),
            n: p.n as f32,
            alpha_x: p.alpha_x as f32,
            alpha_y: p.alpha_y as f32,
            nu: p.nu as f32,
            nv: p.nv as f32,
            kind: self.kind as u32,
            // Frame-local: the scene tables set it when they pack the maps.
            factor: 0,
            pad1: 0,
        }
    }
}

/// Material id marking background pixels in the G-buffer.
pub const BACKGROUND_ID: u32 = u32::MAX;

/// Fewest entries of the material and light tables the direct pass binds, zeroed
/// entries past the scene's: `shaders/pass/direct.comp` reads lights 0 to 3 (and
/// material 0) at constant indices before any branch, whatever the counts (the one
/// kind of buffer read llvmpipe does once per SIMD group, docs/roofline.md).
pub const MIN_TABLE_ENTRIES: u32 = 4;

/// Edge of a screen tile of the per-tile binning (`src/pass/tiles.rs`), in pixels: the
/// 8×8 workgroup of the 2-D passes, so one workgroup shades one tile.
pub const TILE_SIZE: u32 = 8;
/// Tile lists of the binning: one per BRDF kind.
pub const TILE_BINS: u32 = crate::brdf::BrdfKind::ALL.len() as u32;
/// 32-bit words before the tile masks in the tile buffer: per bin, a
/// `VkDispatchIndirectCommand` (x, y, z = 1: see [`TILE_GROUPS_X`]) and the number of
/// tiles in the list.
pub const TILE_HEADER_WORDS: u32 = 4 * TILE_BINS;
/// Most workgroups per row of a tiled pass's indirect dispatch: a list of n tiles runs
/// as min(n, this) × ⌈n / this⌉ workgroups, workgroup (x, y) taking entry
/// y · this + x, so no group count passes the 65,535 every Vulkan device supports
/// (`maxComputeWorkGroupCount` is at least that in x and y).
pub const TILE_GROUPS_X: u32 = 4096;

/// Binding of the raster G-buffer pass's normal texture (`shaders/pass/gbuffer_raster.frag`).
pub const RASTER_NORMAL_TEXTURE_BINDING: u32 = 0;
/// Binding of the raster pass's anisotropy texture.
pub const RASTER_ANISOTROPY_TEXTURE_BINDING: u32 = 1;
/// Binding of the raster pass's texture sampler.
pub const RASTER_SAMPLER_BINDING: u32 = 2;
/// Binding of the raster pass's base colour texture (glTF `baseColorTexture`, sRGB).
pub const RASTER_BASE_COLOR_TEXTURE_BINDING: u32 = 3;
/// Binding of the raster pass's metallic-roughness texture (G roughness, B metallic).
pub const RASTER_METALLIC_ROUGHNESS_TEXTURE_BINDING: u32 = 4;
/// Binding of the raster pass's occlusion texture (R).
pub const RASTER_OCCLUSION_TEXTURE_BINDING: u32 = 5;
/// Binding of the raster pass's per-draw table: an `R32G32B32A32_SFLOAT` image of
/// `RASTER_DRAW_TEXELS` texels per row, one row per draw (its factors and the three
/// extra textures' transforms; the push block is full). A texel table rather than a
/// storage buffer keeps the graphics pipeline's descriptors to images and samplers.
pub const RASTER_DRAW_TABLE_BINDING: u32 = 6;
/// Texels per row of the raster pass's per-draw table (layout: `DrawRow` in
/// `src/gbuffer/raster.rs`).
pub const RASTER_DRAW_TEXELS: u32 = 8;
/// Per-draw table flag (in texel 1's w): the draw's material is glTF
/// metallic-roughness, so its pixels get per-pixel parameters (`pixel_mra.a = 1`).
pub const RASTER_ROW_METALLIC_ROUGHNESS: u32 = 1;
/// Per-draw table flag: a base colour texture applies.
pub const RASTER_ROW_BASE_MAP: u32 = 1 << 1;
/// Per-draw table flag: the base colour texture reads UV set 1.
pub const RASTER_ROW_BASE_UV1: u32 = 1 << 2;
/// Per-draw table flag: a metallic-roughness texture applies.
pub const RASTER_ROW_MR_MAP: u32 = 1 << 3;
/// Per-draw table flag: the metallic-roughness texture reads UV set 1.
pub const RASTER_ROW_MR_UV1: u32 = 1 << 4;
/// Per-draw table flag: an occlusion texture applies.
pub const RASTER_ROW_OCCLUSION_MAP: u32 = 1 << 5;
/// Per-draw table flag: the occlusion texture reads UV set 1.
pub const RASTER_ROW_OCCLUSION_UV1: u32 = 1 << 6;
/// Binding of the optional per-pixel base colour image ([`crate::gbuffer::PixelMaterial`])
/// in every shading pass (`shaders/include/shading.glsl`); 0–11 are the passes' own.
pub const PIXEL_BASE_BINDING: u32 = 12;
/// Binding of the optional per-pixel metallic / roughness / anisotropy image.
pub const PIXEL_MRA_BINDING: u32 = 13;
/// The raster pass's push constants pack the material id (the low
/// `RASTER_MATERIAL_BITS` bits) with the `RASTER_*` flags above it: push constants are
/// 128 bytes on lavapipe.
pub const RASTER_MATERIAL_BITS: u32 = 24;
/// Raster push-constant flag: back faces are drawn with flipped normals (else discarded).
pub const RASTER_DOUBLE_SIDED: u32 = 1 << 24;
/// Raster push-constant flag: a normal texture applies.
pub const RASTER_NORMAL_MAP: u32 = 1 << 25;
/// Raster push-constant flag: the normal texture reads UV set 1 (else 0).
pub const RASTER_NORMAL_UV1: u32 = 1 << 26;
/// Raster push-constant flag: an anisotropy texture applies.
pub const RASTER_ANISOTROPY_MAP: u32 = 1 << 27;
/// Raster push-constant flag: the anisotropy texture reads UV set 1 (else 0).
pub const RASTER_ANISOTROPY_UV1: u32 = 1 << 28;

gpu_struct! {
    /// Push constants of `shaders/pass/tile_compact.comp`.
    GpuTileParams {
        /// Tiles per row.
        tiles_x: u32 => "uint",
        /// Tile rows.
        tiles_y: u32 => "uint",
        /// Padding.
        pad0: u32 => "uint",
        /// Padding.
        pad1: u32 => "uint",
    }
}

/// The generated contents of `shaders/include/layout.glsl`.
pub fn glsl_layout() -> String {
    let mut s = String::from(
        "// GENERATED by `burnish dev generate` from src/gpu.rs. Do not edit.\n\
         // std430-compatible declarations of the structs shared with the CPU.\n\n\
         #ifndef BURNISH_INCLUDE_LAYOUT_GLSL\n\
         #define BURNISH_INCLUDE_LAYOUT_GLSL\n\n",
    );
    s.push_str(&format!("const uint BACKGROUND_ID = {}u;\n", BACKGROUND_ID));
    for k in crate::brdf::BrdfKind::ALL
        .into_iter()
        .chain([crate::brdf::BrdfKind::Factorized])
    {
        s.push_str(&format!(
            "const uint BRDF_{} = {}u;\n",
            k.name().to_uppercase(),
            k as u32
        ));
    }
    s.push_str(&format!(
        "const uint FACTOR_HEADER_WORDS = {}u;\n",
        crate::brdf::factorized::HEADER_WORDS
    ));
    s.push_str(&format!(
        "const uint FACTOR_ALBEDO_SIZE = {}u;\n",
        crate::brdf::factorized::ALBEDO_SIZE
    ));
    s.push_str(&format!("const uint TILE_SIZE = {TILE_SIZE}u;\n"));
    s.push_str(&format!("const uint TILE_BINS = {TILE_BINS}u;\n"));
    s.push_str(&format!(
        "const uint TILE_HEADER_WORDS = {TILE_HEADER_WORDS}u;\n"
    ));
    s.push_str(&format!("const uint TILE_GROUPS_X = {TILE_GROUPS_X}u;\n"));
    s.push_str(&format!(
        "const uint MIN_TABLE_ENTRIES = {MIN_TABLE_ENTRIES}u;\n"
    ));
    // Macros, not constants: the bindings appear in layout qualifiers.
    for (name, value) in [
        (
            "RASTER_NORMAL_TEXTURE_BINDING",
            RASTER_NORMAL_TEXTURE_BINDING,
        ),
        (
            "RASTER_ANISOTROPY_TEXTURE_BINDING",
            RASTER_ANISOTROPY_TEXTURE_BINDING,
        ),
        ("RASTER_SAMPLER_BINDING", RASTER_SAMPLER_BINDING),
        (
            "RASTER_BASE_COLOR_TEXTURE_BINDING",
            RASTER_BASE_COLOR_TEXTURE_BINDING,
        ),
        (
            "RASTER_METALLIC_ROUGHNESS_TEXTURE_BINDING",
            RASTER_METALLIC_ROUGHNESS_TEXTURE_BINDING,
        ),
        (
            "RASTER_OCCLUSION_TEXTURE_BINDING",
            RASTER_OCCLUSION_TEXTURE_BINDING,
        ),
        ("RASTER_DRAW_TABLE_BINDING", RASTER_DRAW_TABLE_BINDING),
        ("PIXEL_BASE_BINDING", PIXEL_BASE_BINDING),
        ("PIXEL_MRA_BINDING", PIXEL_MRA_BINDING),
        // Specialization-constant ids, defined once in src/shader/mod.rs.
        ("BRDF_ONLY_CONSTANT_ID", crate::shader::BRDF_CONSTANT_ID),
        ("TILED_CONSTANT_ID", crate::shader::TILED_CONSTANT_ID),
        (
            "TANGENT_FRAME_CONSTANT_ID",
            crate::shader::TANGENT_CONSTANT_ID,
        ),
        ("FIS_VARIANT_CONSTANT_ID", crate::shader::FIS_CONSTANT_ID),
        (
            "PER_PIXEL_MATERIAL_CONSTANT_ID",
            crate::shader::PER_PIXEL_CONSTANT_ID,
        ),
        (
            "ENV_SAMPLER_CONSTANT_ID",
            crate::shader::ENV_SAMPLER_CONSTANT_ID,
        ),
        (
            "BASELINE_KERNELS_CONSTANT_ID",
            crate::shader::BASELINE_CONSTANT_ID,
        ),
    ] {
        s.push_str(&format!("#define {name} {value}\n"));
    }
    for (name, value) in [
        ("RASTER_MATERIAL_BITS", RASTER_MATERIAL_BITS),
        ("RASTER_DOUBLE_SIDED", RASTER_DOUBLE_SIDED),
        ("RASTER_NORMAL_MAP", RASTER_NORMAL_MAP),
        ("RASTER_NORMAL_UV1", RASTER_NORMAL_UV1),
        ("RASTER_ANISOTROPY_MAP", RASTER_ANISOTROPY_MAP),
        ("RASTER_ANISOTROPY_UV1", RASTER_ANISOTROPY_UV1),
        ("RASTER_DRAW_TEXELS", RASTER_DRAW_TEXELS),
        (
            "RASTER_ROW_METALLIC_ROUGHNESS",
            RASTER_ROW_METALLIC_ROUGHNESS,
        ),
        ("RASTER_ROW_BASE_MAP", RASTER_ROW_BASE_MAP),
        ("RASTER_ROW_BASE_UV1", RASTER_ROW_BASE_UV1),
        ("RASTER_ROW_MR_MAP", RASTER_ROW_MR_MAP),
        ("RASTER_ROW_MR_UV1", RASTER_ROW_MR_UV1),
        ("RASTER_ROW_OCCLUSION_MAP", RASTER_ROW_OCCLUSION_MAP),
        ("RASTER_ROW_OCCLUSION_UV1", RASTER_ROW_OCCLUSION_UV1),
    ] {
        s.push_str(&format!("#define {name} {value}u\n"));
    }
    s.push('\n');
    for decl in [
        GpuMaterial::GLSL,
        GpuLight::GLSL,
        GpuView::GLSL,
        GpuPrimitive::GLSL,
        GpuCamera::GLSL,
        GpuEvalQuery::GLSL,
        GpuSampleQuery::GLSL,
        GpuEnvBuild::GLSL,
        GpuEnvDownsample::GLSL,
        GpuEnvTableHeader::GLSL,
        GpuEnvParams::GLSL,
        GpuPrefilterParams::GLSL,
        GpuPrefilteredParams::GLSL,
        GpuTileParams::GLSL,
    ] {
        s.push_str(decl);
        s.push('\n');
    }
    s.push_str("#endif // BURNISH_INCLUDE_LAYOUT_GLSL\n");
    s
}
