//! Benchmark suites: the matrix of cases `burnish bench` runs, read from TOML.
//!
//! A suite is a list of `[[matrix]]` tables; each matrix is the cross product of its
//! lists (scene × BRDF × lighting × strategy × N × lod bias). The format is documented
//! in `docs/bench.md`; the built-in suites `quick` and `full` are TOML files too
//! (`src/bench/suites/`). Every error names the file and the line of the bad value.

use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::brdf::{BrdfKind, Material, ParamName};
use crate::pass::environment::{Strategy, MAX_SAMPLES};
use crate::{Error, Result};

/// The built-in `quick` suite: well under a minute on 2 cores with lavapipe.
pub const QUICK: &str = include_str!("suites/quick.toml");
/// The built-in `full` suite, behind `docs/results.md`: about 33 minutes on 2 loaded
/// cores (docs/bench.md).
pub const FULL: &str = include_str!("suites/full.toml");

/// The built-in `env` suite (`burnish bench env`): the environment strategies × N on
/// the sphere under the two maps, GGX and Ward.
pub const ENV: &str = include_str!("suites/env.toml");

/// The built-in `roofline` suite: every strategy at N = 40 and the direct pass at
/// 1024×1024, for the cost model and the ceilings (docs/roofline.md).
pub const ROOFLINE: &str = include_str!("suites/roofline.toml");

/// Scenes a suite may use (the single-object built-ins).
pub const SUITE_SCENES: [&str; 3] = ["sphere", "plane", "disc"];

/// The environment strategies a suite may time (the reference is what they are compared to).
pub const SUITE_STRATEGIES: [Strategy; 12] = [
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
    Strategy::FisBaseline,
    Strategy::MisGuided,
];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSuite {
    name: Option<String>,
    description: Option<String>,
    size: Option<Spanned<i64>>,
    reference_samples: Option<Spanned<i64>>,
    runs: Option<Spanned<i64>>,
    threshold: Option<Spanned<f64>>,
    focus_samples: Option<Spanned<i64>>,
    ceilings_per_case: Option<bool>,
    #[serde(default)]
    matrix: Vec<Spanned<RawMatrix>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMatrix {
    name: Spanned<String>,
    scenes: Option<Vec<Spanned<String>>>,
    brdfs: Vec<Spanned<toml::Table>>,
    lighting: Vec<Spanned<RawLighting>>,
    strategies: Option<Vec<Spanned<String>>>,
    samples: Option<Vec<Spanned<i64>>>,
    lod_bias: Option<Vec<Spanned<f64>>>,
    size: Option<Spanned<i64>>,
    reference_samples: Option<Spanned<i64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLighting {
    name: Option<String>,
    file: Option<Spanned<String>>,
    synthetic: Option<Spanned<String>>,
    point_lights: Option<bool>,
    #[serde(default)]
    optional: bool,
}

/// Where a lighting's radiance comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum LightingSource {
    /// An equirectangular .hdr/.exr map.
    File(PathBuf),
    /// [`crate::env::EnvMap::sun`]: a 128×64 sky of (0.02, 0.03, 0.05) with a one-texel
    /// sun of 6.8e4 (the peak of chinese_garden_1k.hdr) towards (0.3, 0.8, 0.5).
    Sun,
    /// [`crate::env::EnvMap::synthetic_sun_sky`]: 256×128, a 2° sun of 1e4 over a sky
    /// with coloured patches (the `split` strategy's map, issue 15).
    SunSky,
    /// A constant map of radiance 1 (64×32).
    Constant,
    /// The scene's three point lights, no environment.
    PointLights,
}

/// A lighting of the suite.
#[derive(Clone, Debug, PartialEq)]
pub struct Lighting {
    /// Its name in the results.
    pub name: String,
    /// Its radiance.
    pub source: LightingSource,
}

impl Lighting {
    /// Short description of the source, for the report.
    pub fn describe(&self) -> String {
        match &self.source {
            LightingSource::File(p) => p.file_name().map_or_else(
                || p.display().to_string(),
                |f| f.to_string_lossy().into_owned(),
            ),
            LightingSource::Sun => "synthetic sun (EnvMap::sun)".into(),
            LightingSource::SunSky => {
                "synthetic 2° sun over patches (EnvMap::synthetic_sun_sky)".into()
            }
            LightingSource::Constant => "constant radiance 1".into(),
            LightingSource::PointLights => "three point lights".into(),
        }
    }
}

/// One case to run.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseSpec {
    /// The matrix it came from.
    pub matrix: String,
    /// Built-in scene name.
    pub scene: String,
    /// Image size (square).
    pub size: u32,
    /// The material.
    pub material: Material,
    /// The BRDF as written in the suite, e.g. `ggx_aniso alpha_x=0.05 alpha_y=0.3`.
    pub brdf_label: String,
    /// Index into [`Suite::lightings`].
    pub lighting: usize,
    /// The environment strategy; `None` for point lights.
    pub strategy: Option<Strategy>,
    /// Samples per pixel (0 for `prefiltered` and point lights, which take none).
    pub samples: u32,
    /// FIS lod bias (`fis` only).
    pub lod_bias: Option<f32>,
    /// Samples per pixel of the reference (environment lightings).
    pub reference_samples: u32,
    /// Point lights only: the direct pass's kernels from before issue 16
    /// (`BASELINE_KERNELS = 1`, strategy `lights_baseline`), the same image.
    pub direct_baseline: bool,
}

