//! The `prefiltered` environment-lighting strategy: split-sum image-based lighting
//! (Karis 2013; Filament; the Khronos glTF sample viewer) from a [`Prefiltered`]
//! (`shaders/pass/env_prefiltered.comp`). One lookup per lobe, no noise, biased on
//! purpose: the lobe is assumed isotropic with N = V = R when prefiltering, the
//! Fresnel–masking term comes from a table, anisotropy is a bent normal, and every
//! BRDF is replaced by an equivalent GGX lobe. It returns the full reflected radiance:
//!
//! * specular = prefiltered(R, α)·(F0·A + B)·scale, R = normalize(mix(reflect(−v, bent
//!   normal), n, α²)) (Filament's `getSpecularDominantDirection`), read at
//!   lod = √α·(levels − 1), (A, B) = DFG(n·v, √α);
//! * diffuse = kd′·E(n)/π with E the SH9 irradiance (clamped at 0).
//!
//! # The mapping to an equivalent GGX lobe
//!
//! | BRDF | α | anisotropy | F0 (F90) | scale | kd′ |
//! |---|---|---|---|---|---|
//! | Lambert | – | – | – | 0 | kd |
//! | Blinn-Phong | √(2/(n+2)) | 0 | 1 (1) | ks | kd |
//! | Phong | √(2/(4n+2)) | 0 | 1 (1) | ks | kd |
//! | Banks | √(2/(4n+2)) | 0 | 1 (1) | ks·2/(n+2) | kd·8/(3π) |
//! | Ward, Ward–GMD | (αx+αy)/2 | (αx−αy)/(αx+αy) | 1 (1) | ks | kd |
//! | Ashikhmin–Shirley | from αu = √(2/(nu+2)), αv = √(2/(nv+2)) as Ward | as Ward | rs (1) | 1 | rd(1−rs)·g(n·v) |
//! | GGX | (αx+αy)/2 | (αx−αy)/(αx+αy) | f0 (1) | 1 | kd |
//! | factorized | from the table's fitted (αx, αy) as Ward | as Ward | – | its albedo A(ωo) in place of F0·A + B | 0 (in A) |
//!
//! * Blinn-Phong's exponent maps to a Beckmann-like α = √(2/(n+2)) (Walter et al. 2007),
//!   used as GGX's. Phong's lobe is around R, whose angle to wi is about twice the
//!   half-vector's angle to n, so Phong n is Blinn-Phong 4n.
//! * Models without Fresnel (Phong, Blinn-Phong, Banks, Ward) take F0 = F90 = 1: the
//!   factor is A + B, the GGX directional albedo, times ks, so a white furnace returns
//!   about ks·(A + B) ≤ ks for the lobe (plus kd).
//! * Banks is a fibre model; its lobe is treated as Phong's with the same n, but its
//!   specular term ks·lobe/π is unnormalized, so its energy is Phong's times 2/(n+2); its
//!   diffuse kd·sin(wi, t)/π has sin(wi, t) replaced by its cosine-weighted hemispherical
//!   mean 8/(3π) (for a tangent in the surface).
//! * Ashikhmin–Shirley: its diffuse term rd(1−rs)(28/23π)g(wi)g(wo),
//!   g(w) = 1 − (1 − w·n/2)⁵, has directional albedo exactly rd(1−rs)·g(wo) under uniform
//!   light (g(wi) integrates to 23/28 against cos θ/π), used as kd′; its specular has
//!   Schlick's Fresnel with rs.
//! * A factored BRDF has no parameters to map: its table carries the GGX lobe whose
//!   half-vector slopes have q's medians and its tabulated directional albedo
//!   ([`crate::brdf::factorized`], "The prefiltered strategy's lobe"), which replaces
//!   the DFG term and holds the diffuse part too, so a white furnace returns the
//!   factored BRDF's albedo up to its grid's interpolation.
//! * Anisotropy (Filament's parametrization, αt = α(1+a), αb = α(1−a)): the reflection
//!   normal is bent (Filament `getReflectedVector`, `shaders/src/surface_light_indirect.fs`):
//!   d = b if a ≥ 0 else t, anisotropicTangent = d × v, anisotropicNormal =
//!   anisotropicTangent × d, bentNormal = normalize(mix(n, anisotropicNormal,
//!   ¼·|a|·saturate(5√α))). Filament bends by the full |a|·saturate(5√α), an artistic
//!   stretch of the highlight (its own source calls it "faux" anisotropy): against an
//!   f64 convolution (`tests/environment_prefiltered.rs`, √(αx·αy) = 0.15) the full bend
//!   swings R far past the lobe at grazing view and loses to the plain isotropic
//!   lookup of α = √(αx·αy) from αx/αy = 1.2 on (0.37 against 0.17 relative RMSE at
//!   ratio 2, 0.60 against 0.32 at 4). The direction and the lookup roughness were not
//!   the problem: bending towards the rougher axis instead is worse at every strength,
//!   and α = (αt+αb)/2 beats √(αt·αb). A quarter of the bend was the best of the
//!   strengths tried (10%, 25%, 50%, 100%) and beats the isotropic lookup at every
//!   ratio from 1.05 to 4 with either axis rougher; it is fitted at that one roughness.
//!
//! # How far the mapping is from each BRDF
//!
//! On a constant map (the white furnace of `tests/environment_prefiltered.rs`) only the
//! energy of the equivalent lobe matters, and its error against the f64 directional
//! albedo is bounded there per BRDF (measured worst over 24 views down to n·v = 0.09,
//! each bound about 1.25× it). GGX is exact up to the DFG table (isotropic; 3.8% for
//! αx, αy = 0.3, 0.5, looked up at (αx+αy)/2). For the others an equivalent lobe matches
//! the width, not the directional albedo, which GGX's A + B fixes: normalized Phong
//! (119%) and Blinn-Phong (160%) have no microfacet 1/(4 cos θi cos θo) term, so at
//! grazing view their lobes, near the horizon, weigh cos θi → 0 and their albedo falls
//! far below A + B; Banks (33%) is an unnormalized fibre lobe scaled as a whole; Ward
//! (146%), Ward–GMD (9.5%) and Ashikhmin–Shirley (41%, Schlick-weighted lobe and a
//! coupled diffuse term) have their own normalizations.
//!
//! Bindings: 0–6 as in `shaders/include/shading.glsl`, then the radiance chain (7) and
//! its sampler (8), the DFG table (9) and its sampler (10), the SH9 buffer (11), the
//! per-pixel material images (12, 13), the factored BRDFs' table (14).

