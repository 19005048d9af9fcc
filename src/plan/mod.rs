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
//!   no lights writes black surfaces (and the background, error and invalid pixels);
//! - the BRDF kinds of a pass are the kinds of the scene's material table (every
//!   entry, referenced by a primitive or not: a G-buffer supplied to
//!   [`Renderer::shade`](crate::render::Renderer::shade) may use any of them).
//!
//! In [`PlanMode::Planned`] the direct pass runs one pipeline per BRDF kind, with
//! `BRDF_ONLY` ([`BRDF_CONSTANT_ID`]) set to that kind; each dispatch writes only the
//! pixels whose material has its kind, and the first one also writes the pixels
//! nobody shades (background, invalid pixels, unknown material ids: see
//! [`crate::gbuffer`]). A BRDF no material uses is never compiled. A scene with an
//! empty material table falls back to the uber variant, which writes those pixels.
//! In [`PlanMode::Uber`] the direct pass is the single uber shader
//! (`BRDF_ONLY = BRDF_ALL`), the baseline. The environment pass always runs its uber
//! variant (its shaders dispatch on the material kind).

pub mod cache;

use std::fmt;

use crate::brdf::BrdfKind;
use crate::pass::environment::EnvSettings;
use crate::scene::Scene;
use crate::shader::{Variant, BRDF_CONSTANT_ID};

pub use cache::VariantCache;

/// How the direct pass is built.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PlanMode {
    /// One uber shader dispatching on each pixel's material kind.
    Uber,
    /// One specialized pipeline per BRDF kind the scene uses (the default).
    #[default]
    Planned,
}

impl PlanMode {
    /// The CLI name: `uber` or `planned`.
    pub fn name(self) -> &'static str {
        match self {
            PlanMode::Uber => "uber",
            PlanMode::Planned => "planned",
        }
    }

    /// Parses a CLI name.
    pub fn from_name(name: &str) -> crate::Result<PlanMode> {
        match name {
            "uber" => Ok(PlanMode::Uber),
            "planned" => Ok(PlanMode::Planned),
            other => Err(crate::Error::InvalidArgument(format!(
                "unknown plan '{other}': expected uber or planned"
            ))),
        }
    }
}

/// What a planned pass does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PassKind {
    /// Ray-casts the scene's analytic primitives into the G-buffer.
    AnalyticGBuffer,
    /// Environment lighting with this strategy and sample count.
    Environment(EnvSettings),
    /// Point and directional lights.
    Direct,
}

/// One dispatch of a pass: the pipeline variant and, for a specialized direct pass,
/// the BRDF whose pixels it writes.
#[derive(Clone, Debug, PartialEq)]
pub struct Dispatch {
    /// The pipeline variant (specialization constants).
    pub variant: Variant,
    /// `Some(kind)`: a variant specialized to one BRDF; `None`: every BRDF.
    pub brdf: Option<BrdfKind>,
    /// Whether this dispatch writes the pixels nobody shades (background, invalid,
    /// unknown material id). Exactly one dispatch of the direct pass does.
    pub writes_unshaded: bool,
}

/// A pass of the plan.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedPass {
    /// What it does.
    pub kind: PassKind,
    /// Its shader, relative to `shaders/`.
    pub shader: &'static str,
    /// Its dispatches, in recording order.
    pub dispatches: Vec<Dispatch>,
    /// The BRDF kinds it shades (empty for the G-buffer pass), in [`BrdfKind::ALL`] order.
    pub brdfs: Vec<BrdfKind>,
    /// Why it runs, for people.
    pub reason: String,
}

/// The passes a frame runs, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct FramePlan {
    /// How the direct pass is built.
    pub mode: PlanMode,
    /// The passes, in recording order.
    pub passes: Vec<PlannedPass>,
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

    /// The plan of a frame, with the direct pass built as `mode` says.
    pub fn with_mode(scene: &Scene, env: Option<&EnvSettings>, mode: PlanMode) -> FramePlan {
        let brdfs = brdfs_used(scene);
        let uber = || Dispatch {
            variant: Variant::default(),
            brdf: None,
            writes_unshaded: true,
        };
        let mut passes = vec![PlannedPass {
            kind: PassKind::AnalyticGBuffer,
            shader: crate::gbuffer::analytic::SHADER,
            dispatches: vec![uber()],
            brdfs: Vec::new(),
            reason: format!(
                "ray-casts the {} analytic primitive(s) into the G-buffer",
                scene.primitives.len()
            ),
        }];
        if let Some(e) = env {
            passes.push(PlannedPass {
                kind: PassKind::Environment(*e),
                shader: e.strategy.shader(),
                dispatches: vec![uber()],
                brdfs: brdfs.clone(),
                reason: format!(
                    "an environment is given: '{}' strategy, {} sample(s) per pixel",
                    e.strategy.name(),
                    e.samples
                ),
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
            let dispatches = if mode == PlanMode::Uber || brdfs.is_empty() {
                vec![uber()]
            } else {
                brdfs
                    .iter()
                    .enumerate()
                    .map(|(i, &k)| Dispatch {
                        variant: Variant::default().with(BRDF_CONSTANT_ID, k as u32),
                        brdf: Some(k),
                        writes_unshaded: i == 0,
                    })
                    .collect()
            };
            passes.push(PlannedPass {
                kind: PassKind::Direct,
                shader: crate::pass::direct::SHADER,
                dispatches,
                brdfs: brdfs.clone(),
                reason,
            });
        }
        FramePlan { mode, passes }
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

    /// Every (shader, variant) pipeline the plan needs, in recording order, without repeats.
    pub fn pipelines(&self) -> Vec<(&'static str, Variant)> {
        let mut out: Vec<(&'static str, Variant)> = Vec::new();
        for p in &self.passes {
            for d in &p.dispatches {
                if !out.iter().any(|(s, v)| *s == p.shader && *v == d.variant) {
                    out.push((p.shader, d.variant.clone()));
                }
            }
        }
        out
    }
}

fn variant_text(p: &PlannedPass, d: &Dispatch) -> String {
    match (d.brdf, p.kind) {
        (Some(k), _) => format!("BRDF_ONLY = {} ({})", k as u32, k.name()),
        (None, PassKind::AnalyticGBuffer) => "default variant".into(),
        (None, _) => "default variant (BRDF_ONLY = BRDF_ALL: uber)".into(),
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
        for (i, p) in self.passes.iter().enumerate() {
            let name = match p.kind {
                PassKind::AnalyticGBuffer => "analytic G-buffer".to_string(),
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
                let extra = if p.kind == PassKind::Direct && d.brdf.is_some() {
                    if d.writes_unshaded {
                        ": its pixels, plus background and error pixels"
                    } else {
                        ": its pixels only"
                    }
                } else {
                    ""
                };
                writeln!(f, "   dispatch: {}{extra}", variant_text(p, d))?;
            }
        }
        Ok(())
    }
}
