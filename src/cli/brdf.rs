//! `burnish brdf eval`: tabulate a BRDF from a CSV of direction pairs;
//! `burnish brdf sample`: importance-sample it.
//!
//! eval: input header `wi_x,wi_y,wi_z,wo_x,wo_y,wo_z` (unit vectors in the local frame:
//! z = normal, x = tangent); output header `f` (`f,pdf` with `--with-pdf`), one row per
//! input row, f in 1/sr without the cosine, pdf the sampler's solid-angle density of wi
//! given wo. Directions are normalized in f64 and rounded to f32, and both devices
//! evaluate those same f32 values, so their outputs are directly comparable.
//!
//! sample: `--count N` samples for one `--wo`, output header `wi_x,wi_y,wi_z,pdf,weight`
//! (weight = the red channel of f cos θi / pdf; parameters are grey from the command
//! line). A failed sample is the row `0,0,0,0,0`. The uniform numbers are point i of
//! the chosen sequence (`--sequence`, N points, seed `--seed`, `--rotate` for a
//! Cranley–Patterson rotation), the same f32 values on both devices.

use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::brdf::{BrdfKind, Material};
use crate::pass::brdf_eval::{BrdfEvalPass, EvalQuery};
use crate::pass::brdf_sample::{BrdfSamplePass, SampleQuery, UniformSource};
use crate::sampling::{Sequence, SequenceKind};
use crate::vk::Context;
use crate::{Error, Result};

#[derive(clap::Subcommand, Debug)]
pub enum BrdfCommand {
    /// Evaluate f(wi, wo) for each row of a CSV file.
    Eval(EvalArgs),
    /// Importance-sample wi for one wo.
    Sample(SampleArgs),
    /// Factor a BRDF into α p(wi) q(h) p(wo) (McCool et al. 2001): writes p.exr,
    /// q.exr and factor.json (scale, error) into --output.
    Factor(FactorArgs),
}

#[derive(clap::Args, Debug)]
pub struct FactorArgs {
    /// BRDF name: an analytic one (as for eval), poulin_fournier, or merl (with --table).
    #[arg(long)]
    brdf: String,
    /// BRDF parameter, KEY=VALUE (repeatable; poulin_fournier takes d, h, n, kd, ks).
    #[arg(long = "param", value_name = "KEY=VALUE")]
    params: Vec<String>,
    /// A MERL binary BRDF file, for --brdf merl.
    #[arg(long)]
    table: Option<PathBuf>,
    /// Map size N (N × N vertices per map).
    #[arg(long)]
    size: usize,
    /// Gauss–Newton steps on the linear error after the log-space fit (0: the log fit
    /// alone; see docs/factorization.md, "Refinement").
    #[arg(long, default_value_t = crate::factor::DEFAULT_REFINE)]
    refine: usize,
    /// Output directory.
    #[arg(long)]
    output: PathBuf,
}

/// The point sets of `--sequence`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SequenceArg {
    /// Hammersley (i/N, radical inverse of i).
    Hammersley,
    /// Hammersley with the folded radical inverse.
    FoldedHammersley,
    /// PCG-hashed pseudo-random numbers of (i, seed).
    Random,
}

/// Largest `--count` accepted.
pub const MAX_COUNT: u64 = 100_000_000;

