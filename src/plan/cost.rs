//! The frame plan's cost model: a pass's GPU time predicted from its op counts
//! ([`crate::shader::ops`], read from the naga IR of its specialized variant) and the
//! device's measured ceilings ([`Ceilings`], written by `burnish bench roofline` and
//! by every `burnish bench` suite run; docs/roofline.md).
//!
//! Model: time per pixel = arith / FMA rate + integer ops / integer rate +
//! transcendentals / transcendental rate + texture samples / texture rate + chained
//! (bisection) memory reads / dependent-read rate + other memory reads /
//! independent-read rate + storage-image loads / image-load rate + storage-image
//! stores / image-store rate + one invocation's launch / invocation rate, each rate measured
//! by its own microbenchmark with that benchmark's own arithmetic taken out. The terms
//! add: on lavapipe every one of them is instructions on the same CPU cores, so they
//! do not overlap. (On a GPU, whose texture units and ALUs run side by side, the sum is
//! an upper bound and the largest term a lower one.) The term that is largest is the
//! ceiling that binds the pass.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::shader::ops::OpCounts;
use crate::{Error, Result};

/// What a pixel without geometry costs a shading pass dispatched over the whole image
/// (untiled: one BRDF kind, or the uber shader): `shading_pixel` (specialized
/// variant) and `load_shading_point` each load its material id, and the pass stores
/// the background value (`shaders/include/shading.glsl`). Nothing else runs for it;
/// at lavapipe's storage-image rates this is ~120 ns, a third of a 1024² sphere
/// frame's pixels, so the direct pass's prediction needs it.
pub const BACKGROUND_PIXEL_OPS: OpCounts = OpCounts {
    arith: 0.0,
    transcendental: 0.0,
    texture_samples: 0.0,
    texture_lod0: 0.0,
    loads: 0.0,
    chained_loads: 0.0,
    image_loads: 2.0,
    image_stores: 1.0,
    int_ops: 0.0,
};

/// The file [`Ceilings::store`] writes in a cache directory.
pub const CEILINGS_FILE: &str = "ceilings.json";

/// A device's measured throughputs, per second.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ceilings {
    /// The device they were measured on.
    pub device: String,
    /// When (UTC, ISO 8601).
    pub date: String,
    /// Dependent-FMA arithmetic, GFLOP/s.
    pub gflops: f64,
    /// Transcendental calls, G/s.
    pub transcendental_g: f64,
    /// 32-bit integer operations (PCG hash steps: multiplies, adds, shifts, xors), G/s.
    /// Integer and boolean work, conversions and comparisons are charged at it.
    #[serde(default)]
    pub integer_g: f64,
    /// Trilinear `textureLod` reads of an RGBA32F mip chain at the levels FIS reads
    /// (2.5–5.5 of a 1k map), G/s.
    pub texture_g: f64,
    /// `textureLod` reads at level 0 of the same chain (bilinear, 8 MiB), G/s.
    #[serde(default)]
    pub texture0_g: f64,
    /// Dependent storage-buffer reads at random addresses of a 4 KiB table (one CDF
    /// row of a 1k map, what a bisection walks), G/s.
    pub memory_g: f64,
    /// Independent storage-buffer reads at random addresses of a 2 MiB table (no
    /// address depends on a read), G/s.
    #[serde(default)]
    pub memory_random_g: f64,
    /// `imageLoad`s of an RGBA32F storage image, each invocation its own texel of an
    /// 8×8 block (the G-buffer reads' pattern), G/s.
    #[serde(default)]
    pub image_load_g: f64,
    /// `imageStore`s to an RGBA32F storage image in the same pattern (the output), G/s.
    #[serde(default)]
    pub image_store_g: f64,
    /// Invocations of a pass-shaped dispatch (one per pixel, 8×8 workgroups over a
    /// 1024² image) per second, their one store taken out: the launch cost of an
    /// invocation, which the other microbenchmarks amortize over their loops and a
    /// shading pass pays once per dispatched pixel, G/s.
    #[serde(default)]
    pub invocation_g: f64,
    /// Measured over predicted time, the median over the modelled cases of the last
    /// `burnish bench` suite run on this device (1 when none ran): what the model
    /// leaves out (stores, control flow, the load of a shared machine between the
    /// microbenchmarks and the passes). `--explain` multiplies by it; the `predicted_ms`
    /// of `results.json` does not.
    #[serde(default = "one")]
    pub calibration: f64,
}

fn one() -> f64 {
    1.0
}

