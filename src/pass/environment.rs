//! Environment lighting: the reflected radiance of an HDR environment map, by one of
//! several strategies, one compute pass each (`shaders/pass/env_<name>.comp`).
//!
//! | strategy | what it does | bias |
//! |---|---|---|
//! | `prefiltered` | split-sum: a GGX-prefiltered radiance chain, a DFG table and SH9 irradiance, every BRDF mapped to an equivalent GGX lobe, anisotropy by Filament's bent normal ([`super::prefiltered`]) | biased on purpose |
//! | `grid` | N fixed stratified directions over the hemisphere, weighted by f cos θ dω | misses sharp lobes and small sources |
//! | `mc` | N BRDF-importance samples (Hammersley, per-pixel Cranley–Patterson rotation), mip level 0 | unbiased, noisy |
//! | `fis` | the `mc` samples, each read at lod = max(0, ½ log2(Ωs/Ωp) + bias), Ωs = 1/(N pdf), Ωp the level-0 texel's solid angle there (Colbert & Křivánek, GPU Gems 3 ch. 20): an isotropic footprint | biased (blur), far less noise |
//! | `fis_aniso` | `fis` with an anisotropic footprint: an ellipse of area Ωs following the lobe, read by up to 4 probes (docs/environment.md) | less blur across the lobe |
//! | `fis_shared` | `fis_aniso` with one sample set shared by every pixel (no per-pixel rotation); for the samplers independent of wo the set's half vectors are computed once per material and frame (`shaders/pass/fis_set.comp`) | noise-free, structured bias |
//! | `mis` | BRDF and environment importance sampling combined (balance or power heuristic) | unbiased |
//! | `mis_alias` | `mis` with the environment samples drawn from alias tables, O(1) (issue 16; faster per sample, noisier at equal N: docs/roofline.md) | unbiased |
//! | `split` | the map's bright regions as lights (light sampling, MIS against the BRDF), the residual by `fis` ([`crate::env::split`], docs/split.md); plain `fis` on a map without bright regions | the residual's blur only |
//! | `split_table` | `split` with the lights sampled by their table for every pixel, not per pixel (the earlier estimator, kept to compare) | the residual's blur only |
//! | `reference` | progressive `mis` to ≥ 65,536 samples per pixel, Kahan-compensated f32 sums | converged |
//! | `fis_baseline` | `fis` with the kernels before issue 16's speed-ups (`BASELINE_KERNELS = 1`), the same image; kept to time against (docs/roofline.md) | as `fis` |
//! | `mis_guided` | `mis` with each environment sample's CDF bisection narrowed to the bracket the guide tables give (Chen & Asau 1974; `ENV_SAMPLER = 2`): the same image bit for bit; not faster on lavapipe, so not the default (docs/roofline.md) | as `mis` |
//!
//! The FIS bias defaults to 0.5 ([`DEFAULT_LOD_BIAS`]), measured: over both maps, GGX
//! and Ward at αx/αy = 1 … 10, it has the lowest geometric-mean error at N = 40 and
//! 128 (Colbert & Křivánek's 1 blurs; docs/fis.md).
//! Every strategy integrates the whole BRDF, diffuse part included.

use crate::brdf::BrdfKind;
use crate::env::GpuEnvironment;
use crate::gbuffer::GBuffer;
use crate::gpu::GpuEnvParams;
use crate::names::Named;
use crate::pass::tiles::TileBins;
use crate::pass::{Coverage, SceneTables, ShaderSource};
use crate::shader::Variant;
use crate::shader::VariantCache;
use crate::vk::{raw, Binding, BindingKind, Buffer, Context, Image, MemoryLocation};
use crate::{Error, Result};