impl CaseSpec {
    /// The strategy's name, `lights` (or `lights_baseline`) for point lights.
    pub fn strategy_name(&self) -> &'static str {
        super::harness::case_strategy_name(self.strategy, self.direct_baseline)
    }
}

/// A parsed, checked suite.
#[derive(Clone, Debug)]
pub struct Suite {
    /// Its name.
    pub name: String,
    /// What it is for.
    pub description: String,
    /// Where it came from: `builtin:NAME` or the file's path.
    pub source: String,
    /// Timed dispatches per case, after one warm-up (≥ 5).
    pub runs: usize,
    /// Relative-error threshold of the `frac_above` figure.
    pub threshold: f64,
    /// The N at which the findings compare strategies and the image grids show them
    /// (each group's nearest measured N), default [`default_focus_samples`].
    pub focus_samples: u32,
    /// Whether each case measures the ceilings again, just before and just after its
    /// timed frames, and predicts its time from their mean (the run-start ceilings
    /// otherwise): on a shared machine the load moves between the start of a run and
    /// a case minutes later (docs/roofline.md).
    pub ceilings_per_case: bool,
    /// The lightings the cases refer to.
    pub lightings: Vec<Lighting>,
    /// Every case, in run order.
    pub cases: Vec<CaseSpec>,
    /// Lightings left out because an optional file is missing (one line each).
    pub skipped: Vec<String>,
}

/// The N the findings and grids compare at unless a suite says otherwise.
pub fn default_focus_samples() -> u32 {
    40
}

/// `$BURNISH_DATA`, default `../shared/data` relative to the crate's manifest.
pub fn data_dir() -> PathBuf {
    std::env::var_os("BURNISH_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data"))
}

impl Suite {
    /// One line naming a case, as the progress bar, errors and `--filter` see it:
    /// `MATRIX: SCENE BRDF-LABEL / LIGHTING / STRATEGY [N=n] [bias=b]`.
    pub fn describe(&self, c: &CaseSpec) -> String {
        case_label(
            &c.matrix,
            &c.scene,
            &c.brdf_label,
            &self.lightings[c.lighting].name,
            c.strategy_name(),
            c.samples,
            c.lod_bias,
        )
    }

