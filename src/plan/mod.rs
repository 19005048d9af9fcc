//! Frame plans: which passes a frame runs, with which pipeline variants, and why.
//!
//! A [`FramePlan`] is computed from the scene and the environment settings alone,
//! before anything touches the GPU; the [`Renderer`](crate::render::Renderer) then
//! runs exactly the passes it lists, and `burnish render --explain` prints it.
//!
//! The rules:
//! - the analytic G-buffer pass always runs (when the renderer generates its G-buffer);
//! - an environment pass runs only when an environment is given;
//! - a direct pass runs when the scene has lights, **or** when there is no environment
//!   either: then nothing else would write the output image, and the direct pass with
//!   no lights writes black surfaces;
//! - the BRDF kinds of a pass are the kinds of the scene's material table (every
//!   entry, referenced by a primitive or not: a G-buffer supplied to
//!   [`Renderer::shade`](crate::render::Renderer::shade) may use any of them).
//!
//! In [`PlanMode::Planned`] the shading passes run one pipeline per BRDF kind, with
//! `BRDF_ONLY` ([`BRDF_CONSTANT_ID`](crate::shader::BRDF_CONSTANT_ID)) set to that kind. With two kinds or more, each
//! runs over the tiles of its kind only (`TILED = 1`, [`crate::pass::tiles`]): a
//! tile-binning pass first sorts the screen's 8×8 tiles by the kinds they hold and
//! writes the pixels no kind shades (background, unknown material ids); tiles of
//! background only are never dispatched. With one kind, its variant runs over the
//! whole image, without binning. A BRDF no material uses is never compiled. A scene
//! with an empty material table falls back to the uber variants. In [`PlanMode::Uber`] every shading pass is its single uber
//! shader (`BRDF_ONLY = BRDF_ALL`) over the whole image, the baseline.

pub mod cost;

use std::fmt;

use crate::brdf::BrdfKind;
use crate::env::split::SplitShape;
use crate::names::Named;
use crate::pass::environment::EnvSettings;
use crate::scene::Scene;
use crate::shader::{Variant, TANGENT_CONSTANT_ID};

/// The pipeline cache the plan's executor looks variants up in (in the shader layer,
/// which the passes use too).
pub use crate::shader::VariantCache;

/// How the direct pass is built.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, strum::IntoStaticStr, strum::VariantArray,
)]
#[strum(serialize_all = "snake_case")]
pub enum PlanMode {
    /// One uber shader dispatching on each pixel's material kind.
    Uber,
    /// One specialized pipeline per BRDF kind the scene uses (the default).
    #[default]
    Planned,
}

crate::named!(PlanMode, "plan");

impl PlanMode {
    /// The CLI name: `uber` or `planned` ([`crate::names`]).
    pub fn name(self) -> &'static str {
        Named::name(self)
    }

    /// Parses a CLI name; the error lists the known ones.
    pub fn from_name(name: &str) -> crate::Result<PlanMode> {
        Named::parse(name)
    }
}

/// What a planned pass does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PassKind {
    /// Ray-casts the scene's analytic primitives into the G-buffer.
    AnalyticGBuffer,
    /// Sorts the screen tiles by the BRDF kinds they hold ([`crate::pass::tiles`]).
    TileBinning,
    /// Environment lighting with this strategy and sample count.
    Environment(EnvSettings),
    /// Point and directional lights.
    Direct,
}

/// One dispatch of a pass: its shader, the pipeline variant and, for a variant
/// specialized to one BRDF, that BRDF and whether it runs over that kind's tiles.
#[derive(Clone, Debug, PartialEq)]
pub struct Dispatch {
    /// Its shader, relative to `shaders/`.
    pub shader: &'static str,
    /// The pipeline variant (specialization constants): [`shading_variant`] of the
    /// two fields below for a shading pass.
    pub variant: Variant,
    /// `Some(kind)`: a variant specialized to one BRDF; `None`: every BRDF (or no
    /// BRDF at all: the G-buffer and binning passes).
    pub brdf: Option<BrdfKind>,
    /// Dispatched over the tiles of its BRDF's list (indirect) rather than the image.
    pub tiled: bool,
    /// Reads the G-buffer tangent. A direct-pass variant whose materials are all
    /// isotropic does not (`TANGENT_FRAME = 0`); environment passes always do, since
    /// their sample directions are generated in the tangent frame and the planned
    /// frame must stay the uber frame's image.
    pub tangent_frame: bool,
}