/// An environment-lighting strategy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, strum::IntoStaticStr, strum::VariantArray)]
#[strum(serialize_all = "snake_case")]
pub enum Strategy {
    /// Split-sum prefiltering (needs [`GpuEnvironment::upload_with_prefiltered`]).
    Prefiltered,
    /// Stratified fixed directions.
    Grid,
    /// BRDF importance sampling, level-0 lookups.
    Mc,
    /// Filtered importance sampling, isotropic footprints.
    Fis,
    /// Filtered importance sampling, anisotropic footprints following the lobe.
    FisAniso,
    /// `FisAniso` with one sample set shared by all pixels.
    FisShared,
    /// BRDF and environment sampling combined by MIS.
    Mis,
    /// `mis` with the environment samples drawn from the alias tables in O(1) rather
    /// than by bisecting the CDFs (docs/roofline.md: faster per sample, but it loses
    /// the Hammersley points' stratification, so noisier at the same N).
    MisAlias,
    /// Bright regions as lights (MIS of light and BRDF samples), the residual by FIS.
    Split,
    /// `split` with the lights sampled by their table, the same for every pixel (the
    /// estimator before the per-pixel product sampler; docs/split.md).
    SplitTable,
    /// The converged reference: progressive MIS, batch sums added in f64 on the host.
    Reference,
    /// `Fis` with the kernels before issue 16's speed-ups (`BASELINE_KERNELS = 1`,
    /// [`BASELINE_CONSTANT_ID`]): the same image, kept to time against (docs/roofline.md).
    FisBaseline,
    /// `Mis` with each CDF bisection narrowed to the bracket the guide tables give
    /// (`ENV_SAMPLER = 2`): the same samples and image; not faster on lavapipe, whose
    /// masked steps still run (docs/roofline.md), so not the default.
    MisGuided,
}

crate::named!(Strategy, "strategy");

impl Strategy {
    /// Every strategy.
    pub const ALL: [Strategy; 13] = [
        Strategy::Prefiltered,
        Strategy::Grid,
        Strategy::Mc,
        Strategy::Fis,
        Strategy::FisAniso,
        Strategy::FisShared,
        Strategy::Mis,
        Strategy::MisAlias,
        Strategy::Split,
        Strategy::SplitTable,
        Strategy::Reference,
        Strategy::FisBaseline,
        Strategy::MisGuided,
    ];