    /// Keeps the cases whose [`Suite::describe`] line matches `pattern`: a substring,
    /// in which `*` matches any run of characters. No match is an error.
    pub fn filter(&mut self, pattern: &str) -> Result<()> {
        let keep: Vec<bool> = self
            .cases
            .iter()
            .map(|c| matches(pattern, &self.describe(c)))
            .collect();
        let mut keep = keep.into_iter();
        self.cases.retain(|_| keep.next().unwrap_or(false));
        if self.cases.is_empty() {
            return Err(Error::InvalidArgument(format!(
                "--filter '{pattern}' matches no case of suite {} (cases read like \"strategies: sphere ggx_aniso alpha_x=0.05 alpha_y=0.3 / sun / fis N=40 bias=1\")",
                self.name
            )));
        }
        Ok(())
    }

    /// A built-in suite (`quick`, `full`) or a TOML file.
    pub fn load(name_or_path: &str) -> Result<Suite> {
        match name_or_path {
            "quick" => Self::parse(QUICK, "builtin:quick", None),
            "full" => Self::parse(FULL, "builtin:full", None),
            "env" => Self::parse(ENV, "builtin:env", None),
            "roofline" => Self::parse(ROOFLINE, "builtin:roofline", None),
            path => {
                let path = Path::new(path);
                let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
                    path: path.to_path_buf(),
                    source,
                })?;
                Self::parse(&text, &path.display().to_string(), path.parent())
            }
        }
    }

    /// Parses suite text; `source` names it in errors, relative map files are looked up
    /// in `dir` first, then in [`data_dir`].
    pub fn parse(text: &str, source: &str, dir: Option<&Path>) -> Result<Suite> {
        let p = Parser { text, source };
        let raw: RawSuite = toml::from_str(text).map_err(|e| {
            let line = e.span().map_or(1, |s| p.line(s.start));
            Error::Suite {
                path: source.into(),
                line,
                message: e.message().trim().to_string(),
            }
        })?;
        let default_size = p.positive(raw.size.as_ref(), 128, "size", 16384)?;
        let default_ref = match &raw.reference_samples {
            Some(r) => p.reference_samples(r)?,
            None => 65_536,
        };
        let runs = p.positive(raw.runs.as_ref(), 5, "runs", 1000)? as usize;
        if runs < 5 {
            let line = raw.runs.as_ref().map_or(1, |r| p.line(r.span().start));
            return Err(p.err(
                line,
                format!("runs = {runs}: at least 5 timed runs per case"),
            ));
        }
        let threshold = match &raw.threshold {
            Some(t) if !(t.get_ref().is_finite() && *t.get_ref() > 0.0) => {
                return Err(p.err(
                    p.line(t.span().start),
                    format!("threshold = {} must be a positive number", t.get_ref()),
                ))
            }
            Some(t) => *t.get_ref(),
            None => 0.05,
        };
        if raw.matrix.is_empty() {
            return Err(p.err(1, "the suite has no [[matrix]] table".into()));
        }
        let mut suite = Suite {
            name: raw.name.unwrap_or_else(|| source.to_string()),
            description: raw.description.unwrap_or_default(),
            source: source.to_string(),
            runs,
            threshold,
            focus_samples: p.positive(
                raw.focus_samples.as_ref(),
                default_focus_samples(),
                "focus_samples",
                MAX_SAMPLES,
            )?,
            ceilings_per_case: raw.ceilings_per_case.unwrap_or(false),
            lightings: Vec::new(),
            cases: Vec::new(),
            skipped: Vec::new(),
        };
        for m in &raw.matrix {
            p.matrix(m, &mut suite, dir, default_size, default_ref)?;
        }
        if suite.cases.is_empty() {
            return Err(p.err(
                1,
                format!(
                    "no case left to run ({})",
                    if suite.skipped.is_empty() {
                        "empty lists".to_string()
                    } else {
                        suite.skipped.join("; ")
                    }
                ),
            ));
        }
        Ok(suite)
    }
}