#[derive(clap::Args, Debug)]
pub struct SampleArgs {
    /// BRDF name (lambert, phong, blinn_phong, banks, ward, ward_gmd, ashikhmin_shirley, ggx_aniso).
    #[arg(long)]
    brdf: String,
    /// BRDF parameter, KEY=VALUE (repeatable).
    #[arg(long = "param", value_name = "KEY=VALUE")]
    params: Vec<String>,
    /// Outgoing direction X,Y,Z (unit vector, local frame, z > 0).
    #[arg(long, allow_hyphen_values = true)]
    wo: String,
    /// Number of samples (1 to 10⁸).
    #[arg(long)]
    count: u64,
    /// Seed of the random sequence and of the rotation.
    #[arg(long, default_value_t = 0)]
    seed: u32,
    /// Point set of the uniform numbers.
    #[arg(long, value_enum, default_value_t = SequenceArg::Hammersley)]
    sequence: SequenceArg,
    /// Apply a Cranley–Patterson rotation (by a hash of the seed).
    #[arg(long)]
    rotate: bool,
    /// Where to sample.
    #[arg(long, value_enum, default_value_t = Device::Gpu)]
    device: Device,
    /// Output CSV with header wi_x,wi_y,wi_z,pdf,weight.
    #[arg(long)]
    output: PathBuf,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Device {
    /// The GLSL BRDF in a compute shader.
    Gpu,
    /// The f64 CPU reference.
    Cpu,
}

#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// BRDF name (lambert, phong, blinn_phong, banks, ward, ward_gmd, ashikhmin_shirley, ggx_aniso).
    #[arg(long)]
    brdf: String,
    /// BRDF parameter, KEY=VALUE (repeatable).
    #[arg(long = "param", value_name = "KEY=VALUE")]
    params: Vec<String>,
    /// Where to evaluate.
    #[arg(long, value_enum, default_value_t = Device::Gpu)]
    device: Device,
    /// Input CSV with header wi_x,wi_y,wi_z,wo_x,wo_y,wo_z.
    #[arg(long)]
    input: PathBuf,
    /// Output CSV with header f (f,pdf with --with-pdf).
    #[arg(long)]
    output: PathBuf,
    /// Add a pdf column: the importance sampler's solid-angle density of wi given wo.
    #[arg(long)]
    with_pdf: bool,
}

/// Largest deviation of an input direction's length from 1 that is accepted
/// (and then normalized away); larger ones are reported as errors.
pub const UNIT_TOLERANCE: f64 = 1e-3;

const HEADER: [&str; 6] = ["wi_x", "wi_y", "wi_z", "wo_x", "wo_y", "wo_z"];

pub fn run(cmd: BrdfCommand) -> anyhow::Result<()> {
    match cmd {
        BrdfCommand::Eval(args) => {
            let material =
                Material::from_key_values(BrdfKind::from_name(&args.brdf)?, &args.params)?;
            let pairs = read_pairs(&args.input)?;
            let values = match args.device {
                Device::Cpu => {
                    let m = Material {
                        kind: material.kind,
                        params: material.params.rounded_to_f32(),
                    };
                    pairs
                        .iter()
                        .map(|q| {
                            let (wi, wo) = (v64(q.wi), v64(q.wo));
                            (m.eval(wi, wo).x, m.pdf(wo, wi))
                        })
                        .collect::<Vec<(f64, f64)>>()
                }
                Device::Gpu => {
                    let ctx = Context::new(&crate::cli::context_options())?;
                    let pass = BrdfEvalPass::new(&ctx)?;
                    let out = pass.eval_with_pdf(&ctx, &pairs, &[material]);
                    pass.destroy(&ctx);
                    out?.into_iter()
                        .map(|f| (f[0] as f64, f[3] as f64))
                        .collect()
                }
            };
            write_values(&args.output, &values, args.with_pdf)?;
            Ok(())
        }
        BrdfCommand::Sample(args) => sample(&args),
        BrdfCommand::Factor(args) => {
            let source =
                crate::factor::source_from_cli(&args.brdf, &args.params, args.table.as_deref())?;
            let opt = crate::factor::Options {
                refine: args.refine,
                ..crate::factor::Options::new(args.size)
            };
            let r = crate::factor::factor_to_dir(source.as_ref(), &opt, &args.output)?;
            println!(
                "{}: {n}x{n} maps, alpha {:.6e}, relative error {:.4e} (cos-weighted L2), {:.2} s{}",
                args.brdf,
                r.alpha,
                r.relative_error,
                r.seconds,
                if r.cached { " (cached)" } else { "" },
                n = r.size
            );
            Ok(())
        }
    }
}