    /// The name used on the command line ([`crate::names`]).
    pub fn name(self) -> &'static str {
        Named::name(self)
    }

    /// Parses a strategy name; the error lists the known ones.
    pub fn from_name(s: &str) -> Result<Strategy> {
        Named::parse(s)
    }

    /// How this strategy divides its samples over a map whose split has
    /// `light_fraction` of its power in the lights, `compact_cells` the per-pixel
    /// sampler's blocks where the lights fit it
    /// ([`crate::env::split::LightCells::is_compact`]); `None` for the strategies that
    /// do not split.
    pub fn split_shape(
        self,
        light_fraction: f64,
        compact_cells: Option<u32>,
    ) -> Option<crate::env::split::SplitShape> {
        let cells = compact_cells.filter(|_| self == Strategy::Split);
        matches!(self, Strategy::Split | Strategy::SplitTable).then_some(
            crate::env::split::SplitShape {
                light_fraction,
                per_pixel: cells.is_some(),
                cells: cells.unwrap_or(0),
            },
        )
    }

    /// [`Strategy::split_shape`] over an uploaded map's split (`None` also for a map
    /// without bright regions): what the pass pushes, and what the bench plans with.
    pub fn split_shape_on(self, env: &GpuEnvironment) -> Option<crate::env::split::SplitShape> {
        let s = env.split.as_ref()?;
        self.split_shape(s.light_fraction, s.compact_cells)
    }

    /// The pass's shader file.
    pub fn shader(self) -> &'static str {
        match self {
            Strategy::Prefiltered => super::prefiltered::SHADER,
            Strategy::Grid => "pass/env_grid.comp",
            Strategy::Mc => "pass/env_mc.comp",
            Strategy::Fis | Strategy::FisAniso | Strategy::FisShared | Strategy::FisBaseline => {
                "pass/env_fis.comp"
            }
            Strategy::Mis | Strategy::MisAlias | Strategy::MisGuided => "pass/env_mis.comp",
            Strategy::Split | Strategy::SplitTable => "pass/env_split.comp",
            Strategy::Reference => "pass/env_reference.comp",
        }
    }

    /// Whether this is one of the filtered-importance-sampling variants (which take a
    /// lod bias).
    pub fn is_fis(self) -> bool {
        matches!(
            self,
            Strategy::Fis | Strategy::FisAniso | Strategy::FisShared | Strategy::FisBaseline
        )
    }

    /// The value of `FIS_VARIANT` ([`FIS_CONSTANT_ID`]) this strategy runs with: bit 0
    /// anisotropic footprint, bit 1 shared sample set, bit 2 ([`FIS_SET`]) the shared
    /// set read from the per-material set pass; 0 for the others.
    pub fn fis_variant(self) -> u32 {
        match self {
            Strategy::FisAniso => 1,
            Strategy::FisShared => 3 | FIS_SET,
            _ => 0,
        }
    }

    /// `variant` with this strategy's `FIS_VARIANT` set (unchanged where it is 0, the
    /// shader's default, so `fis` keeps the committed default SPIR-V) and its
    /// `ENV_SAMPLER` where it is not the shader's default.
    pub fn specialize(self, variant: Variant) -> Variant {
        self.specialize_sampler(specialize_baseline(
            specialize_fis(variant, self.fis_variant()),
            self.baseline(),
        ))
    }

    /// Whether this strategy runs the kernels before issue 16's speed-ups
    /// (`BASELINE_KERNELS = 1`): `fis_baseline`.
    pub fn baseline(self) -> bool {
        self == Strategy::FisBaseline
    }

    /// The `ENV_SAMPLER` value ([`ENV_SAMPLER_CONSTANT_ID`]) this strategy sets, where
    /// it differs from its shader's default (0, the CDF bisection): `mis_alias` 1, the
    /// alias tables; `mis_guided` 2, the bisection within the guide tables' bracket.
    /// `None` for the others.
    pub fn env_sampler(self) -> Option<u32> {
        match self {
            Strategy::MisAlias => Some(1),
            Strategy::MisGuided => Some(2),
            _ => None,
        }
    }

    fn specialize_sampler(self, variant: Variant) -> Variant {
        match self.env_sampler() {
            Some(v) => variant.with(ENV_SAMPLER_CONSTANT_ID, v),
            None => variant,
        }
    }

    /// For `--explain`: which FIS footprint and sample set the pass uses and why;
    /// `None` for the other strategies.
    pub fn fis_explanation(self) -> Option<&'static str> {
        match self {
            Strategy::FisBaseline => Some(
                "FIS_VARIANT = 0 with BASELINE_KERNELS = 1: fis as it ran before issue 16's \
                 speed-ups (24-step long division per Hammersley point), kept to time against",
            ),
            Strategy::Fis => Some(
                "FIS_VARIANT = 0: isotropic footprint (one mip lookup of solid angle 1/(N pdf)), \
                 per-pixel rotated sample set",
            ),
            Strategy::FisAniso => Some(
                "FIS_VARIANT = 1: anisotropic footprint (an ellipse of solid angle 1/(N pdf) \
                 with the lobe's aspect, ≤ 4 probes; isotropic where the material is), \
                 per-pixel rotated sample set",
            ),
            Strategy::FisShared => Some(
                "FIS_VARIANT = 7: anisotropic footprint, one sample set shared by every \
                 pixel (noise-free, structured bias); its N half vectors and their pdf are \
                 computed once per material and frame (pass/fis_set.comp, before the pixels) \
                 for the samplers independent of wo (lambert, blinn_phong, ward, ward_gmd); \
                 the others (ggx_aniso's visible normals, Fresnel-weighted lobe choices, \
                 lobes about the mirror direction, tables) generate the same points per pixel",
            ),
            Strategy::Split => Some(
                "the map's bright regions as lights, sampled per pixel: the light map's \
                 bilinear patches in ≤ 32 blocks, a block drawn in proportion to its power × \
                 the lobe's f cos at its centre (10% defensive share), a point in it in \
                 proportion to the bilinear radiance, stratified; MIS (power heuristic) \
                 against the BRDF lobe; lights needing blocks of more than 4×4 patches or \
                 touching a pole row: their table; the residual by isotropic FIS \
                 (FIS_VARIANT = 0); N split as docs/split.md says",
            ),
            Strategy::SplitTable => Some(
                "the map's bright regions as lights, sampled by their own table (the same \
                 for every pixel) with MIS (power heuristic) against the BRDF lobe; the \
                 residual by isotropic FIS (FIS_VARIANT = 0); N split as docs/split.md says",
            ),
            _ => None,
        }
    }
}