/// One of the ceilings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ceiling {
    /// FMA arithmetic.
    Fma,
    /// Transcendental calls.
    Transcendental,
    /// Integer and boolean operations.
    Integer,
    /// Filtered texture reads (fractional levels).
    Texture,
    /// Texture reads at level 0.
    TextureLod0,
    /// Storage-buffer reads whose address depends on the previous read.
    Memory,
    /// Other storage-buffer reads.
    MemoryRandom,
    /// Storage-image reads.
    ImageLoad,
    /// Storage-image writes.
    ImageStore,
}

impl Ceiling {
    /// Every ceiling, in [`Ceilings::terms_ns`] order.
    pub const ALL: [Ceiling; 9] = [
        Ceiling::Fma,
        Ceiling::Transcendental,
        Ceiling::Integer,
        Ceiling::Texture,
        Ceiling::TextureLod0,
        Ceiling::Memory,
        Ceiling::MemoryRandom,
        Ceiling::ImageLoad,
        Ceiling::ImageStore,
    ];

    /// Its name in `results.json` and the reports.
    pub fn name(self) -> &'static str {
        match self {
            Ceiling::Fma => "fma",
            Ceiling::Transcendental => "transcendental",
            Ceiling::Integer => "integer",
            Ceiling::Texture => "texture",
            Ceiling::TextureLod0 => "texture_lod0",
            Ceiling::Memory => "memory",
            Ceiling::MemoryRandom => "memory_random",
            Ceiling::ImageLoad => "image_load",
            Ceiling::ImageStore => "image_store",
        }
    }
}

impl Ceilings {
    /// Nanoseconds the operations `ops` take at each ceiling, in [`Ceiling::ALL`]
    /// order (rates in G/s, so count / rate is in ns).
    pub fn terms_ns(&self, ops: &OpCounts) -> [f64; 9] {
        [
            ops.arith / self.gflops,
            ops.transcendental / self.transcendental_g,
            ops.int_ops / self.integer_g,
            (ops.texture_samples - ops.texture_lod0) / self.texture_g,
            ops.texture_lod0 / self.texture0_g,
            ops.chained_loads / self.memory_g,
            (ops.loads - ops.chained_loads) / self.memory_random_g,
            ops.image_loads / self.image_load_g,
            ops.image_stores / self.image_store_g,
        ]
    }

    /// Predicted nanoseconds of `ops` (the sum of the terms).
    pub fn predict_ns(&self, ops: &OpCounts) -> f64 {
        self.terms_ns(ops).iter().sum()
    }

    /// Nanoseconds of launching one invocation ([`Ceilings::invocation_g`]).
    pub fn invocation_ns(&self) -> f64 {
        1.0 / self.invocation_g
    }

    /// Predicted nanoseconds of one pixel of a pass: its invocation's launch and `ops`.
    pub fn pixel_ns(&self, ops: &OpCounts) -> f64 {
        self.invocation_ns() + self.predict_ns(ops)
    }

    /// Predicted nanoseconds of a pass over `covered` pixels that run `ops` and
    /// `background` pixels that take the background path ([`BACKGROUND_PIXEL_OPS`];
    /// 0 for a pass over tiles, which are dispatched for covered tiles only), each
    /// pixel one invocation.
    pub fn predict_pass_ns(&self, ops: &OpCounts, covered: u64, background: u64) -> f64 {
        self.pixel_ns(ops) * covered as f64
            + self.pixel_ns(&BACKGROUND_PIXEL_OPS) * background as f64
    }

    /// The ceiling that binds `ops` (its largest term) and that term, ns.
    pub fn binding(&self, ops: &OpCounts) -> (Ceiling, f64) {
        let t = self.terms_ns(ops);
        let mut best = (Ceiling::Fma, t[0]);
        for (c, v) in Ceiling::ALL.into_iter().zip(t) {
            if v > best.1 {
                best = (c, v);
            }
        }
        best
    }

    /// The rates' harmonic means with `other`'s, i.e. the mean time per operation
    /// (device, date and calibration are `self`'s): ceilings for a span measured at
    /// its two ends.
    pub fn mean(&self, other: &Ceilings) -> Ceilings {
        let m = |a: f64, b: f64| 2.0 / (1.0 / a + 1.0 / b);
        Ceilings {
            device: self.device.clone(),
            date: self.date.clone(),
            gflops: m(self.gflops, other.gflops),
            transcendental_g: m(self.transcendental_g, other.transcendental_g),
            integer_g: m(self.integer_g, other.integer_g),
            texture_g: m(self.texture_g, other.texture_g),
            texture0_g: m(self.texture0_g, other.texture0_g),
            memory_g: m(self.memory_g, other.memory_g),
            memory_random_g: m(self.memory_random_g, other.memory_random_g),
            image_load_g: m(self.image_load_g, other.image_load_g),
            image_store_g: m(self.image_store_g, other.image_store_g),
            invocation_g: m(self.invocation_g, other.invocation_g),
            calibration: self.calibration,
        }
    }