fn v64(a: [f32; 3]) -> DVec3 {
    DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

/// Parses and checks `--wo`: three finite numbers, a unit vector (±[`UNIT_TOLERANCE`]),
/// above the horizon; normalized and rounded to f32.
pub fn parse_wo(s: &str) -> Result<[f32; 3]> {
    let bad = |why: String| Error::InvalidArgument(format!("--wo '{s}': {why}"));
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(bad(format!("expected X,Y,Z, found {} values", parts.len())));
    }
    let mut v = [0.0f64; 3];
    for (i, p) in parts.iter().enumerate() {
        v[i] = p
            .parse()
            .map_err(|_| bad(format!("'{p}' is not a number")))?;
        if !v[i].is_finite() {
            return Err(bad(format!("'{p}' is not finite")));
        }
    }
    let d = DVec3::from_array(v);
    let len = d.length();
    if (len - 1.0).abs() > UNIT_TOLERANCE {
        return Err(bad(format!(
            "length {len}, expected a unit vector (±{UNIT_TOLERANCE})"
        )));
    }
    let d = d / len;
    let r = [d.x as f32, d.y as f32, d.z as f32];
    if r[2] <= 0.0 {
        return Err(bad(
            "below the horizon (z ≤ 0): wo must point away from the surface".into(),
        ));
    }
    Ok(r)
}

/// Samples per GPU submission / CSV chunk.
const CHUNK: u64 = 1 << 20;

fn sample(args: &SampleArgs) -> anyhow::Result<()> {
    let material = Material::from_key_values(BrdfKind::from_name(&args.brdf)?, &args.params)?;
    let wo = parse_wo(&args.wo)?;
    if args.count == 0 || args.count > MAX_COUNT {
        return Err(Error::InvalidArgument(format!(
            "--count {}: must be between 1 and {MAX_COUNT}",
            args.count
        ))
        .into());
    }
    let seq = Sequence {
        kind: match args.sequence {
            SequenceArg::Hammersley => SequenceKind::Hammersley,
            SequenceArg::FoldedHammersley => SequenceKind::FoldedHammersley,
            SequenceArg::Random => SequenceKind::Random,
        },
        count: args.count as u32,
        rotate: args.rotate,
    };
    let path = &args.output;
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut out = std::io::BufWriter::new(file);
    use std::io::Write as _;
    writeln!(out, "wi_x,wi_y,wi_z,pdf,weight").map_err(io)?;
    let write_row = |out: &mut std::io::BufWriter<std::fs::File>,
                     s: Option<([f64; 3], f64, f64)>|
     -> Result<()> {
        match s {
            Some((wi, pdf, w)) => {
                writeln!(out, "{:e},{:e},{:e},{pdf:e},{w:e}", wi[0], wi[1], wi[2])
            }
            None => writeln!(out, "0,0,0,0,0"),
        }
        .map_err(io)
    };
    match args.device {
        Device::Cpu => {
            let m = Material {
                kind: material.kind,
                params: material.params.rounded_to_f32(),
            };
            let wo = v64(wo);
            for i in 0..args.count as u32 {
                let u = seq.point(i, args.seed);
                let s = m.sample(wo, glam::DVec2::new(u[0] as f64, u[1] as f64));
                write_row(&mut out, s.map(|s| (s.wi.to_array(), s.pdf, s.weight.x)))?;
            }
        }
        Device::Gpu => {
            let ctx = Context::new(&crate::cli::context_options())?;
            let pass = BrdfSamplePass::new(&ctx)?;
            let mut status = Ok(());
            let mut start = 0u64;
            while start < args.count {
                let end = (start + CHUNK).min(args.count);
                let queries: Vec<SampleQuery> = (start..end)
                    .map(|i| SampleQuery {
                        wo,
                        material: 0,
                        index: i as u32,
                        seed: args.seed,
                        u: [0.0; 2],
                    })
                    .collect();
                let got =
                    match pass.sample(&ctx, &queries, &[material], UniformSource::Sequence(seq)) {
                        Ok(g) => g,
                        Err(e) => {
                            status = Err(e);
                            break;
                        }
                    };
                for g in got {
                    let row =
                        g.ok.then(|| (v64(g.wi).to_array(), g.pdf as f64, g.weight[0] as f64));
                    if let Err(e) = write_row(&mut out, row) {
                        status = Err(e);
                        break;
                    }
                }
                if status.is_err() {
                    break;
                }
                start = end;
            }
            pass.destroy(&ctx);
            status?;
        }
    }
    out.flush().map_err(io)?;
    Ok(())
}