/// The one line naming a case (see [`Suite::describe`]); also how `--compare` matches
/// the cases of two runs.
pub fn case_label(
    matrix: &str,
    scene: &str,
    brdf_label: &str,
    lighting: &str,
    strategy: &str,
    samples: u32,
    lod_bias: Option<f32>,
) -> String {
    let mut s = format!("{matrix}: {scene} {brdf_label} / {lighting} / {strategy}");
    if samples > 0 {
        s.push_str(&format!(" N={samples}"));
    }
    if let Some(b) = lod_bias {
        s.push_str(&format!(" bias={b}"));
    }
    s
}

/// Whether `text` contains `pattern`, where `*` in the pattern matches any run of
/// characters.
fn matches(pattern: &str, text: &str) -> bool {
    let mut rest = text;
    for part in pattern.split('*').filter(|p| !p.is_empty()) {
        match rest.find(part) {
            Some(i) => rest = &rest[i + part.len()..],
            None => return false,
        }
    }
    true
}

struct Parser<'a> {
    text: &'a str,
    source: &'a str,
}

impl Parser<'_> {
    fn line(&self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        self.text.as_bytes()[..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    fn line_of(&self, span: Range<usize>) -> usize {
        self.line(span.start)
    }

    fn err(&self, line: usize, message: String) -> Error {
        Error::Suite {
            path: self.source.into(),
            line,
            message,
        }
    }

    fn positive(
        &self,
        v: Option<&Spanned<i64>>,
        default: u32,
        what: &str,
        max: u32,
    ) -> Result<u32> {
        match v {
            None => Ok(default),
            Some(v) => {
                let n = *v.get_ref();
                if n < 1 || n > i64::from(max) {
                    Err(self.err(
                        self.line_of(v.span()),
                        format!("{what} = {n} must be between 1 and {max}"),
                    ))
                } else {
                    Ok(n as u32)
                }
            }
        }
    }

    fn reference_samples(&self, v: &Spanned<i64>) -> Result<u32> {
        let n = self.positive(Some(v), 0, "reference_samples", 1 << 24)?;
        // The reference runs in batches of ≤ 4096 samples (lavapipe's loop limit).
        if n > 4096 && n % 4096 != 0 {
            return Err(self.err(
                self.line_of(v.span()),
                format!("reference_samples = {n}: above 4096 it must be a multiple of 4096"),
            ));
        }
        Ok(n)
    }

    fn matrix(
        &self,
        m: &Spanned<RawMatrix>,
        suite: &mut Suite,
        dir: Option<&Path>,
        default_size: u32,
        default_ref: u32,
    ) -> Result<()> {
        let mline = self.line_of(m.span());
        let m = m.get_ref();
        let name = m.name.get_ref().clone();
        let size = self.positive(m.size.as_ref(), default_size, "size", 16384)?;
        let reference_samples = match &m.reference_samples {
            Some(r) => self.reference_samples(r)?,
            None => default_ref,
        };
        let scenes: Vec<String> = match &m.scenes {
            None => vec!["sphere".into()],
            Some(list) => list
                .iter()
                .map(|s| {
                    if SUITE_SCENES.contains(&s.get_ref().as_str()) {
                        Ok(s.get_ref().clone())
                    } else {
                        Err(self.err(
                            self.line_of(s.span()),
                            format!(
                                "unknown scene '{}'; suites use {}",
                                s.get_ref(),
                                SUITE_SCENES.join(", ")
                            ),
                        ))
                    }
                })
                .collect::<Result<_>>()?,
        };
        let brdfs: Vec<(Material, String)> = m
            .brdfs
            .iter()
            .map(|b| self.brdf(b))
            .collect::<Result<_>>()?;
        let strategies: Vec<Strategy> = match &m.strategies {
            // The default stays the five base strategies (the FIS variants are asked for).
            None => SUITE_STRATEGIES[..5].to_vec(),
            Some(list) => list
                .iter()
                .filter(|s| s.get_ref() != super::harness::LIGHTS_BASELINE)
                .map(|s| {
                    let line = self.line_of(s.span());
                    let st = Strategy::from_name(s.get_ref())
                        .map_err(|e| self.err(line, e.to_string()))?;
                    if st == Strategy::Reference {
                        return Err(self.err(
                            line,
                            "'reference' is what every case is compared to, not a case".into(),
                        ));
                    }
                    Ok(st)
                })
                .collect::<Result<_>>()?,
        };
        let samples: Vec<u32> = match &m.samples {
            None => vec![40],
            Some(list) => list
                .iter()
                .map(|n| {
                    let v = *n.get_ref();
                    if v < 1 || v > i64::from(MAX_SAMPLES) {
                        Err(self.err(
                            self.line_of(n.span()),
                            format!("sample count {v} must be between 1 and {MAX_SAMPLES}"),
                        ))
                    } else {
                        Ok(v as u32)
                    }
                })
                .collect::<Result<_>>()?,
        };
        let biases: Vec<f32> = match &m.lod_bias {
            None => vec![crate::pass::environment::DEFAULT_LOD_BIAS],
            Some(list) => list
                .iter()
                .map(|b| {
                    let v = *b.get_ref();
                    if v.is_finite() && v.abs() <= 16.0 {
                        Ok(v as f32)
                    } else {
                        Err(self.err(
                            self.line_of(b.span()),
                            format!("lod_bias {v} must be a number in [-16, 16]"),
                        ))
                    }
                })
                .collect::<Result<_>>()?,
        };
        if brdfs.is_empty() || m.lighting.is_empty() || samples.is_empty() || biases.is_empty() {
            return Err(self.err(
                mline,
                format!("matrix '{name}': brdfs, lighting, samples and lod_bias must not be empty"),
            ));
        }
        // `lights_baseline` is no environment strategy: it adds, to each point-light
        // lighting, the direct pass with its kernels before issue 16.
        let lights_baseline = m
            .strategies
            .iter()
            .flatten()
            .any(|s| s.get_ref() == super::harness::LIGHTS_BASELINE);
        let mut lightings = Vec::new();
        for l in &m.lighting {
            if let Some(i) = self.lighting(l, suite, dir)? {
                lightings.push(i);
            }
        }
        for &li in &lightings {
            let point = suite.lightings[li].source == LightingSource::PointLights;
            for scene in &scenes {
                for (material, label) in &brdfs {
                    let case = |strategy, samples, lod_bias| CaseSpec {
                        direct_baseline: false,
                        matrix: name.clone(),
                        scene: scene.clone(),
                        size,
                        material: *material,
                        brdf_label: label.clone(),
                        lighting: li,
                        strategy,
                        samples,
                        lod_bias,
                        reference_samples,
                    };
                    if point {
                        // The baseline first, as fis_baseline comes before fis.
                        if lights_baseline {
                            suite.cases.push(CaseSpec {
                                direct_baseline: true,
                                ..case(None, 0, None)
                            });
                        }
                        suite.cases.push(case(None, 0, None));
                        continue;
                    }
                    for &s in &strategies {
                        match s {
                            Strategy::Prefiltered => suite.cases.push(case(Some(s), 0, None)),
                            s if s.is_fis() => {
                                for &n in &samples {
                                    for &b in &biases {
                                        suite.cases.push(case(Some(s), n, Some(b)));
                                    }
                                }
                            }
                            _ => {
                                for &n in &samples {
                                    suite.cases.push(case(Some(s), n, None));
                                }
                            }
                        }
                    }
                }
            }
        }
        Ok(())
    }

    fn brdf(&self, b: &Spanned<toml::Table>) -> Result<(Material, String)> {
        let line = self.line_of(b.span());
        let table = b.get_ref();
        let name = match table.get("brdf") {
            Some(toml::Value::String(s)) => s.as_str(),
            _ => {
                return Err(self.err(
                    line,
                    "each entry of brdfs needs brdf = \"NAME\" (e.g. { brdf = \"ggx_aniso\", alpha_x = 0.05 })".into(),
                ))
            }
        };
        let kind = BrdfKind::from_name(name).map_err(|e| self.err(line, e.to_string()))?;
        let mut material = Material::new(kind);
        let mut label = name.to_string();
        for (key, value) in table {
            if key == "brdf" {
                continue;
            }
            let param = ParamName::from_name(key)
                .filter(|p| kind.params().contains(p))
                .ok_or_else(|| {
                    let names: Vec<_> = kind.params().iter().map(|p| p.name()).collect();
                    self.err(
                        line,
                        format!(
                            "{name} has no parameter '{key}'; it takes {}",
                            names.join(", ")
                        ),
                    )
                })?;
            let v = match value {
                toml::Value::Float(f) => *f,
                toml::Value::Integer(i) => *i as f64,
                other => {
                    return Err(self.err(line, format!("{name}: {key} = {other} must be a number")))
                }
            };
            material
                .params
                .set(param, v)
                .map_err(|e| self.err(line, format!("{name}: {e}")))?;
            label.push_str(&format!(" {key}={v}"));
        }
        Ok((material, label))
    }

    /// Adds the lighting to the suite (once per name); `None` when an optional file is missing.
    fn lighting(
        &self,
        l: &Spanned<RawLighting>,
        suite: &mut Suite,
        dir: Option<&Path>,
    ) -> Result<Option<usize>> {
        let line = self.line_of(l.span());
        let raw = l.get_ref();
        let given = raw.file.is_some() as u8
            + raw.synthetic.is_some() as u8
            + raw.point_lights.unwrap_or(false) as u8;
        if given != 1 {
            return Err(self.err(
                line,
                "a lighting needs exactly one of file = \"MAP.hdr\", synthetic = \"sun\"|\"sun_sky\"|\"constant\", point_lights = true".into(),
            ));
        }
        let (source, default_name) = if let Some(f) = &raw.file {
            let fline = self.line_of(f.span());
            let given = Path::new(f.get_ref());
            let candidates: Vec<PathBuf> = if given.is_absolute() {
                vec![given.to_path_buf()]
            } else {
                dir.map(|d| d.join(given))
                    .into_iter()
                    .chain([data_dir().join(given)])
                    .collect()
            };
            let Some(found) = candidates.iter().find(|c| c.is_file()) else {
                let looked: Vec<_> = candidates.iter().map(|c| c.display().to_string()).collect();
                let msg = format!(
                    "environment map '{}' not found (looked for {}; set BURNISH_DATA)",
                    f.get_ref(),
                    looked.join(", ")
                );
                if raw.optional {
                    suite.skipped.push(format!("line {fline}: {msg}"));
                    return Ok(None);
                }
                return Err(self.err(fline, msg));
            };
            let stem = given
                .file_stem()
                .map_or_else(|| f.get_ref().clone(), |s| s.to_string_lossy().into_owned());
            (LightingSource::File(found.clone()), stem)
        } else if let Some(s) = &raw.synthetic {
            let source = match s.get_ref().as_str() {
                "sun" => LightingSource::Sun,
                "sun_sky" => LightingSource::SunSky,
                "constant" => LightingSource::Constant,
                other => {
                    return Err(self.err(
                        self.line_of(s.span()),
                        format!("unknown synthetic map '{other}'; known: sun, sun_sky, constant"),
                    ))
                }
            };
            (source, s.get_ref().clone())
        } else {
            (LightingSource::PointLights, "point_lights".to_string())
        };
        let lighting = Lighting {
            name: raw.name.clone().unwrap_or(default_name),
            source,
        };
        if let Some(i) = suite.lightings.iter().position(|x| x.name == lighting.name) {
            if suite.lightings[i] != lighting {
                return Err(self.err(
                    line,
                    format!(
                        "lighting name '{}' is already used for a different source",
                        lighting.name
                    ),
                ));
            }
            return Ok(Some(i));
        }
        suite.lightings.push(lighting);
        Ok(Some(suite.lightings.len() - 1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
runs = 5
[[matrix]]
name = "m"
brdfs = [{ brdf = "ggx_aniso", alpha_x = 0.05, alpha_y = 0.3 }]
lighting = [{ synthetic = "sun" }, { point_lights = true }]
strategies = ["prefiltered", "mc", "fis"]
samples = [4, 40]
lod_bias = [0.0, 1.0]
"#;

    #[test]
    fn expands_the_cross_product() {
        let s = Suite::parse(BASE, "t.toml", None).unwrap();
        // sun: prefiltered 1 + mc 2 + fis 2×2; point lights: 1.
        assert_eq!(s.cases.len(), 1 + 2 + 4 + 1);
        assert_eq!(s.lightings.len(), 2);
        assert_eq!(s.cases[0].material.params.alpha_x, 0.05);
        assert_eq!(s.cases.last().unwrap().strategy, None);
    }

    #[test]
    fn lights_baseline_adds_the_old_direct_kernel_before_lights() {
        let text = BASE.replace(
            "\"prefiltered\", \"mc\"",
            "\"prefiltered\", \"lights_baseline\", \"mc\"",
        );
        let s = Suite::parse(&text, "t.toml", None).unwrap();
        // The sun's cases are as without it; point lights get two.
        assert_eq!(s.cases.len(), 1 + 2 + 4 + 2);
        let names: Vec<_> = s.cases[7..].iter().map(|c| s.describe(c)).collect();
        assert!(names[0].ends_with("/ lights_baseline"), "{names:?}");
        assert!(names[1].ends_with("/ lights"), "{names:?}");
        assert!(s.cases[7].direct_baseline && !s.cases[8].direct_baseline);
        assert!(s.cases[..7].iter().all(|c| !c.direct_baseline));
    }

    fn line_of_error(text: &str) -> (usize, String) {
        match Suite::parse(text, "t.toml", None) {
            Err(Error::Suite { line, message, .. }) => (line, message),
            other => panic!("expected a suite error, got {other:?}"),
        }
    }

    #[test]
    fn errors_name_the_line() {
        let bad = BASE.replace("ggx_aniso\"", "ggx_anisox\"");
        let (line, msg) = line_of_error(&bad);
        assert_eq!(line, 5, "{msg}");
        assert!(msg.contains("unknown BRDF 'ggx_anisox'"), "{msg}");
        let bad = BASE.replace("samples = [4, 40]", "samples = [4,\n  -40]");
        let (line, msg) = line_of_error(&bad);
        assert_eq!(line, 9, "{msg}");
        assert!(msg.contains("-40"), "{msg}");
        let bad = BASE.replace("{ synthetic = \"sun\" }", "{ file = \"nope/missing.hdr\" }");
        let (line, msg) = line_of_error(&bad);
        assert_eq!(line, 6, "{msg}");
        assert!(msg.contains("missing.hdr"), "{msg}");
        let bad = BASE.replace("runs = 5", "runs = 5\nbogus = 1");
        let (line, _) = line_of_error(&bad);
        assert_eq!(line, 3);
    }

    #[test]
    fn filter_patterns() {
        assert!(matches("sun / fis", "m: sphere ggx / sun / fis N=4"));
        assert!(matches("ggx*fis N=4", "m: sphere ggx / sun / fis N=4"));
        assert!(!matches("fis*sun", "m: sphere ggx / sun / fis N=4"));
        let mut s = Suite::parse(BASE, "t.toml", None).unwrap();
        s.filter("sun / fis N=40").unwrap();
        assert_eq!(s.cases.len(), 2, "fis N=40 at the two lod biases");
        assert!(s.filter("no such case").is_err());
    }

    #[test]
    fn builtin_suites_parse() {
        for name in ["quick", "full", "env", "roofline"] {
            // `full` needs the data files; without them it must fail naming one.
            match Suite::load(name) {
                Ok(s) => assert!(!s.cases.is_empty()),
                Err(e) => assert!(e.to_string().contains("not found"), "{name}: {e}"),
            }
        }
    }
}
