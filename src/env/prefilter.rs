//! Precomputed environment lighting for the `prefiltered` strategy (split-sum, Karis
//! 2013 "Real Shading in Unreal Engine 4"; as in Filament and the Khronos glTF sample
//! viewer): biased on purpose, one texture lookup per pixel and lobe.
//!
//! * **Radiance chain** ([`Prefiltered::radiance`]): an RGBA32F equirect of
//!   [`WIDTH`]×[`HEIGHT`] with [`LEVELS`] mip levels (256×128 … 8×4). Level k holds the
//!   map convolved with the isotropic GGX lobe of perceptual roughness r = k/(LEVELS−1)
//!   (α = r²) under the split-sum assumption N = V = R, weighted by N·L (Karis). Level 0
//!   (r = 0) is the source resampled. Built on the GPU by `shaders/pass/env_prefilter.comp`
//!   with [`PREFILTER_SAMPLES`] GGX samples per texel, each read from the source mip
//!   chain by filtered importance sampling (lod = ½ log2(Ωs/Ωp) + 1), which removes the
//!   fireflies a bright sun would otherwise leave. Look up at lod = r·(LEVELS−1).
//! * **DFG table** ([`Prefiltered::dfg`]): [`DFG_SIZE`]² texels, u = n·v, v = perceptual
//!   roughness (texel centres at (i+½)/DFG_SIZE), rg = (A, B) with
//!   ∫ f_GGX cos θ dω = F0·A + B for Schlick's Fresnel and the height-correlated Smith
//!   masking of `shaders/brdf/ggx_aniso.glsl` ([`dfg`]). Computed on the CPU in f64
//!   (stratified visible-normal sampling, Heitz 2018, [`DFG_STRATA`]² samples per texel)
//!   and stored as RGBA32F (ba = 0), the format environment maps already require to be
//!   filterable.
//! * **Irradiance** ([`Prefiltered::irradiance`]): nine spherical-harmonic coefficients
//!   (Ramamoorthi & Hanrahan 2001), projected in f64 with the exact integral of each
//!   basis function over each texel, so a piecewise-constant map is projected without
//!   quadrature error ([`Irradiance`]).

use std::f64::consts::PI;
use std::sync::OnceLock;

use glam::{DVec2, DVec3};

use super::{gpu::FORMAT, EnvMap, GpuEnvMap};
use crate::gpu::GpuPrefilterParams;
use crate::shader::kernel::{groups_2d, load_pipeline};
use crate::shader::Variant;
use crate::vk::{raw, Binding, BindingKind, Buffer, Context, Image, Sampler};
use crate::Result;

/// Levels of the prefiltered radiance chain: level k is perceptual roughness k/(LEVELS−1).
pub const LEVELS: u32 = 6;
/// Level-0 width of the radiance chain.
pub const WIDTH: u32 = 256;
/// Level-0 height of the radiance chain.
pub const HEIGHT: u32 = 128;
/// GGX samples per texel of the radiance chain.
pub const PREFILTER_SAMPLES: u32 = 512;
/// Edge of the DFG table.
pub const DFG_SIZE: u32 = 64;
/// The DFG table integrates each texel with DFG_STRATA² stratified samples.
pub const DFG_STRATA: u32 = 64;
/// The shader file of the radiance-chain pass.
pub const PREFILTER_SHADER: &str = "pass/env_prefilter.comp";

const PREFILTER_BINDINGS: [BindingKind; 3] = [
    BindingKind::SampledImage,
    BindingKind::Sampler,
    BindingKind::StorageImage,
];