fn csv_err(path: &Path, row: usize, message: impl Into<String>) -> Error {
    Error::Csv {
        file: path.to_path_buf(),
        row,
        message: message.into(),
    }
}

/// Reads and checks the direction pairs of an eval CSV (rows count from 1 = header).
pub fn read_pairs(path: &Path) -> Result<Vec<EvalQuery>> {
    let file = std::fs::File::open(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_pairs(std::io::BufReader::new(file), path)
}

/// Like `read_pairs`, for CSV text from `input`; `path` names it in errors. The entry
/// point of the `brdf_eval_csv` fuzz target (`fuzz/`).
pub fn parse_pairs(input: impl std::io::Read, path: &Path) -> Result<Vec<EvalQuery>> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(input);
    let header = reader
        .headers()
        .map_err(|e| csv_err(path, 1, e.to_string()))?
        .clone();
    if header.iter().collect::<Vec<_>>() != HEADER {
        return Err(csv_err(
            path,
            1,
            format!(
                "header is '{}', expected '{}'",
                header.iter().collect::<Vec<_>>().join(","),
                HEADER.join(",")
            ),
        ));
    }
    let mut out = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let row = i + 2;
        let record = record.map_err(|e| csv_err(path, row, e.to_string()))?;
        if record.len() != 6 {
            return Err(csv_err(
                path,
                row,
                format!("expected 6 fields, found {}", record.len()),
            ));
        }
        let mut v = [0.0f64; 6];
        for (j, field) in record.iter().enumerate() {
            v[j] = field.parse().map_err(|_| {
                csv_err(
                    path,
                    row,
                    format!("{} = '{field}' is not a number", HEADER[j]),
                )
            })?;
            if !v[j].is_finite() {
                return Err(csv_err(
                    path,
                    row,
                    format!("{} = {field} is not finite", HEADER[j]),
                ));
            }
        }
        let unit = |d: DVec3, name: &str| -> Result<[f32; 3]> {
            let len = d.length();
            if (len - 1.0).abs() > UNIT_TOLERANCE {
                return Err(csv_err(
                    path,
                    row,
                    format!("{name} has length {len}, expected a unit vector (±{UNIT_TOLERANCE})"),
                ));
            }
            let d = d / len;
            Ok([d.x as f32, d.y as f32, d.z as f32])
        };
        out.push(EvalQuery {
            wi: unit(DVec3::new(v[0], v[1], v[2]), "wi")?,
            wo: unit(DVec3::new(v[3], v[4], v[5]), "wo")?,
            material: 0,
        });
    }
    Ok(out)
}

fn write_values(path: &Path, values: &[(f64, f64)], with_pdf: bool) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut s = String::with_capacity(values.len() * 32 + 6);
    s.push_str(if with_pdf { "f,pdf\n" } else { "f\n" });
    for (f, pdf) in values {
        if with_pdf {
            s.push_str(&format!("{f:e},{pdf:e}\n"));
        } else {
            s.push_str(&format!("{f:e}\n"));
        }
    }
    std::fs::write(path, s).map_err(io)
}