    /// Checks that every rate is a positive number.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("gflops", self.gflops),
            ("transcendental_g", self.transcendental_g),
            ("integer_g", self.integer_g),
            ("texture_g", self.texture_g),
            ("texture0_g", self.texture0_g),
            ("memory_g", self.memory_g),
            ("memory_random_g", self.memory_random_g),
            ("image_load_g", self.image_load_g),
            ("image_store_g", self.image_store_g),
            ("invocation_g", self.invocation_g),
            ("calibration", self.calibration),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidArgument(format!(
                    "ceilings: {name} = {v} is not a positive rate (a file from an older \
                     version lacks it: run `burnish bench roofline` again)"
                )));
            }
        }
        Ok(())
    }

    /// Where [`Ceilings::store`] writes in `dir`.
    pub fn path(dir: &Path) -> PathBuf {
        dir.join(CEILINGS_FILE)
    }

    /// Writes them to `dir`/[`CEILINGS_FILE`] (the last measurement wins).
    pub fn store(&self, dir: &Path) -> Result<()> {
        let path = Self::path(dir);
        let io = |source| Error::Io {
            path: path.clone(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::InvalidArgument(format!("ceilings: {e}")))?;
        std::fs::write(&path, text).map_err(io)
    }

    /// Reads `dir`/[`CEILINGS_FILE`]; `Ok(None)` when there is none.
    pub fn load(dir: &Path) -> Result<Option<Ceilings>> {
        let path = Self::path(dir);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => return Err(Error::Io { path, source }),
        };
        let c: Ceilings = serde_json::from_str(&text).map_err(|e| {
            Error::InvalidArgument(format!("{}: not a ceilings file: {e}", path.display()))
        })?;
        c.validate()?;
        Ok(Some(c))
    }
}

/// `--explain`'s cost lines: each modelled pass's predicted GPU time for `pixels`
/// shaded pixels, with the ceilings stored in `cache_dir` (or how to measure them).
pub fn explain(
    plan: &super::FramePlan,
    cache_dir: &Path,
    pixels: u64,
    lights: usize,
) -> Result<String> {
    use std::fmt::Write as _;
    let c = match Ceilings::load(cache_dir) {
        Ok(Some(c)) => c,
        Ok(None) => {
            let dir = cache_dir.display();
            return Ok(format!(
                "predicted GPU time: no ceilings measured yet in {dir} (run `burnish bench roofline`)\n"
            ));
        }
        // An unreadable or older file (e.g. without the image rates) says so; the
        // prediction is a remark, and the frame still renders.
        Err(e) => return Ok(format!("predicted GPU time: not available: {e}\n")),
    };
    let mut s = format!(
        "predicted GPU time for {pixels} shaded pixels (upper bound: every pixel covered), \
         ceilings of {} measured {}: {:.1} GFLOP/s FMA, {:.2} G transcendentals/s, \
         {:.1} G integer ops/s, {:.3} G texture samples/s ({:.3} at level 0), {:.3} G dependent and {:.3} G independent \
         memory reads/s, {:.3} G image loads/s, {:.3} G image stores/s, {:.3} G invocations/s, × {:.2} (calibration: \
         measured / predicted of the last suite run)\n",
        c.device,
        c.date,
        c.gflops,
        c.transcendental_g,
        c.integer_g,
        c.texture_g,
        c.texture0_g,
        c.memory_g,
        c.memory_random_g,
        c.image_load_g,
        c.image_store_g,
        c.invocation_g,
        c.calibration
    );
    let predicted = plan.predict_ms(&c, pixels, lights)?;
    let predicted = predicted.into_iter().map(|m| m.map(|m| m * c.calibration));
    for (i, (p, ms)) in plan.passes.iter().zip(predicted).enumerate() {
        if let (Some(ms), Some(ops)) = (ms, p.pixel_ops(lights)?) {
            let (bind, _) = c.binding(&ops);
            let _ = writeln!(
                s,
                "   pass {}: {ms:.2} ms predicted ({:.0} ns/pixel; per pixel {:.0} FLOPs, \
                 {:.0} integer ops, {:.0} transcendentals, {:.0} texture samples, {:.0} memory reads ({:.0} chained), \
                 {:.0} image loads, {:.0} image stores; bound by {})",
                i + 1,
                c.pixel_ns(&ops) * c.calibration,
                ops.arith,
                ops.int_ops,
                ops.transcendental,
                ops.texture_samples,
                ops.loads,
                ops.chained_loads,
                ops.image_loads,
                ops.image_stores,
                bind.name()
            );
        }
    }
    Ok(s)
}