/// `constant_id` of `FIS_VARIANT` (see [`Strategy::fis_variant`]); defined with the
/// other specialization-constant ids in [`crate::shader`].
pub use crate::shader::FIS_CONSTANT_ID;

/// `constant_id` of `ENV_SAMPLER` (see [`Strategy::env_sampler`]).
pub use crate::shader::ENV_SAMPLER_CONSTANT_ID;

/// `FIS_VARIANT` bit: a shared set is read from the buffer `shaders/pass/fis_set.comp`
/// fills once per material and frame. `fis_shared` without it (variant 3, built by
/// [`EnvironmentPass::from_source`] with that constant) regenerates the same points in
/// each pixel: the same image to rounding, kept to measure the saving (docs/fis.md).
pub const FIS_SET: u32 = 4;

/// Entries (N per material) the shared set's buffer holds, 16 bytes each
/// (`FIS_SET_CAPACITY` in `shaders/include/fis_set.glsl`); a frame needing more
/// generates the points per pixel.
pub const FIS_SET_CAPACITY: u32 = 65_536;

/// The set pass's shader (bindings and push constants are `env_fis.comp`'s).
pub const FIS_SET_SHADER: &str = "pass/fis_set.comp";

/// `constant_id` of `BASELINE_KERNELS` (see [`Strategy::baseline`]).
pub use crate::shader::BASELINE_CONSTANT_ID;

/// `variant` with `BASELINE_KERNELS = 1` when `on` (unchanged otherwise: the default).
fn specialize_baseline(variant: Variant, on: bool) -> Variant {
    if on {
        variant.with(BASELINE_CONSTANT_ID, 1)
    } else {
        variant
    }
}

fn specialize_fis(variant: Variant, fis: u32) -> Variant {
    match fis {
        0 => variant,
        v => variant.with(FIS_CONSTANT_ID, v),
    }
}

/// The default FIS lod bias, chosen by the `fis_lod_bias` suite's sweep (docs/fis.md).
pub const DEFAULT_LOD_BIAS: f32 = 0.5;

/// How an environment pass integrates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvSettings {
    /// The strategy.
    pub strategy: Strategy,
    /// Samples (or grid directions) per pixel, ≥ 1.
    pub samples: u32,
    /// FIS lod bias (default [`DEFAULT_LOD_BIAS`]).
    pub lod_bias: f32,
    /// Seed of the per-pixel rotation.
    pub seed: u32,
    /// MIS heuristic (mis, reference).
    pub heuristic: Heuristic,
}

/// How MIS weights its two techniques (Veach 1997, ch. 9).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Heuristic {
    /// w = p_a / (p_a + p_b).
    Balance,
    /// w = p_a² / (p_a² + p_b²): better where one technique is much better.
    Power,
}

impl Heuristic {
    /// The passes' `heuristic` push constant.
    pub fn push_constant(self) -> u32 {
        match self {
            Heuristic::Balance => 0,
            Heuristic::Power => 1,
        }
    }
}

/// Most samples per pixel one dispatch may take. lavapipe (gallivm) ends any shader
/// invocation's loops after 65,535 iterations in total, silently, so a pass must stay
/// well below that (the inner loops of the samplers have constant trip counts and are
/// unrolled; see `env_search` in `shaders/include/env_sampling.glsl`). Longer runs
/// are split into batches, as [`crate::render::Renderer::render_reference`] does.
pub const MAX_SAMPLES: u32 = 16_384;