use crate::env::prefilter::Prefiltered;
use crate::gbuffer::GBuffer;
use crate::gpu::GpuPrefilteredParams;
use crate::pass::tiles::TileBins;
use crate::pass::{Coverage, SceneTables};
use crate::vk::{raw, Binding, BindingKind, ComputePipeline, Context, Image};
use crate::Result;

/// The pass's shader file.
pub const SHADER: &str = "pass/env_prefiltered.comp";

/// The shading slots 0–6, then the split-sum tables, the per-pixel slots (12, 13) and
/// the factored BRDFs' table (14).
pub(crate) const BINDINGS: [BindingKind; 15] =
    with_factor_slot(super::with_pixel_slots(super::shading_layout::<12>(&[
        BindingKind::SampledImage,  // 7: prefiltered radiance chain
        BindingKind::Sampler,       // 8: its sampler
        BindingKind::SampledImage,  // 9: DFG table
        BindingKind::Sampler,       // 10: its sampler
        BindingKind::StorageBuffer, // 11: SH9 irradiance
    ])));

/// `layout` and a storage buffer after it (`FACTOR_BINDING` 14 in the shader).
const fn with_factor_slot(layout: [BindingKind; 14]) -> [BindingKind; 15] {
    let mut out = [BindingKind::StorageBuffer; 15];
    let mut i = 0;
    while i < 14 {
        out[i] = layout[i];
        i += 1;
    }
    out
}

/// Push-constant size of the pass.
pub(crate) const PUSH_SIZE: u32 = std::mem::size_of::<GpuPrefilteredParams>() as u32;

/// Records the pass with `pipeline` (a variant of [`SHADER`]): writes the reflected
/// radiance of `prefiltered`'s environment for the pixels `coverage` names.
/// `eye` is [`crate::gpu::GpuView::eye`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn record_with(
    pipeline: &ComputePipeline,
    ctx: &Context,
    cmd: raw::CommandBuffer,
    gbuffer: &GBuffer,
    tables: &SceneTables,
    tiles: &TileBins,
    material_count: u32,
    eye: [f32; 4],
    prefiltered: &Prefiltered,
    output: &Image,
    coverage: Coverage<'_>,
) -> Result<()> {
    let params = GpuPrefilteredParams {
        eye,
        width: gbuffer.width(),
        height: gbuffer.height(),
        material_count,
        levels: prefiltered.levels,
    };
    let mut bindings = super::shading_bindings(gbuffer, tables, tiles, output);
    bindings.extend([
        Binding::SampledImage(&prefiltered.radiance),
        Binding::Sampler(&prefiltered.radiance_sampler),
        Binding::SampledImage(&prefiltered.dfg),
        Binding::Sampler(&prefiltered.dfg_sampler),
        Binding::Buffer(&prefiltered.irradiance),
    ]);
    super::push_pixel_bindings(&mut bindings, gbuffer, tables);
    bindings.push(Binding::Buffer(&tables.factor));
    super::dispatch_shading(
        pipeline,
        ctx,
        cmd,
        &bindings,
        bytemuck::bytes_of(&params),
        (gbuffer.width(), gbuffer.height()),
        coverage,
    )
}
