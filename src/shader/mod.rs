//! Shaders: GLSL under `shaders/` is the single source of GPU code.
//!
//! The sources are embedded in the binary ([`sources`]), `#include`s are resolved by
//! the project itself ([`preprocess`]), and naga compiles the result to SPIR-V at run
//! time ([`compile()`]), resolving specialization constants (naga overrides) per
//! pipeline variant so dead code is gone before the driver sees it. [`tools`] wraps
//! glslangValidator and spirv-val, used to cross-check naga's output.

pub mod cache;
pub mod compile;
pub mod kernel;
pub mod ops;
pub mod preprocess;
pub mod sources;
pub mod tools;

pub use cache::VariantCache;
pub use compile::{compile, Variant};

/// The passes, by file (relative to `shaders/`): every `.comp` entry file, the
/// test and benchmark ones included, and the raster G-buffer pass's `.vert` and `.frag`. Each has a committed SPIR-V build of its default
/// variant in `spirv/<stem>.spv`, checked by `spirv-val`.
pub const PASSES: &[&str] = &[
    "pass/brdf_eval.comp",
    "pass/brdf_sample.comp",
    "pass/direct.comp",
    "pass/gbuffer_analytic.comp",
    "pass/env_downsample.comp",
    "pass/env_build_copy.comp",
    "pass/env_build_table.comp",
    "pass/env_prefilter.comp",
    "pass/env_prefiltered.comp",
    "pass/env_grid.comp",
    "pass/env_mc.comp",
    "pass/env_fis.comp",
    "pass/fis_set.comp",
    "pass/env_mis.comp",
    "pass/env_split.comp",
    "pass/env_reference.comp",
    "pass/tile_classify.comp",
    "pass/tile_compact.comp",
    "pass/roofline_fma.comp",
    "pass/env_sample_test.comp",
    "bench/direct_blinn_phong.comp",
    "bench/roofline_texture.comp",
    "bench/roofline_memory.comp",
    "bench/roofline_memory_random.comp",
    "bench/roofline_transcendental.comp",
    "bench/roofline_integer.comp",
    "bench/roofline_image_load.comp",
    "bench/roofline_image_store.comp",
    "bench/roofline_invocation.comp",
    "pass/gbuffer_raster.vert",
    "pass/gbuffer_raster.frag",
    "pass/gbuffer_raster_geometry.frag",
];

/// Path of the committed SPIR-V of a pass's default variant, relative to the repository
/// root: `spirv/<stem>.spv` for a compute pass, `spirv/<stem>.vert.spv` etc. otherwise.
pub fn committed_spirv_path(pass: &str) -> String {
    let stem = pass
        .rsplit('/')
        .next()
        .unwrap_or(pass)
        .trim_end_matches(".comp");
    format!("spirv/{stem}.spv")
}

/// `constant_id` of the BRDF selector in `shaders/include/brdf.glsl`: the default,
/// `BRDF_ALL` (0xFFFFFFFF), dispatches on each material's kind (the uber shader); a
/// BRDF index specializes the pass to that one model.
pub const BRDF_CONSTANT_ID: u32 = 0;

/// Value of [`BRDF_CONSTANT_ID`] meaning "every BRDF".
pub const BRDF_ALL: u32 = u32::MAX;

/// `constant_id` of `TILED` in `shaders/include/shading.glsl`: 1 makes a variant
/// specialized to one BRDF run over that kind's tile list (indirect dispatch, see
/// [`crate::pass::tiles`]); 0 (the default) runs it over the whole image.
pub const TILED_CONSTANT_ID: u32 = 1;

/// `constant_id` of `TANGENT_FRAME` in `shaders/include/shading.glsl`: 0 builds the
/// shading frame from the normal alone (the tangent is not read), for a variant whose
/// materials are all isotropic; 1 (the default) uses the G-buffer's tangent.
pub const TANGENT_CONSTANT_ID: u32 = 2;

/// `constant_id` of `FIS_VARIANT` in `shaders/include/env_lighting.glsl`: which
/// filtered-importance-sampling variant an environment pass runs (footprint, shared
/// set; `crate::pass::environment::Strategy::fis_variant`).
pub const FIS_CONSTANT_ID: u32 = 3;

/// `constant_id` of `PER_PIXEL_MATERIAL` in `shaders/include/shading.glsl` (emitted
/// into `layout.glsl` as a macro, [`crate::gpu::glsl_layout`]): 1 reads the glTF
/// metallic-roughness parameters of the G-buffer's optional per-pixel images
/// ([`crate::gbuffer::PixelMaterial`]) where a pixel is marked for them; 0 (the
/// default) uses the material table alone.
pub const PER_PIXEL_CONSTANT_ID: u32 = 4;

/// `constant_id` of `ENV_SAMPLER` in `shaders/include/env_sampling.glsl`: how an
/// environment sample picks its texel, 0 the CDF bisection (the default), 1 the alias
/// tables (`mis_alias`), 2 the bisection within the guide tables' bracket
/// (`mis_guided`: the same texels as 0; `crate::pass::environment::Strategy::env_sampler`).
pub const ENV_SAMPLER_CONSTANT_ID: u32 = 5;

/// `constant_id` of `BASELINE_KERNELS` in `shaders/include/baseline.glsl` (emitted into
/// `layout.glsl` as a macro): 1 runs the kernels as they were before issue 16's
/// speed-ups (the 24-step long division of every Hammersley point; the direct pass's
/// light reads in its loop), so one run can time both (`fis_baseline`,
/// `lights_baseline`, docs/roofline.md); 0 (the default) the current ones.
pub const BASELINE_CONSTANT_ID: u32 = 6;