impl EnvSettings {
    /// Settings for `strategy` with `samples` samples and the defaults otherwise.
    pub fn new(strategy: Strategy, samples: u32) -> EnvSettings {
        EnvSettings {
            strategy,
            samples,
            lod_bias: DEFAULT_LOD_BIAS,
            seed: 0,
            heuristic: Heuristic::Power,
        }
    }

    /// Checks the settings, naming the bad value.
    pub fn validate(&self) -> Result<()> {
        if self.samples == 0 || self.samples > MAX_SAMPLES {
            return Err(Error::InvalidArgument(format!(
                "--samples {} must be between 1 and {MAX_SAMPLES}",
                self.samples
            )));
        }
        if !self.lod_bias.is_finite() {
            return Err(Error::InvalidArgument(format!(
                "--lod-bias {} must be finite",
                self.lod_bias
            )));
        }
        Ok(())
    }
}

/// The shading slots 0–6, then the map, its sampling table and the factored BRDF's
/// table.
/// Slot 11 is a placeholder, 12–13 the per-pixel material images
/// ([`super::with_pixel_slots`], as in every layout below).
const BINDINGS: [BindingKind; 14] = super::with_pixel_slots(super::shading_layout::<11>(&[
    BindingKind::SampledImage,  // 7: environment map, all levels
    BindingKind::Sampler,       // 8: its sampler
    BindingKind::StorageBuffer, // 9: its importance-sampling table (mis, reference)
    BindingKind::StorageBuffer, // 10: factor table (src/brdf/factorized.rs)
]));

/// The FIS strategies (`env_fis.comp`, `fis_set.comp`): [`BINDINGS`], then 11 the
/// shared sample set.
const FIS_BINDINGS: [BindingKind; 14] = super::with_pixel_slots(super::shading_layout::<12>(&[
    BindingKind::SampledImage,
    BindingKind::Sampler,
    BindingKind::StorageBuffer,
    BindingKind::StorageBuffer,
    BindingKind::StorageBuffer,
]));

/// `split`: 7 the residual, 8 the sampler, 9 the lights' table, 10 the factor table
/// (as for every strategy), 11 the light map.
const SPLIT_BINDINGS: [BindingKind; 14] = super::with_pixel_slots(super::shading_layout::<12>(&[
    BindingKind::SampledImage,
    BindingKind::Sampler,
    BindingKind::StorageBuffer,
    BindingKind::StorageBuffer,
    BindingKind::SampledImage,
]));

/// One strategy's pass: its uber pipeline, and the variants specialized to one BRDF
/// that planned frames ask for (compiled on first use, kept in a [`VariantCache`]).
pub struct EnvironmentPass {
    strategy: Strategy,
    pipelines: VariantCache,
    /// The variant [`Coverage::Image`] dispatches use.
    uber: Variant,
    /// Built from given SPIR-V: no other variant can be compiled.
    fixed: bool,
    /// This pass's `FIS_VARIANT` (the strategy's, unless the source's variant sets it).
    fis: u32,
    /// `BASELINE_KERNELS = 1` for every variant (the strategy's, or the source's).
    baseline: bool,
    /// The FIS strategies' slot 11: the shared sample set (`fis_shared` with [`FIS_SET`]:
    /// [`FIS_SET_CAPACITY`] entries; a placeholder otherwise). `None` for the others.
    set: Option<Buffer>,
}

impl EnvironmentPass {
    /// The pass of `strategy`; its variants are compiled by [`EnvironmentPass::prepare`].
    pub fn new(ctx: &Context, strategy: Strategy) -> Result<EnvironmentPass> {
        Self::from_source(ctx, strategy, &ShaderSource::Naga(Variant::default()))
    }