/// Split-sum DFG terms (A, B) of isotropic GGX at `nv` = n·v and perceptual roughness
/// `roughness` (α = roughness²): the directional albedo ∫ f cos θ dω of the specular
/// GGX lobe of `ggx_aniso` with Schlick Fresnel F = F0 + (1 − F0)(1 − v·h)⁵ is F0·A + B.
/// f64, `strata`² stratified visible-normal samples (weight G2/G1, so the estimate has
/// little variance even at grazing view).
pub fn dfg(nv: f64, roughness: f64, strata: u32) -> [f64; 2] {
    let alpha = (roughness * roughness).max(1e-6);
    let nv = nv.clamp(1e-6, 1.0);
    let v = DVec3::new((1.0 - nv * nv).max(0.0).sqrt(), 0.0, nv);
    let lambda = |w: DVec3| {
        let t2 = (w.x * w.x + w.y * w.y) / (w.z * w.z);
        0.5 * ((1.0 + alpha * alpha * t2).sqrt() - 1.0)
    };
    let lv = lambda(v);
    let (mut a, mut b) = (0.0, 0.0);
    for i in 0..strata {
        for j in 0..strata {
            // The energy lost at low roughness sits in the rare samples near the rim of
            // the projected disc (u.x → 1): u.x = 1 − (1 − t)², with t stratified and
            // weight du.x/dt = 2(1 − t), puts more strata there.
            let t = (f64::from(i) + 0.5) / f64::from(strata);
            let jac = 2.0 * (1.0 - t);
            let u = DVec2::new(
                1.0 - (1.0 - t) * (1.0 - t),
                (f64::from(j) + 0.5) / f64::from(strata),
            );
            let h = sample_vndf(v, alpha, u);
            let vh = v.dot(h);
            let l = 2.0 * vh * h - v;
            if l.z <= 0.0 {
                continue;
            }
            let w = jac * (1.0 + lv) / (1.0 + lv + lambda(l));
            let fc = (1.0 - vh).clamp(0.0, 1.0).powi(5);
            a += (1.0 - fc) * w;
            b += fc * w;
        }
    }
    let n = f64::from(strata * strata);
    [a / n, b / n]
}

/// Heitz 2018, "Sampling the GGX distribution of visible normals", isotropic α.
fn sample_vndf(v: DVec3, alpha: f64, u: DVec2) -> DVec3 {
    let vh = DVec3::new(alpha * v.x, alpha * v.y, v.z).normalize();
    let lensq = vh.x * vh.x + vh.y * vh.y;
    let t1 = if lensq > 0.0 {
        DVec3::new(-vh.y, vh.x, 0.0) / lensq.sqrt()
    } else {
        DVec3::X
    };
    let t2 = vh.cross(t1);
    let r = u.x.sqrt();
    let phi = 2.0 * PI * u.y;
    let p1 = r * phi.cos();
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
    let nh = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * vh;
    DVec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(0.0)).normalize()
}

/// The DFG table as uploaded: row j (roughness (j+½)/DFG_SIZE) of texels i (n·v =
/// (i+½)/DFG_SIZE), each (A, B, 0, 0). Computed once per process.
pub fn dfg_table() -> &'static [[f32; 4]] {
    static TABLE: OnceLock<Vec<[f32; 4]>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let k = f64::from(DFG_SIZE);
        let mut t = Vec::with_capacity((DFG_SIZE * DFG_SIZE) as usize);
        for j in 0..DFG_SIZE {
            for i in 0..DFG_SIZE {
                let [a, b] = dfg(
                    (f64::from(i) + 0.5) / k,
                    (f64::from(j) + 0.5) / k,
                    DFG_STRATA,
                );
                t.push([a as f32, b as f32, 0.0, 0.0]);
            }
        }
        t
    })
}

/// Real SH normalization constants of the nine basis functions, in the order of
/// [`Irradiance::coeffs`].
const SH_NORM: [f64; 9] = [
    0.282_094_791_773_878_1, // 1
    0.488_602_511_902_919_9, // x
    0.488_602_511_902_919_9, // y
    0.488_602_511_902_919_9, // z
    1.092_548_430_592_079_2, // xy
    1.092_548_430_592_079_2, // yz
    1.092_548_430_592_079_2, // xz
    0.315_391_565_252_520,   // 3y² − 1
    0.546_274_215_296_039_6, // x² − z²
];

/// Cosine-lobe convolution factors Â_l (Ramamoorthi & Hanrahan 2001): π, 2π/3, π/4.
const SH_CONV: [f64; 9] = [
    PI,
    2.0 * PI / 3.0,
    2.0 * PI / 3.0,
    2.0 * PI / 3.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
];

/// Irradiance E(n) = ∫ L(ω) max(0, n·ω) dω of a map to second order in spherical
/// harmonics (Ramamoorthi & Hanrahan 2001), in world space (+Y up, the map's convention).
///
/// `coeffs[i]` is Â_l·c_i·L_i, the projection L_i = ∫ L c_i m_i dω already convolved and
/// scaled by the basis constant, so E(n) = Σ coeffs\[i\]·m_i(n) with the monomials
/// m = (1, x, y, z, xy, yz, xz, 3y² − 1, x² − z²). The GPU evaluates the same sum
/// (`shaders/pass/env_prefiltered.comp`, clamped at 0: nine coefficients ring
/// negative opposite a strong sun).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Irradiance {
    /// Convolved coefficients, rgb.
    pub coeffs: [DVec3; 9],
}