/// A pass of the plan.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedPass {
    /// What it does.
    pub kind: PassKind,
    /// Its (first) shader, relative to `shaders/`.
    pub shader: &'static str,
    /// Its dispatches, in recording order.
    pub dispatches: Vec<Dispatch>,
    /// The BRDF kinds it shades (empty for the G-buffer and binning passes), in
    /// [`BrdfKind::ALL`] order.
    pub brdfs: Vec<BrdfKind>,
    /// Why it runs, for people.
    pub reason: String,
    /// For a `split` environment pass, what it runs, where known
    /// ([`FramePlan::with_split`]): the cost model then counts the estimator that runs
    /// and each of its loops by its own trip count.
    pub split: SplitLights,
}

/// What a plan knows of its `split` pass's lights.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum SplitLights {
    /// Not known (a plan made without the map): the cost model counts every estimator.
    #[default]
    Unknown,
    /// The map has no bright regions: the pass runs the fis estimator on the map.
    Absent,
    /// The lights, and how the pass divides its samples.
    Shape(SplitShape),
}

/// The passes a frame runs, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct FramePlan {
    /// How the shading passes are built.
    pub mode: PlanMode,
    /// The passes, in recording order.
    pub passes: Vec<PlannedPass>,
    /// The frame's G-buffer has the per-pixel material images
    /// ([`crate::gbuffer::PixelMaterial`]): every shading dispatch runs with
    /// `PER_PIXEL_MATERIAL = 1` ([`FramePlan::with_pixel_material`]). The built-in
    /// scenes never set it.
    pub pixel_material: bool,
}

pub use crate::pass::shading_variant;

impl PlannedPass {
    /// How many times a pixel runs the pass's loop: the samples of an environment
    /// pass (none for `prefiltered`), the lights of the direct pass; `None` for the
    /// passes without an op model (G-buffer, binning).
    fn loop_count(&self, lights: usize) -> Option<f64> {
        use crate::pass::environment::Strategy;
        match self.kind {
            PassKind::Environment(e) if e.strategy == Strategy::Prefiltered => Some(0.0),
            PassKind::Environment(e) => Some(f64::from(e.samples)),
            PassKind::Direct => Some(lights as f64),
            PassKind::AnalyticGBuffer | PassKind::TileBinning => None,
        }
    }

    /// The push constants the plan knows the pass runs with
    /// ([`crate::shader::ops::RunValues`]): an environment pass's sample count and
    /// heuristic, and how `split` divides its samples (unknown, so not given, for a
    /// `split` pass without [`PlannedPass::split`]). `loop_count`: [`Self::loop_count`].
    fn run_values(&self, loop_count: f64) -> crate::shader::ops::RunValues {
        use crate::pass::environment::Strategy;
        let mut push_constants = Vec::new();
        if let PassKind::Environment(e) = self.kind {
            push_constants.push(("samples", u64::from(e.samples)));
            push_constants.push(("heuristic", u64::from(e.heuristic.push_constant())));
            // (light_samples, split_lights, split_cells), as the pass pushes them.
            let split = match (
                matches!(e.strategy, Strategy::Split | Strategy::SplitTable),
                self.split,
            ) {
                (false, _) | (true, SplitLights::Absent) => Some(None),
                (true, SplitLights::Shape(s)) => Some(Some(s)),
                (true, SplitLights::Unknown) => None,
            }
            .map(|shape| SplitShape::push_constants(shape, e.samples));
            if let Some((l, k, c)) = split {
                push_constants.push(("light_samples", u64::from(l)));
                push_constants.push(("split_lights", u64::from(k)));
                push_constants.push(("split_cells", u64::from(c)));
            }
        }
        crate::shader::ops::RunValues {
            push_constants,
            loop_count: loop_count as u64,
        }
    }

    /// Operations per shaded pixel ([`crate::shader::ops`]: fixed + loop count ×
    /// in-loop counts of each dispatch's variant, averaged over the dispatches, as if
    /// each BRDF kind covered an equal share); `None` for the G-buffer and binning
    /// passes. `lights`: the scene's lights (the direct pass loops over them).
    pub fn pixel_ops(&self, lights: usize) -> crate::Result<Option<crate::shader::ops::OpCounts>> {
        let Some(n) = self.loop_count(lights) else {
            return Ok(None);
        };
        let run = self.run_values(n);
        let mut sum = crate::shader::ops::OpCounts::default();
        for d in &self.dispatches {
            let ops = crate::shader::ops::pass_ops_with(d.shader, &d.variant, &run)?;
            sum = sum.plus_times(1.0, ops.fixed.plus_times(n, ops.in_loops));
        }
        Ok(Some(sum.scaled(1.0 / self.dispatches.len().max(1) as f64)))
    }
}