    /// The pass of `strategy` from a given shader source. `Naga(v)`: `v` is the uber
    /// variant, and every variant is compiled when first prepared. `Spirv(words)`
    /// (e.g. a glslang build): those words are the uber pipeline, created now, and the
    /// pass has no other; it dispatches over `Coverage::Image(None)` only.
    pub fn from_source(
        ctx: &Context,
        strategy: Strategy,
        source: &ShaderSource,
    ) -> Result<EnvironmentPass> {
        // A source variant that sets FIS_VARIANT keeps it for every variant of the pass
        // (e.g. `fis_shared` without the set, to compare).
        let fis = match source {
            ShaderSource::Naga(v) => v
                .constants()
                .find(|(id, _)| *id == FIS_CONSTANT_ID)
                .map_or(strategy.fis_variant(), |(_, value)| value),
            ShaderSource::Spirv(_) => strategy.fis_variant(),
        };
        let baseline = strategy.baseline()
            || matches!(source, ShaderSource::Naga(v)
                if v.constants().any(|(id, value)| id == BASELINE_CONSTANT_ID && value != 0));
        let (uber, fixed) = match source {
            ShaderSource::Naga(v) => (
                strategy.specialize_sampler(specialize_baseline(
                    specialize_fis(v.clone(), fis),
                    baseline,
                )),
                false,
            ),
            ShaderSource::Spirv(_) => (Variant::default(), true),
        };
        let set = if strategy.is_fis() {
            let entries = if fis & FIS_SET != 0 {
                u64::from(FIS_SET_CAPACITY)
            } else {
                1
            };
            Some(Buffer::new(
                ctx,
                entries * 16,
                raw::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::GpuOnly,
                "environment.fis_set",
            )?)
        } else {
            None
        };
        let pass = EnvironmentPass {
            strategy,
            pipelines: VariantCache::new(),
            uber,
            fixed,
            fis,
            baseline,
            set,
        };
        let (bindings, push) = pass.layout();
        let created = match source {
            ShaderSource::Naga(_) => Ok(()),
            ShaderSource::Spirv(words) => pass.pipelines.insert_spirv(
                ctx,
                strategy.shader(),
                &pass.uber,
                words,
                bindings,
                push,
            ),
        };
        match created {
            Ok(()) => Ok(pass),
            Err(e) => {
                pass.destroy(ctx);
                Err(e)
            }
        }
    }

    fn layout(&self) -> (&'static [BindingKind], u32) {
        match self.strategy {
            Strategy::Prefiltered => (
                &super::prefiltered::BINDINGS[..],
                super::prefiltered::PUSH_SIZE,
            ),
            Strategy::Split | Strategy::SplitTable => (
                &SPLIT_BINDINGS[..],
                std::mem::size_of::<GpuEnvParams>() as u32,
            ),
            Strategy::Fis | Strategy::FisAniso | Strategy::FisShared | Strategy::FisBaseline => (
                &FIS_BINDINGS[..],
                std::mem::size_of::<GpuEnvParams>() as u32,
            ),
            // Slot 9 is bound for every strategy (slot 10 follows it); only mis and
            // the reference read it.
            _ => (&BINDINGS[..], std::mem::size_of::<GpuEnvParams>() as u32),
        }
    }

    /// The strategy this pass runs.
    pub fn strategy(&self) -> Strategy {
        self.strategy
    }

    /// Whether this pass computes the shared sample set once per material and frame.
    fn uses_set(&self) -> bool {
        !self.fixed && self.fis & FIS_SET != 0 && self.fis & 2 != 0
    }

    /// The variant a dispatch over `coverage` uses ([`Coverage::variant`], with this
    /// pass's own uber variant).
    pub fn variant(&self, coverage: &Coverage<'_>) -> Variant {
        match coverage {
            Coverage::Image(None) => self.uber.clone(),
            c => self.strategy.specialize_sampler(specialize_baseline(
                specialize_fis(c.variant(), self.fis),
                self.baseline,
            )),
        }
    }

    /// Compiles the variant for `kind` (`None`: the uber variant), tiled or not,
    /// unless it is compiled already.
    pub fn prepare(&self, ctx: &Context, kind: Option<BrdfKind>, tiled: bool) -> Result<()> {
        self.prepare_with(ctx, kind, tiled, false)
    }

