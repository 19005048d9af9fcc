//! `burnish brdf eval`: tabulate a BRDF from a CSV of direction pairs.
//!
//! Input header `wi_x,wi_y,wi_z,wo_x,wo_y,wo_z` (unit vectors in the local frame:
//! z = normal, x = tangent); output header `f`, one row per input row, f in 1/sr
//! without the cosine. Directions are normalized in f64 and rounded to f32, and both
//! devices evaluate those same f32 values, so their outputs are directly comparable.

use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::brdf::{BrdfKind, Material};
use crate::pass::brdf_eval::{BrdfEvalPass, EvalQuery};
use crate::vk::Context;
use crate::{Error, Result};

#[derive(clap::Subcommand, Debug)]
pub enum BrdfCommand {
    /// Evaluate f(wi, wo) for each row of a CSV file.
    Eval(EvalArgs),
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
    /// Output CSV with header f.
    #[arg(long)]
    output: PathBuf,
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
                            let v = |a: [f32; 3]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
                            m.eval(v(q.wi), v(q.wo)).x
                        })
                        .collect::<Vec<f64>>()
                }
                Device::Gpu => {
                    let ctx = Context::new(&Default::default())?;
                    let pass = BrdfEvalPass::new(&ctx)?;
                    let out = pass.eval(&ctx, &pairs, &[material]);
                    pass.destroy(&ctx);
                    out?.into_iter().map(|f| f[0] as f64).collect()
                }
            };
            write_values(&args.output, &values)?;
            Ok(())
        }
    }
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
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .flexible(true)
        .from_path(path)
        .map_err(|e| match e.into_kind() {
            csv::ErrorKind::Io(source) => Error::Io {
                path: path.to_path_buf(),
                source,
            },
            other => csv_err(path, 1, format!("{other:?}")),
        })?;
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

fn write_values(path: &Path, values: &[f64]) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut s = String::with_capacity(values.len() * 16 + 2);
    s.push_str("f\n");
    for v in values {
        s.push_str(&format!("{v:e}\n"));
    }
    std::fs::write(path, s).map_err(io)
}