impl Irradiance {
    /// Projects `map`, integrating each monomial exactly over each texel's
    /// (θ, φ) rectangle: a constant map of radiance L gives E = π·L up to rounding.
    pub fn from_map(map: &EnvMap) -> Irradiance {
        let (w, h) = (map.width(), map.height());
        // φ integrals per column: ∫1, ∫sin φ, ∫cos φ, ∫sin φ cos φ, ∫cos 2φ.
        let cols: Vec<[f64; 5]> = (0..w)
            .map(|x| {
                let p0 = 2.0 * PI * f64::from(x) / f64::from(w);
                let p1 = 2.0 * PI * f64::from(x + 1) / f64::from(w);
                [
                    p1 - p0,
                    p0.cos() - p1.cos(),
                    p1.sin() - p0.sin(),
                    0.5 * (p1.sin().powi(2) - p0.sin().powi(2)),
                    0.5 * ((2.0 * p1).sin() - (2.0 * p0).sin()),
                ]
            })
            .collect();
        let mut acc = [DVec3::ZERO; 9];
        for y in 0..h {
            let t0 = PI * f64::from(y) / f64::from(h);
            let t1 = PI * f64::from(y + 1) / f64::from(h);
            let (c0, c1) = (t0.cos(), t1.cos());
            let (s0, s1) = (t0.sin(), t1.sin());
            // θ integrals against sin θ dθ of: 1, sin θ, cos θ, sin θ cos θ, sin² θ, 3cos² θ − 1.
            let s_1 = super::cos_difference(t0, t1);
            let s_sin = 0.5 * (t1 - t0) - 0.25 * ((2.0 * t1).sin() - (2.0 * t0).sin());
            let s_cos = 0.5 * (s1 * s1 - s0 * s0);
            let s_sincos = (s1.powi(3) - s0.powi(3)) / 3.0;
            let s_sin2 = s_1 - (c0.powi(3) - c1.powi(3)) / 3.0;
            let s_q = (c0.powi(3) - c1.powi(3)) - s_1;
            for (x, col) in cols.iter().enumerate() {
                let t = map.texel(x as u32, y);
                let l = DVec3::new(f64::from(t[0]), f64::from(t[1]), f64::from(t[2]));
                if l == DVec3::ZERO {
                    continue;
                }
                // d = (sin θ sin φ, cos θ, −sin θ cos φ).
                let m = [
                    s_1 * col[0],
                    s_sin * col[1],
                    s_cos * col[0],
                    -s_sin * col[2],
                    s_sincos * col[1],
                    -s_sincos * col[2],
                    -s_sin2 * col[3],
                    s_q * col[0],
                    -s_sin2 * col[4],
                ];
                for i in 0..9 {
                    acc[i] += l * m[i];
                }
            }
        }
        let mut coeffs = [DVec3::ZERO; 9];
        for i in 0..9 {
            coeffs[i] = acc[i] * (SH_CONV[i] * SH_NORM[i] * SH_NORM[i]);
        }
        Irradiance { coeffs }
    }

    /// E(n) for a unit world-space normal `n` (not clamped).
    pub fn eval(&self, n: DVec3) -> DVec3 {
        let m = [
            1.0,
            n.x,
            n.y,
            n.z,
            n.x * n.y,
            n.y * n.z,
            n.x * n.z,
            3.0 * n.y * n.y - 1.0,
            n.x * n.x - n.z * n.z,
        ];
        (0..9).map(|i| self.coeffs[i] * m[i]).sum()
    }

    /// The storage-buffer contents the shader reads (`vec4 sh[9]`, rgb used).
    pub fn to_gpu(&self) -> [[f32; 4]; 9] {
        self.coeffs
            .map(|c| [c.x as f32, c.y as f32, c.z as f32, 0.0])
    }
}

/// The precomputed lighting of one environment map. Destroy it with
/// [`Prefiltered::destroy`].
#[derive(Debug)]
pub struct Prefiltered {
    /// The GGX-prefiltered radiance chain (see the module docs), layout GENERAL.
    pub radiance: Image,
    /// The equirect sampler for [`Prefiltered::radiance`].
    pub radiance_sampler: Sampler,
    /// The DFG table (see the module docs), layout GENERAL.
    pub dfg: Image,
    /// The clamping sampler for [`Prefiltered::dfg`].
    pub dfg_sampler: Sampler,
    /// [`Irradiance::to_gpu`] as a storage buffer.
    pub irradiance: Buffer,
    /// The f64 irradiance the buffer was made from.
    pub sh: Irradiance,
    /// Levels of [`Prefiltered::radiance`] ([`LEVELS`]).
    pub levels: u32,
}