    /// [`EnvironmentPass::prepare`], for frames with the per-pixel material images
    /// when `per_pixel` ([`super::pixel_variant`]; the shared set's pass has no such
    /// variant: it writes the table's parameters).
    pub fn prepare_with(
        &self,
        ctx: &Context,
        kind: Option<BrdfKind>,
        tiled: bool,
        per_pixel: bool,
    ) -> Result<()> {
        let variant = match kind {
            Some(k) => self.strategy.specialize_sampler(specialize_baseline(
                specialize_fis(super::shading_variant(Some(k), tiled), self.fis),
                self.baseline,
            )),
            None => self.uber.clone(),
        };
        let (bindings, push) = self.layout();
        if self.uses_set() {
            self.pipelines
                .ensure(ctx, FIS_SET_SHADER, &variant, bindings, push)?;
        }
        let variant = super::pixel_variant(variant, per_pixel);
        if self.pipelines.contains(self.strategy.shader(), &variant) {
            return Ok(());
        }
        if self.fixed && kind.is_none() && per_pixel {
            return Err(Error::InvalidArgument(format!(
                "the '{}' pass was built from given SPIR-V and has no per-pixel material variant",
                self.strategy.name()
            )));
        }
        if let (true, Some(k)) = (self.fixed, kind) {
            return Err(Error::InvalidArgument(format!(
                "the '{}' pass was built from given SPIR-V and has no variant for {}; use the uber plan",
                self.strategy.name(),
                k.name()
            )));
        }
        self.pipelines
            .ensure(ctx, self.strategy.shader(), &variant, bindings, push)
    }

    /// Driver time spent creating this pass's pipelines so far.
    pub fn creation_time(&self) -> std::time::Duration {
        self.pipelines.creation_time()
    }

    /// Time naga spent compiling this pass's variants so far.
    pub fn compile_time(&self) -> std::time::Duration {
        self.pipelines.compile_time()
    }

    /// Pipelines this pass has compiled and created so far.
    pub fn compilations(&self) -> usize {
        self.pipelines.compilations()
    }