/// The BRDF kinds of a scene's material table, in [`BrdfKind::ALL`] order.
pub fn brdfs_used(scene: &Scene) -> Vec<BrdfKind> {
    BrdfKind::ALL
        .into_iter()
        .filter(|k| scene.materials.iter().any(|m| m.kind == *k))
        .collect()
}

impl FramePlan {
    /// The planned (specialized) plan of a frame of `scene`, lit by an environment
    /// with `env` if given.
    pub fn new(scene: &Scene, env: Option<&EnvSettings>) -> FramePlan {
        Self::with_mode(scene, env, PlanMode::Planned)
    }

    /// The plan of a frame, with the shading passes built as `mode` says.
    pub fn with_mode(scene: &Scene, env: Option<&EnvSettings>, mode: PlanMode) -> FramePlan {
        let brdfs = brdfs_used(scene);
        // A factored BRDF has no tile bin (src/brdf/factorized.rs): such a scene runs
        // the uber variants.
        let factored = scene
            .materials
            .iter()
            .any(|m| m.kind == BrdfKind::Factorized);
        let planned = mode == PlanMode::Planned && !brdfs.is_empty() && !factored;
        // Binning pays only when tiles differ in kind: with one kind, a specialized
        // variant over the whole image costs what the classification alone would
        // (one material-id load for a background pixel).
        let binned = planned && brdfs.len() > 1;
        let whole = |shader| Dispatch {
            shader,
            variant: Variant::default(),
            brdf: None,
            tiled: false,
            tangent_frame: true,
        };
        let isotropic = |k: BrdfKind| {
            scene
                .materials
                .iter()
                .filter(|m| m.kind == k)
                .all(|m| m.is_isotropic())
        };
        // A shading pass's dispatches: one per kind (over its tiles when binned), or
        // the uber one; `drop_tangent`: isotropic kinds skip the tangent frame.
        let shading = |shader: &'static str, drop_tangent: bool| -> Vec<Dispatch> {
            if planned {
                brdfs
                    .iter()
                    .map(|&k| {
                        let tangent_frame = !(drop_tangent && isotropic(k));
                        let variant = shading_variant(Some(k), binned);
                        Dispatch {
                            shader,
                            variant: if tangent_frame {
                                variant
                            } else {
                                variant.with(TANGENT_CONSTANT_ID, 0)
                            },
                            brdf: Some(k),
                            tiled: binned,
                            tangent_frame,
                        }
                    })
                    .collect()
            } else {
                vec![whole(shader)]
            }
        };
        let mut passes = vec![PlannedPass {
            kind: PassKind::AnalyticGBuffer,
            shader: crate::gbuffer::analytic::SHADER,
            dispatches: vec![whole(crate::gbuffer::analytic::SHADER)],
            brdfs: Vec::new(),
            reason: format!(
                "ray-casts the {} analytic primitive(s) into the G-buffer",
                scene.primitives.len()
            ),
            split: SplitLights::Unknown,
        }];
        if binned {
            use crate::pass::tiles::{CLASSIFY_SHADER, COMPACT_SHADER};
            passes.push(PlannedPass {
                kind: PassKind::TileBinning,
                shader: CLASSIFY_SHADER,
                dispatches: vec![whole(CLASSIFY_SHADER), whole(COMPACT_SHADER)],
                brdfs: Vec::new(),
                reason: format!(
                    "lists the 8×8 tiles of each of the {} BRDF kind(s), so each specialized \
                     pipeline runs on its own tiles and background tiles on none; clears the \
                     output (the background) and writes the error colour for unknown material ids",
                    brdfs.len()
                ),
                split: SplitLights::Unknown,
            });
        }
        if let Some(e) = env {
            passes.push(PlannedPass {
                kind: PassKind::Environment(*e),
                shader: e.strategy.shader(),
                dispatches: shading(e.strategy.shader(), false)
                    .into_iter()
                    .map(|d| Dispatch {
                        variant: e.strategy.specialize(d.variant),
                        ..d
                    })
                    .collect(),
                brdfs: brdfs.clone(),
                reason: format!(
                    "an environment is given: '{}' strategy, {} sample(s) per pixel{}",
                    e.strategy.name(),
                    e.samples,
                    e.strategy
                        .fis_explanation()
                        .map(|x| format!("; lod bias {}; {x}", e.lod_bias))
                        .unwrap_or_default()
                ),
                split: SplitLights::Unknown,
            });
        }
        let direct_reason = if !scene.lights.is_empty() {
            Some(format!("the scene has {} light(s)", scene.lights.len()))
        } else if env.is_none() {
            Some("no lights and no environment: nothing else would write the output".into())
        } else {
            None
        };
        if let Some(reason) = direct_reason {
            passes.push(PlannedPass {
                kind: PassKind::Direct,
                shader: crate::pass::direct::SHADER,
                dispatches: shading(crate::pass::direct::SHADER, true),
                brdfs: brdfs.clone(),
                reason,
                split: SplitLights::Unknown,
            });
        }
        FramePlan {
            mode,
            passes,
            pixel_material: false,
        }
    }

    /// This plan for a G-buffer with the per-pixel material images when `on` (else
    /// unchanged: plans start without them): every environment and direct dispatch
    /// gets `PER_PIXEL_MATERIAL = 1` ([`crate::pass::pixel_variant`]).
    pub fn with_pixel_material(mut self, on: bool) -> FramePlan {
        if on && !self.pixel_material {
            self.pixel_material = true;
            for p in self
                .passes
                .iter_mut()
                .filter(|p| matches!(p.kind, PassKind::Environment(_) | PassKind::Direct))
            {
                for d in &mut p.dispatches {
                    d.variant = crate::pass::pixel_variant(d.variant.clone(), true);
                }
            }
        }
        self
    }

    /// This plan with its `split` environment pass dividing its samples as `shape`
    /// says (from [`resolve_split`] or the uploaded map's
    /// [`crate::env::gpu::GpuSplit`]), or, with `None`, over a map without bright
    /// regions (it runs the fis estimator); other plans unchanged.
    pub fn with_split(mut self, shape: Option<SplitShape>) -> FramePlan {
        use crate::pass::environment::Strategy;
        for p in &mut self.passes {
            if let PassKind::Environment(e) = p.kind {
                if matches!(e.strategy, Strategy::Split | Strategy::SplitTable) {
                    p.split = shape.map_or(SplitLights::Absent, SplitLights::Shape);
                }
            }
        }
        self
    }

    /// Appends `note` to the environment pass's reason (e.g. [`resolve_split`]'s).
    pub fn note_environment(&mut self, note: &str) {
        if let Some(p) = self
            .passes
            .iter_mut()
            .find(|p| matches!(p.kind, PassKind::Environment(_)))
        {
            p.reason.push_str("; ");
            p.reason.push_str(note);
        }
    }

    /// Whether the plan bins tiles (and its shading passes run per BRDF kind).
    pub fn binned(&self) -> bool {
        self.passes.iter().any(|p| p.kind == PassKind::TileBinning)
    }

    /// The environment pass, if the plan has one.
    pub fn environment(&self) -> Option<&PlannedPass> {
        self.passes
            .iter()
            .find(|p| matches!(p.kind, PassKind::Environment(_)))
    }

    /// The direct pass, if the plan has one.
    pub fn direct(&self) -> Option<&PlannedPass> {
        self.passes.iter().find(|p| p.kind == PassKind::Direct)
    }

    /// Predicted GPU time of each pass, ms, in order ([`cost`]); `None` for the passes
    /// without an op model. `pixels`: the pixels the shading passes shade (the image's
    /// pixels, an upper bound, when the coverage is not known); `lights`: the scene's.
    pub fn predict_ms(
        &self,
        ceilings: &cost::Ceilings,
        pixels: u64,
        lights: usize,
    ) -> crate::Result<Vec<Option<f64>>> {
        self.passes
            .iter()
            .map(|p| {
                Ok(p.pixel_ops(lights)?
                    .map(|ops| ceilings.pixel_ns(&ops) * pixels as f64 * 1e-6))
            })
            .collect()
    }

    /// Every (shader, variant) pipeline the plan needs, in recording order, without repeats.
    pub fn pipelines(&self) -> Vec<(&'static str, Variant)> {
        let mut out: Vec<(&'static str, Variant)> = Vec::new();
        for p in &self.passes {
            for d in &p.dispatches {
                if !out.iter().any(|(s, v)| *s == d.shader && *v == d.variant) {
                    out.push((d.shader, d.variant.clone()));
                }
            }
        }
        out
    }
}