impl Prefiltered {
    /// Builds everything for `map` (`gpu` is its upload): the radiance chain on the GPU
    /// (one submission), the DFG table (CPU, cached per process) and the SH9 irradiance.
    pub fn build(ctx: &Context, gpu: &GpuEnvMap, map: &EnvMap) -> Result<Prefiltered> {
        let sh = Irradiance::from_map(map);
        let radiance =
            Image::new_2d_mipped(ctx, WIDTH, HEIGHT, FORMAT, LEVELS, "prefiltered radiance")?;
        let result = (|| {
            build_chain(ctx, gpu, &radiance)?;
            let radiance_sampler = Sampler::equirect(ctx, "prefiltered radiance sampler")?;
            let dfg = match Image::new_2d(ctx, DFG_SIZE, DFG_SIZE, FORMAT, "dfg table") {
                Ok(d) => d,
                Err(e) => {
                    radiance_sampler.destroy(ctx);
                    return Err(e);
                }
            };
            let uploaded = dfg
                .upload(ctx, bytemuck::cast_slice(dfg_table()))
                .and_then(|()| Sampler::clamped(ctx, "dfg table sampler"));
            let dfg_sampler = match uploaded {
                Ok(s) => s,
                Err(e) => {
                    dfg.destroy(ctx);
                    radiance_sampler.destroy(ctx);
                    return Err(e);
                }
            };
            let irradiance = match Buffer::from_slice(
                ctx,
                &sh.to_gpu(),
                raw::BufferUsageFlags::STORAGE_BUFFER,
                "sh9 irradiance",
            ) {
                Ok(b) => b,
                Err(e) => {
                    dfg_sampler.destroy(ctx);
                    dfg.destroy(ctx);
                    radiance_sampler.destroy(ctx);
                    return Err(e);
                }
            };
            Ok((radiance_sampler, dfg, dfg_sampler, irradiance))
        })();
        match result {
            Ok((radiance_sampler, dfg, dfg_sampler, irradiance)) => Ok(Prefiltered {
                radiance,
                radiance_sampler,
                dfg,
                dfg_sampler,
                irradiance,
                sh,
                levels: LEVELS,
            }),
            Err(e) => {
                radiance.destroy(ctx);
                Err(e)
            }
        }
    }

    /// Downloads level `level` of the radiance chain as rgba texels (row 0 at the top).
    pub fn download_level(&self, ctx: &Context, level: u32) -> Result<Vec<[f32; 4]>> {
        let bytes = self.radiance.download_level(ctx, level)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// Downloads the DFG table as uploaded (row j = roughness, texel i = n·v).
    pub fn download_dfg(&self, ctx: &Context) -> Result<Vec<[f32; 4]>> {
        let bytes = self.dfg.download(ctx)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }

    /// Destroys every resource (reverse creation order).
    pub fn destroy(self, ctx: &Context) {
        self.irradiance.destroy(ctx);
        self.dfg_sampler.destroy(ctx);
        self.dfg.destroy(ctx);
        self.radiance_sampler.destroy(ctx);
        self.radiance.destroy(ctx);
    }
}

fn build_chain(ctx: &Context, gpu: &GpuEnvMap, radiance: &Image) -> Result<()> {
    let pipeline = load_pipeline(
        ctx,
        PREFILTER_SHADER,
        &Variant::default(),
        &PREFILTER_BINDINGS,
        std::mem::size_of::<GpuPrefilterParams>() as u32,
    )?;
    let recorded = ctx.one_shot("prefiltered radiance chain", |cmd| {
        for level in 0..radiance.mip_levels() {
            let (dst_width, dst_height) = radiance.level_extent(level)?;
            let r = f64::from(level) / f64::from(radiance.mip_levels() - 1);
            let push = GpuPrefilterParams {
                src_width: gpu.size.0,
                src_height: gpu.size.1,
                src_levels: gpu.levels,
                dst_width,
                dst_height,
                samples: PREFILTER_SAMPLES,
                alpha: (r * r) as f32,
                pad0: 0,
            };
            // Levels only read the source, so they need no barrier between them.
            pipeline.dispatch(
                ctx,
                cmd,
                &[
                    Binding::SampledImage(&gpu.image),
                    Binding::Sampler(&gpu.sampler),
                    Binding::ImageLevel(radiance, level),
                ],
                bytemuck::bytes_of(&push),
                groups_2d(dst_width, dst_height),
            )?;
        }
        ctx.compute_barrier(cmd);
        Ok(())
    });
    pipeline.destroy(ctx);
    recorded
}