    /// Records the pass: writes the environment's reflected radiance for the pixels
    /// of `gbuffer` that `coverage` names into `output`. `eye` is
    /// [`crate::gpu::GpuView::eye`]; `tiles` is bound in any case (slot 6).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        ctx: &Context,
        cmd: raw::CommandBuffer,
        gbuffer: &GBuffer,
        tables: &SceneTables,
        tiles: &TileBins,
        material_count: u32,
        eye: [f32; 4],
        env: &GpuEnvironment,
        settings: &EnvSettings,
        output: &Image,
        coverage: Coverage<'_>,
    ) -> Result<()> {
        self.record_batch(
            ctx,
            cmd,
            gbuffer,
            tables,
            tiles,
            material_count,
            eye,
            env,
            settings,
            (0, settings.samples),
            output,
            coverage,
        )
    }

    /// Records samples `[first, first + settings.samples)` of a `total`-sample
    /// sequence (`batch = (first, total)`); the reference pass writes their sum.
    #[allow(clippy::too_many_arguments)]
    pub fn record_batch(
        &self,
        ctx: &Context,
        cmd: raw::CommandBuffer,
        gbuffer: &GBuffer,
        tables: &SceneTables,
        tiles: &TileBins,
        material_count: u32,
        eye: [f32; 4],
        env: &GpuEnvironment,
        settings: &EnvSettings,
        batch: (u32, u32),
        output: &Image,
        coverage: Coverage<'_>,
    ) -> Result<()> {
        settings.validate()?;
        let variant = self.variant(&coverage);
        // Frames whose G-buffer has the per-pixel images run the variant reading them.
        let pixel_variant =
            super::pixel_variant(variant.clone(), gbuffer.pixel_material().is_some());
        let pipeline = self
            .pipelines
            .get(self.strategy.shader(), &pixel_variant)
            .ok_or_else(|| {
                Error::InvalidArgument(format!(
                    "the '{}' pass has no pipeline for {pixel_variant:?} (call prepare first)",
                    self.strategy.name()
                ))
            })?;
        if self.strategy == Strategy::Prefiltered {
            let prefiltered = env.prefiltered.as_ref().ok_or_else(|| {
                Error::InvalidArgument(
                    "the prefiltered strategy needs GpuEnvironment::upload_with_prefiltered".into(),
                )
            })?;
            return super::prefiltered::record_with(
                &pipeline,
                ctx,
                cmd,
                gbuffer,
                tables,
                tiles,
                material_count,
                eye,
                prefiltered,
                output,
                coverage,
            );
        }
        // `split` without lights runs the fis estimator on the map itself.
        let split = env
            .split
            .as_ref()
            .filter(|_| matches!(self.strategy, Strategy::Split | Strategy::SplitTable));
        let (light_samples, split_lights, split_cells) =
            crate::env::split::SplitShape::push_constants(
                self.strategy.split_shape_on(env),
                settings.samples,
            );
        let params = GpuEnvParams {
            eye,
            width: gbuffer.width(),
            height: gbuffer.height(),
            material_count,
            samples: settings.samples,
            lod_bias: settings.lod_bias,
            seed: settings.seed,
            first_sample: batch.0,
            total_samples: batch.1,
            env_width: env.map.size.0,
            env_height: env.map.size.1,
            env_levels: env.map.levels,
            heuristic: settings.heuristic.push_constant(),
            light_samples,
            split_lights,
            split_cells,
            pad1: 0,
        };
        let mut bindings = super::shading_bindings(gbuffer, tables, tiles, output);
        match split {
            Some(s) => bindings.extend([
                Binding::SampledImage(&s.residual.image),
                Binding::Sampler(&env.map.sampler),
                Binding::Buffer(&s.light_sampling),
                Binding::Buffer(&tables.factor),
                Binding::SampledImage(&s.lights.image),
            ]),
            None => {
                bindings.extend([
                    Binding::SampledImage(&env.map.image),
                    Binding::Sampler(&env.map.sampler),
                    Binding::Buffer(&env.sampling),
                    Binding::Buffer(&tables.factor),
                ]);
                if matches!(self.strategy, Strategy::Split | Strategy::SplitTable) {
                    // Bound but not read (no lights).
                    bindings.push(Binding::SampledImage(&env.map.image));
                }
            }
        }
        if let Some(set) = &self.set {
            bindings.push(Binding::Buffer(set));
        }
        super::push_pixel_bindings(&mut bindings, gbuffer, tables);
        let n = self.layout().0.len();
        let fits = settings.samples <= FIS_SET_CAPACITY / material_count.max(1);
        if self.uses_set() && fits {
            // The set of the materials this variant shades, once per frame (each
            // material is of one kind: one variant's dispatch writes it), made visible
            // to the pixels' reads.
            let set_pipeline = self
                .pipelines
                .get(FIS_SET_SHADER, &variant)
                .ok_or_else(|| {
                    Error::InvalidArgument(format!(
                        "the '{}' pass has no set pipeline for {variant:?} (call prepare first)",
                        self.strategy.name()
                    ))
                })?;
            set_pipeline.dispatch(
                ctx,
                cmd,
                &bindings[..n],
                bytemuck::bytes_of(&params),
                [settings.samples.div_ceil(64), material_count.max(1), 1],
            )?;
            ctx.compute_barrier(cmd);
        }
        super::dispatch_shading(
            &pipeline,
            ctx,
            cmd,
            &bindings[..n],
            bytemuck::bytes_of(&params),
            (gbuffer.width(), gbuffer.height()),
            coverage,
        )
    }

    /// Destroys the pipelines, then the set's buffer.
    pub fn destroy(self, ctx: &Context) {
        self.pipelines.destroy(ctx);
        if let Some(set) = self.set {
            set.destroy(ctx);
        }
    }
}