/// The frame plan's rule for `split` (docs/split.md): it runs only where `map` has
/// bright regions ([`crate::env::EnvSplit::build`]); otherwise the settings become
/// plain `fis` (same N, lod bias, seed). Returns the settings to plan with and, for
/// `split` requested, a note for `--explain` saying what was found or why `fis` runs,
/// and how the pass divides its samples ([`FramePlan::with_split`]).
pub fn resolve_split(
    settings: EnvSettings,
    map: &crate::env::EnvMap,
) -> crate::Result<(EnvSettings, Option<String>, Option<SplitShape>)> {
    use crate::pass::environment::Strategy;
    if !matches!(settings.strategy, Strategy::Split | Strategy::SplitTable) {
        return Ok((settings, None, None));
    }
    let split = crate::env::EnvSplit::build(map)?;
    let what = crate::env::split::describe(map, split.as_ref());
    Ok(match split {
        Some(s) => {
            let cells = crate::env::split::LightCells::build(&s.light_map);
            let shape = settings
                .strategy
                .split_shape(s.light_fraction, cells.compact_cells());
            let per_pixel = shape.is_some_and(|s| s.per_pixel);
            let (b, l) = shape.map_or((settings.samples, 0), |s| s.sample_counts(settings.samples));
            let how = if per_pixel {
                format!(
                    "light samples drawn per pixel in proportion to the lobe at {} block(s) of {}² bilinear patches × their power",
                    cells.cells.len(),
                    cells.block
                )
            } else if settings.strategy == Strategy::Split {
                "light samples from the lights' table (the lights spread over more than 32 blocks of 4² patches, or touch a pole row)".into()
            } else {
                "light samples from the lights' table".into()
            };
            (
                settings,
                Some(format!(
                    "{}: {what}; per pixel {b} BRDF sample(s) (FIS on the residual, MIS on the lights) + {l} light sample(s); {how}",
                    settings.strategy.name()
                )),
                shape,
            )
        }
        None => (
            EnvSettings {
                strategy: Strategy::Fis,
                ..settings
            },
            Some(format!(
                "'{}' asked for, plain 'fis' runs: {what}",
                settings.strategy.name()
            )),
            None,
        ),
    })
}

fn variant_text(p: &PlannedPass, d: &Dispatch) -> String {
    match (d.brdf, p.kind) {
        (Some(k), _) => format!(
            "BRDF_ONLY = {} ({}){}{}",
            k as u32,
            k.name(),
            if d.tangent_frame {
                ""
            } else {
                ", TANGENT_FRAME = 0 (isotropic: no tangent)"
            },
            if d.tiled {
                ", TILED = 1: over its tiles"
            } else {
                ": the material table's one kind, whole image"
            }
        ),
        (None, PassKind::AnalyticGBuffer | PassKind::TileBinning) => {
            format!("{}, default variant", d.shader)
        }
        (None, _) => "default variant (BRDF_ONLY = BRDF_ALL: uber), whole image".into(),
    }
}

impl fmt::Display for FramePlan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "frame plan ({}): {} pass(es)",
            self.mode.name(),
            self.passes.len()
        )?;
        writeln!(
            f,
            "material parameters: {}",
            if self.pixel_material {
                "per-pixel material parameters (PER_PIXEL_MATERIAL = 1): the G-buffer's \
                 pixel_base and pixel_mra images, where a pixel's material is glTF \
                 metallic-roughness"
            } else {
                "per-material parameters (the material table)"
            }
        )?;
        for (i, p) in self.passes.iter().enumerate() {
            let name = match p.kind {
                PassKind::AnalyticGBuffer => "analytic G-buffer".to_string(),
                PassKind::TileBinning => "tile binning".to_string(),
                PassKind::Environment(e) => format!("environment ({})", e.strategy.name()),
                PassKind::Direct => "direct lights".to_string(),
            };
            writeln!(f, "{}. {name} [{}]", i + 1, p.shader)?;
            writeln!(f, "   why: {}", p.reason)?;
            if !p.brdfs.is_empty() {
                let names: Vec<&str> = p.brdfs.iter().map(|k| k.name()).collect();
                writeln!(f, "   BRDFs: {}", names.join(", "))?;
            }
            for d in &p.dispatches {
                writeln!(f, "   dispatch: {}", variant_text(p, d))?;
            }
        }
        Ok(())
    }
}
