//! Same-run arithmetic roofline: the FLOP/s this device attains on dependent FMA
//! chains (`shaders/pass/roofline_fma.comp`), measured in the same process as the
//! passes it is compared with, and an op-count model that turns a pass's GPU time into
//! a fraction of that limit.
//!
//! The op counts are not typed in by hand: [`pass_ops`] walks the naga IR of the
//! specialized variant of a pass (the module that is written as SPIR-V) and counts
//! its floating-point arithmetic, see [`OpCounts`] for the rules.

use crate::brdf::BrdfKind;
use crate::pass::environment::Strategy;
use crate::shader::kernel::load_pipeline;
use crate::shader::{self, Variant};
use crate::vk::MemoryLocation;
use crate::vk::{raw, Binding, BindingKind, Buffer, ComputePipeline, Context, GpuTimer};
use crate::{Error, Result};

pub use crate::shader::ops::{
    pass_ops, OpCounts, PassOps, TEXTURE_SAMPLE_FLOPS, TRANSCENDENTAL_FLOPS,
};

/// The shader file of the microbenchmark.
pub const SHADER: &str = "pass/roofline_fma.comp";

/// Independent vec4 chains per invocation (`x0`..`x7` in the shader).
pub const CHAINS: u64 = 8;
/// Hand-unrolled steps of each chain per loop iteration.
pub const UNROLL: u64 = 4;
/// Loop trip count (`ITERATIONS` in the shader): 256 iterations per invocation,
/// far below lavapipe's 65,535-iteration limit.
pub const ITERATIONS: u64 = 256;
/// FLOPs per invocation: chains × 4 lanes × 2 (FMA = multiply + add) × steps.
pub const FLOPS_PER_INVOCATION: u64 = CHAINS * 4 * 2 * UNROLL * ITERATIONS;
/// Invocations per dispatch: 512 workgroups of 64. 2.1 GFLOP per dispatch, about
/// 50 ms at the ~40 GFLOP/s lavapipe reaches on 2 cores.
pub const INVOCATIONS: u32 = 32_768;
/// Timed dispatches (after one warm-up); the median is reported.
pub const RUNS: usize = 7;

/// Multiplier and addend of the chains (push constants). With a = 1 and small integer
/// addends every step is exact in f32, fused or not, so the output is checkable.
const A: [f32; 4] = [1.0; 4];
const C: [f32; 4] = [1.0, 2.0, 3.0, 4.0];

/// The measured roofline.
#[derive(Clone, Debug)]
pub struct Roofline {
    /// Median attained GFLOP/s over the timed runs.
    pub gflops: f64,
    /// GFLOP/s of each timed run, in order.
    pub runs: Vec<f64>,
    /// GPU time of each timed run, ms.
    pub run_ms: Vec<f64>,
    /// FLOPs one dispatch performs.
    pub flops_per_dispatch: u64,
    /// Invocations per dispatch.
    pub invocations: u32,
    /// What the shader wrote in the last run, one vec4 per invocation (checked
    /// against [`expected_output`] before `measure` returns).
    pub output: Vec<[f32; 4]>,
}

/// What invocation `i` must write: the sum over the chains of x_0 + steps·c, computed
/// here by running the same chain step by step in f32.
pub fn expected_output(i: u32) -> [f32; 4] {
    let base = (i & 1023) as f32;
    let mut out = [0.0f32; 4];
    let mut chains = [[0.0f32; 4]; CHAINS as usize];
    for (k, x) in chains.iter_mut().enumerate() {
        *x = [base + 1024.0 * k as f32; 4];
        for _ in 0..UNROLL * ITERATIONS {
            for l in 0..4 {
                x[l] = x[l] * A[l] + C[l];
            }
        }
    }
    // The shader's summation order: ((x0 + x1) + (x2 + x3)) + ((x4 + x5) + (x6 + x7)).
    for (l, o) in out.iter_mut().enumerate() {
        let s = |a: usize, b: usize| chains[a][l] + chains[b][l];
        *o = (s(0, 1) + s(2, 3)) + (s(4, 5) + s(6, 7));
    }
    out
}

fn push_constants(count: u32) -> Vec<u8> {
    let mut p = Vec::with_capacity(36);
    p.extend_from_slice(bytemuck::cast_slice(&A));
    p.extend_from_slice(bytemuck::cast_slice(&C));
    p.extend_from_slice(&count.to_le_bytes());
    p
}

/// Measures the roofline: one warm-up dispatch, then [`RUNS`] dispatches each timed
/// with GPU timestamps; the median is reported. Fails if the shader's output is not
/// exactly what the chains compute (so the counted work was really done).
pub fn measure(ctx: &Context) -> Result<Roofline> {
    let pipeline = load_pipeline(
        ctx,
        SHADER,
        &Variant::default(),
        &[BindingKind::StorageBuffer],
        36,
    )?;
    let result = with_pipeline(ctx, &pipeline);
    pipeline.destroy(ctx);
    result
}

fn with_pipeline(ctx: &Context, pipeline: &ComputePipeline) -> Result<Roofline> {
    let out = Buffer::new(
        ctx,
        u64::from(INVOCATIONS) * 16,
        raw::BufferUsageFlags::STORAGE_BUFFER,
        MemoryLocation::GpuToCpu,
        "roofline.results",
    )?;
    let timer = match GpuTimer::new(ctx, 2, "roofline.timer") {
        Ok(t) => t,
        Err(e) => {
            out.destroy(ctx);
            return Err(e);
        }
    };
    let result = timed_runs(ctx, pipeline, &out, &timer);
    timer.destroy(ctx);
    out.destroy(ctx);
    result
}

fn timed_runs(
    ctx: &Context,
    pipeline: &ComputePipeline,
    out: &Buffer,
    timer: &GpuTimer,
) -> Result<Roofline> {
    let push = push_constants(INVOCATIONS);
    let groups = [INVOCATIONS.div_ceil(64), 1, 1];
    let mut run_ms = Vec::with_capacity(RUNS);
    // Run 0 is the warm-up: on lavapipe the first dispatch pays for LLVM's lazy work.
    for run in 0..=RUNS {
        ctx.one_shot("roofline", |cmd| {
            timer.reset(ctx, cmd);
            timer.write(ctx, cmd, 0)?;
            pipeline.dispatch(ctx, cmd, &[Binding::Buffer(out)], &push, groups)?;
            timer.write(ctx, cmd, 1)?;
            ctx.transfer_to_host_barrier(cmd);
            Ok(())
        })?;
        let ns = timer.elapsed_ns(ctx, 0, 1)?;
        if run > 0 {
            run_ms.push(ns * 1e-6);
        }
    }
    let mut output = out.read::<[f32; 4]>()?;
    output.truncate(INVOCATIONS as usize);
    check_output(&output)?;
    let flops_per_dispatch = FLOPS_PER_INVOCATION * u64::from(INVOCATIONS);
    let runs: Vec<f64> = run_ms
        .iter()
        .map(|&ms| flops_per_dispatch as f64 / (ms * 1e-3) * 1e-9)
        .collect();
    Ok(Roofline {
        gflops: super::metrics::Stats::of(&runs).median,
        runs,
        run_ms,
        flops_per_dispatch,
        invocations: INVOCATIONS,
        output,
    })
}

/// Compares every invocation's output with [`expected_output`]; it depends only on
/// `i mod 1024`, so 1024 CPU evaluations cover all invocations.
fn check_output(output: &[[f32; 4]]) -> Result<()> {
    if output.len() != INVOCATIONS as usize {
        return Err(Error::InvalidArgument(format!(
            "roofline: {} results for {INVOCATIONS} invocations",
            output.len()
        )));
    }
    let expected: Vec<[f32; 4]> = (0..1024).map(expected_output).collect();
    for (i, got) in output.iter().enumerate() {
        let want = expected[i & 1023];
        if *got != want {
            return Err(Error::InvalidArgument(format!(
                "roofline: invocation {i} wrote {got:?}, the FMA chains give {want:?}: \
                 the dispatch did not do the work it is credited with"
            )));
        }
    }
    Ok(())
}

/// Fraction of the measured peak a pass attained: (pixels × FLOPs per pixel) /
/// time, divided by the roofline's median FLOP/s. `pixels` are the pixels the pass
/// shaded (background pixels exit before any arithmetic); `gpu_ms` must be positive.
pub fn fraction_of_peak(
    gpu_ms: f64,
    pixels: u64,
    flops_per_pixel: f64,
    roofline: &Roofline,
) -> f64 {
    let flops_per_s = pixels as f64 * flops_per_pixel / (gpu_ms * 1e-3);
    flops_per_s / (roofline.gflops * 1e9)
}

// ---------------------------------------------------------------------------------
// The lookup ceilings, beside the FMA one.

/// The texture microbenchmark: trilinear `textureLod` on an RGBA32F mip chain.
pub const TEXTURE_SHADER: &str = "bench/roofline_texture.comp";
/// The memory microbenchmark: dependent storage-buffer reads at random addresses.
pub const MEMORY_SHADER: &str = "bench/roofline_memory.comp";
/// The independent-read memory microbenchmark: random reads whose addresses depend on
/// no read.
pub const MEMORY_RANDOM_SHADER: &str = "bench/roofline_memory_random.comp";
/// The transcendental microbenchmark: atan2, sqrt, inversesqrt, exp2, log2, sin, cos,
/// acos.
pub const TRANSCENDENTAL_SHADER: &str = "bench/roofline_transcendental.comp";
/// The integer microbenchmark: two uvec4 chains of PCG hash steps.
pub const INTEGER_SHADER: &str = "bench/roofline_integer.comp";
/// The integer benchmark's seed (any value: the host recomputes the chains).
const INTEGER_SEED: u32 = 0x9E37_79B9;
/// The storage-image load microbenchmark: `imageLoad`s of an RGBA32F image in the
/// G-buffer reads' pattern.
pub const IMAGE_LOAD_SHADER: &str = "bench/roofline_image_load.comp";
/// The storage-image store microbenchmark: `imageStore`s to an RGBA32F image in the
/// output's pattern.
pub const IMAGE_STORE_SHADER: &str = "bench/roofline_image_store.comp";
/// The invocation microbenchmark: one `imageStore` per invocation, 8×8 workgroups over
/// an [`IMAGE_SIZE`]² image, as the shading passes are dispatched.
pub const INVOCATION_SHADER: &str = "bench/roofline_invocation.comp";
/// The image benchmarks' image: LOOKUP_ITERATIONS 8×8 blocks per workgroup over
/// LOOKUP_INVOCATIONS / 64 workgroups cover it once, the suite's 1024² G-buffer.
pub const IMAGE_SIZE: u32 = 1024;
/// The image-load benchmark's texel value: every load returns it.
const IMAGE_TEXEL: [f32; 4] = [1.0, 2.0, 4.0, 8.0];
/// Trip count of each lookup microbenchmark's loop (`LOOKUPS`, `READS`,
/// `ITERATIONS` in the shaders; a test checks them against the IR).
pub const LOOKUP_ITERATIONS: u64 = 64;
/// Invocations per lookup dispatch.
pub const LOOKUP_INVOCATIONS: u32 = 16_384;
/// The texture benchmark's constant map (level 0; the chain down to 1×1 on the GPU):
/// the size of the shipped 1k maps.
pub const TEXTURE_SIZE: (u32, u32) = (1024, 512);
/// Its radiance: every trilinear read of a constant chain returns it.
const TEXTURE_RADIANCE: [f32; 3] = [1.0, 2.0, 4.0];
/// Floats in the independent-read benchmark's table: 2^19 = 2 MiB, about a 1k map's
/// CDFs.
pub const MEMORY_TABLE_LEN: u32 = 1 << 19;
/// Floats in the dependent-read benchmark's table: 2^10 = 4 KiB, one row's CDF of a
/// 1k map, the span a CDF bisection walks (a bisection reads within one row's CDF
/// or the marginal, never across the whole buffer).
pub const MEMORY_CHAIN_TABLE_LEN: u32 = 1 << 10;
/// The transcendental benchmark's first argument and step per iteration: arguments
/// stay in (0, 1), where every function of the mix is defined.
const TRANSCENDENTAL_X0: f32 = 0.1;
const TRANSCENDENTAL_STEP: f32 = 0.005;

/// One lookup microbenchmark's result.
#[derive(Clone, Debug)]
pub struct LookupRate {
    /// Its shader.
    pub shader: &'static str,
    /// Median rate, G operations/s, with the loop's own counted arithmetic taken out
    /// at the FMA rate (so the cost model's terms add up).
    pub g_per_s: f64,
    /// GPU time of each timed run, ms.
    pub run_ms: Vec<f64>,
    /// Operations of one loop iteration, counted from the IR.
    pub per_iteration: OpCounts,
}

/// The device's ceilings: the FMA roofline and the three lookup rates.
#[derive(Clone, Debug)]
pub struct Lookups {
    /// Trilinear texture reads at FIS's levels.
    pub texture: LookupRate,
    /// Texture reads at level 0.
    pub texture_lod0: LookupRate,
    /// Dependent buffer reads.
    pub memory: LookupRate,
    /// Independent random storage-buffer reads.
    pub memory_random: LookupRate,
    /// Transcendental calls.
    pub transcendental: LookupRate,
    /// 32-bit integer operations.
    pub integer: LookupRate,
    /// Storage-image loads (RGBA32F).
    pub image_load: LookupRate,
    /// Storage-image stores (RGBA32F).
    pub image_store: LookupRate,
    /// Invocations of a pass-shaped dispatch, their one store taken out.
    pub invocation: LookupRate,
}

impl Lookups {
    /// The ceilings the frame plan's cost model uses ([`crate::plan::cost`]).
    pub fn ceilings(&self, roofline: &Roofline, device: &str) -> crate::plan::cost::Ceilings {
        crate::plan::cost::Ceilings {
            device: device.to_string(),
            date: super::harness::utc_now(),
            gflops: roofline.gflops,
            transcendental_g: self.transcendental.g_per_s,
            integer_g: self.integer.g_per_s,
            texture_g: self.texture.g_per_s,
            texture0_g: self.texture_lod0.g_per_s,
            memory_g: self.memory.g_per_s,
            memory_random_g: self.memory_random.g_per_s,
            image_load_g: self.image_load.g_per_s,
            image_store_g: self.image_store.g_per_s,
            invocation_g: self.invocation.g_per_s,
            calibration: 1.0,
        }
    }

    /// As `results.json` stores them.
    pub fn to_json(&self) -> serde_json::Value {
        let one = |r: &LookupRate| {
            serde_json::json!({
                "shader": r.shader,
                "g_per_s": r.g_per_s,
                "runs_ms": r.run_ms,
                "per_iteration": r.per_iteration,
            })
        };
        serde_json::json!({
            "texture": one(&self.texture),
            "texture_lod0": one(&self.texture_lod0),
            "memory": one(&self.memory),
            "memory_random": one(&self.memory_random),
            "transcendental": one(&self.transcendental),
            "integer": one(&self.integer),
            "image_load": one(&self.image_load),
            "image_store": one(&self.image_store),
            "invocation": one(&self.invocation),
        })
    }
}

/// Measures the lookup and integer ceilings (one warm-up, then the median of [`RUNS`]
/// timed dispatches each), with `roofline` (the same run's) to take each loop's own
/// arithmetic out. The integer rate is measured first, so the others' own integer
/// work (indices, loop counters, hashes) comes off their time at it. Fails when a
/// benchmark's output shows it skipped work.
pub fn measure_lookups(ctx: &Context, roofline: &Roofline) -> Result<Lookups> {
    let integer = measure_integer(ctx, roofline)?;
    let rates = OverheadRates {
        gflops: roofline.gflops,
        integer_g: integer.g_per_s,
    };
    // The invocation benchmark takes its one store off at the store rate.
    let image_store = measure_image_store(ctx, &rates)?;
    Ok(Lookups {
        texture: measure_texture(ctx, &rates, 2.5, 1.0)?,
        texture_lod0: measure_texture(ctx, &rates, 0.0, 0.0)?,
        memory: measure_memory(ctx, &rates, MEMORY_SHADER, MEMORY_CHAIN_TABLE_LEN)?,
        memory_random: measure_memory(ctx, &rates, MEMORY_RANDOM_SHADER, MEMORY_TABLE_LEN)?,
        transcendental: measure_transcendental(ctx, &rates)?,
        integer,
        image_load: measure_image_load(ctx, &rates)?,
        invocation: measure_invocation(ctx, &rates, image_store.g_per_s)?,
        image_store,
    })
}

/// The rates at which a microbenchmark's own counted loop work comes off its time.
struct OverheadRates {
    /// FMA-rate arithmetic, GFLOP/s.
    gflops: f64,
    /// Integer operations, G/s; infinite for the integer benchmark itself, whose
    /// integer work is what it measures.
    integer_g: f64,
}

/// Runs `shader` over [`LOOKUP_INVOCATIONS`] with `slots` after slot 0 (the
/// results), checks the results with `check`, and turns the median time into a rate
/// of `what` per second (the counted in-loop operation `count` picks).
fn lookup_rate(
    ctx: &Context,
    rates: &OverheadRates,
    shader: &'static str,
    slots: &[(BindingKind, Binding)],
    push: &[u8],
    count: fn(&OpCounts) -> f64,
    check: &dyn Fn(&[[f32; 4]]) -> Result<()>,
) -> Result<LookupRate> {
    let ops = pass_ops(shader, &Variant::default())?;
    let per_iteration = ops.in_loops;
    let mut all_kinds = vec![BindingKind::StorageBuffer];
    all_kinds.extend(slots.iter().map(|(k, _)| *k));
    let pipeline = load_pipeline(
        ctx,
        shader,
        &Variant::default(),
        &all_kinds,
        push.len() as u32,
    )?;
    let out = match Buffer::new(
        ctx,
        u64::from(LOOKUP_INVOCATIONS) * 16,
        raw::BufferUsageFlags::STORAGE_BUFFER,
        MemoryLocation::GpuToCpu,
        "roofline.lookup_results",
    ) {
        Ok(b) => b,
        Err(e) => {
            pipeline.destroy(ctx);
            return Err(e);
        }
    };
    let result = (|| {
        let mut all = vec![Binding::Buffer(&out)];
        all.extend(slots.iter().map(|(_, b)| *b));
        let groups = [LOOKUP_INVOCATIONS.div_ceil(64), 1, 1];
        let run_ms = time_dispatches(ctx, &pipeline, &all, push, groups)?;
        let mut output = out.read::<[f32; 4]>()?;
        output.truncate(LOOKUP_INVOCATIONS as usize);
        check(&output)?;
        let median_s = super::metrics::Stats::of(&run_ms).median * 1e-3;
        let iterations = f64::from(LOOKUP_INVOCATIONS) * LOOKUP_ITERATIONS as f64;
        // The loop's counted arithmetic (at the FMA rate) and integer work (at the
        // integer rate) come off the time, floored at a tenth of it so a benchmark
        // dominated by its overhead cannot divide by zero.
        let overhead_s = iterations
            * (per_iteration.arith / rates.gflops + per_iteration.int_ops / rates.integer_g)
            * 1e-9;
        let own_s = (median_s - overhead_s).max(0.1 * median_s);
        Ok(LookupRate {
            shader,
            g_per_s: iterations * count(&per_iteration) / own_s * 1e-9,
            run_ms,
            per_iteration,
        })
    })();
    out.destroy(ctx);
    pipeline.destroy(ctx);
    result
}

/// One warm-up and [`RUNS`] timed dispatches of `groups` workgroups; the GPU time of
/// each timed one, ms.
fn time_dispatches(
    ctx: &Context,
    pipeline: &ComputePipeline,
    bindings: &[Binding],
    push: &[u8],
    groups: [u32; 3],
) -> Result<Vec<f64>> {
    let timer = GpuTimer::new(ctx, 2, "roofline.lookup_timer")?;
    let result = (|| {
        let mut run_ms = Vec::with_capacity(RUNS);
        for run in 0..=RUNS {
            ctx.one_shot("roofline.lookup", |cmd| {
                timer.reset(ctx, cmd);
                timer.write(ctx, cmd, 0)?;
                pipeline.dispatch(ctx, cmd, bindings, push, groups)?;
                timer.write(ctx, cmd, 1)?;
                ctx.transfer_to_host_barrier(cmd);
                Ok(())
            })?;
            let ns = timer.elapsed_ns(ctx, 0, 1)?;
            if run > 0 {
                run_ms.push(ns * 1e-6);
            }
        }
        Ok(run_ms)
    })();
    timer.destroy(ctx);
    result
}

fn skipped(shader: &str, i: usize, got: [f32; 4], want: [f32; 4]) -> Error {
    Error::InvalidArgument(format!(
        "roofline: {shader} invocation {i} wrote {got:?}, expected {want:?}: \
         the dispatch did not do the work it is credited with"
    ))
}

/// Reads at levels `lod0 + lod_step · (k mod 4)`.
fn measure_texture(
    ctx: &Context,
    rates: &OverheadRates,
    lod0: f32,
    lod_step: f32,
) -> Result<LookupRate> {
    let map = crate::env::EnvMap::constant(TEXTURE_RADIANCE, TEXTURE_SIZE.0, TEXTURE_SIZE.1)?;
    let gpu = crate::env::GpuEnvMap::upload(ctx, &map)?;
    let mut push = Vec::with_capacity(20);
    // Irrational steps scatter the reads; levels 2.5..5.5 are FIS's range at N = 40.
    for v in [0.381_966_f32, 0.245_122, lod0, lod_step] {
        push.extend_from_slice(&v.to_le_bytes());
    }
    push.extend_from_slice(&LOOKUP_INVOCATIONS.to_le_bytes());
    let n = LOOKUP_ITERATIONS as f32;
    let want = [
        n * TEXTURE_RADIANCE[0],
        n * TEXTURE_RADIANCE[1],
        n * TEXTURE_RADIANCE[2],
        n,
    ];
    let check = |out: &[[f32; 4]]| {
        for (i, got) in out.iter().enumerate() {
            // The GPU-built chain of a constant map is constant to f32 rounding.
            if (0..4).any(|c| (got[c] - want[c]).abs() > 1e-4 * want[c]) {
                return Err(skipped(TEXTURE_SHADER, i, *got, want));
            }
        }
        Ok(())
    };
    let r = lookup_rate(
        ctx,
        rates,
        TEXTURE_SHADER,
        &[
            (BindingKind::SampledImage, Binding::SampledImage(&gpu.image)),
            (BindingKind::Sampler, Binding::Sampler(&gpu.sampler)),
        ],
        &push,
        |o| o.texture_samples,
        &check,
    );
    gpu.destroy(ctx);
    r
}

/// The dependent (`MEMORY_SHADER`) or independent (`MEMORY_RANDOM_SHADER`) reads
/// over a table of `len` floats (a power of two) of ones: the same check.
fn measure_memory(
    ctx: &Context,
    rates: &OverheadRates,
    shader: &'static str,
    len: u32,
) -> Result<LookupRate> {
    let table = Buffer::from_slice(
        ctx,
        &vec![1.0f32; len as usize],
        raw::BufferUsageFlags::STORAGE_BUFFER,
        "roofline.memory_table",
    )?;
    let mut push = Vec::with_capacity(8);
    push.extend_from_slice(&(len - 1).to_le_bytes());
    push.extend_from_slice(&LOOKUP_INVOCATIONS.to_le_bytes());
    let want = [LOOKUP_ITERATIONS as f32, 0.0, 0.0, 0.0];
    let check = |out: &[[f32; 4]]| {
        for (i, got) in out.iter().enumerate() {
            if *got != want {
                return Err(skipped(shader, i, *got, want));
            }
        }
        Ok(())
    };
    let r = lookup_rate(
        ctx,
        rates,
        shader,
        &[(BindingKind::StorageBuffer, Binding::Buffer(&table))],
        &push,
        |o| o.loads,
        &check,
    );
    table.destroy(ctx);
    r
}

/// What invocation `i` of the transcendental benchmark must write, in f64.
pub fn transcendental_expected(i: u32) -> [f64; 4] {
    let mut x = f64::from(TRANSCENDENTAL_X0) + f64::from(i & 255) / 512.0;
    let mut acc = [0.0; 4];
    for _ in 0..LOOKUP_ITERATIONS {
        acc[0] += x.atan2(1.0 - x);
        acc[1] += x.sqrt() + 1.0 / x.sqrt();
        acc[2] += x.exp2() + x.log2();
        acc[3] += x.sin() + x.cos() + x.acos();
        x += f64::from(TRANSCENDENTAL_STEP);
    }
    acc
}

fn measure_transcendental(ctx: &Context, rates: &OverheadRates) -> Result<LookupRate> {
    let mut push = Vec::with_capacity(12);
    push.extend_from_slice(&TRANSCENDENTAL_X0.to_le_bytes());
    push.extend_from_slice(&TRANSCENDENTAL_STEP.to_le_bytes());
    push.extend_from_slice(&LOOKUP_INVOCATIONS.to_le_bytes());
    let check = |out: &[[f32; 4]]| {
        for (i, got) in out.iter().enumerate() {
            let want = transcendental_expected(i as u32);
            // 64 terms of f32 functions (a few ulp each, acos worse on lavapipe):
            // far below the size of one term, which a skipped call would remove.
            if (0..4).any(|c| (f64::from(got[c]) - want[c]).abs() > 1e-3 * want[c].abs().max(1.0)) {
                return Err(skipped(
                    TRANSCENDENTAL_SHADER,
                    i,
                    *got,
                    want.map(|v| v as f32),
                ));
            }
        }
        Ok(())
    };
    lookup_rate(
        ctx,
        rates,
        TRANSCENDENTAL_SHADER,
        &[],
        &push,
        |o| o.transcendental,
        &check,
    )
}

/// What invocation `i` of the integer benchmark must write: both chains in u32
/// wrapping arithmetic, as `shaders/bench/roofline_integer.comp` computes them.
pub fn integer_expected(i: u32) -> [f32; 4] {
    fn pcg(v: u32) -> u32 {
        let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
        let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
        (word >> 22) ^ word
    }
    let mul = [3u32, 5, 7, 11];
    std::array::from_fn(|c| {
        let mut x = i.wrapping_add(c as u32) ^ INTEGER_SEED;
        let mut y = i.wrapping_mul(mul[c]).wrapping_add(INTEGER_SEED);
        for k in 0..LOOKUP_ITERATIONS as u32 {
            x = pcg(x);
            y = pcg(y ^ k);
        }
        ((x ^ y) >> 8) as f32
    })
}

fn measure_integer(ctx: &Context, roofline: &Roofline) -> Result<LookupRate> {
    let mut push = Vec::with_capacity(8);
    push.extend_from_slice(&INTEGER_SEED.to_le_bytes());
    push.extend_from_slice(&LOOKUP_INVOCATIONS.to_le_bytes());
    let check = |out: &[[f32; 4]]| {
        for (i, got) in out.iter().enumerate() {
            let want = integer_expected(i as u32);
            if *got != want {
                return Err(skipped(INTEGER_SHADER, i, *got, want));
            }
        }
        Ok(())
    };
    let rates = OverheadRates {
        gflops: roofline.gflops,
        integer_g: f64::INFINITY,
    };
    lookup_rate(
        ctx,
        &rates,
        INTEGER_SHADER,
        &[],
        &push,
        |o| o.int_ops,
        &check,
    )
}

/// The G-buffer-sized RGBA32F storage image of the image benchmarks.
fn bench_image(ctx: &Context, name: &str) -> Result<crate::vk::Image> {
    crate::vk::Image::new_2d(
        ctx,
        IMAGE_SIZE,
        IMAGE_SIZE,
        raw::Format::R32G32B32A32_SFLOAT,
        name,
    )
}

fn measure_image_load(ctx: &Context, rates: &OverheadRates) -> Result<LookupRate> {
    let image = bench_image(ctx, "roofline.image_load")?;
    let texels = (IMAGE_SIZE * IMAGE_SIZE) as usize;
    let fill: Vec<f32> = IMAGE_TEXEL
        .iter()
        .copied()
        .cycle()
        .take(4 * texels)
        .collect();
    if let Err(e) = image.upload(ctx, bytemuck::cast_slice(&fill)) {
        image.destroy(ctx);
        return Err(e);
    }
    let push = LOOKUP_INVOCATIONS.to_le_bytes();
    let want = IMAGE_TEXEL.map(|v| v * LOOKUP_ITERATIONS as f32);
    let check = |out: &[[f32; 4]]| {
        for (i, got) in out.iter().enumerate() {
            if *got != want {
                return Err(skipped(IMAGE_LOAD_SHADER, i, *got, want));
            }
        }
        Ok(())
    };
    let r = lookup_rate(
        ctx,
        rates,
        IMAGE_LOAD_SHADER,
        &[(BindingKind::StorageImage, Binding::Image(&image))],
        &push,
        |o| o.image_loads,
        &check,
    );
    image.destroy(ctx);
    r
}

/// What the store benchmark leaves in texel (`x`, `y`): (block index, position in
/// the 128×128 grid, 1), see `shaders/bench/roofline_image_store.comp`.
pub fn image_store_expected(x: u32, y: u32) -> [f32; 4] {
    let block = x / 128 + 8 * (y / 128);
    [block as f32, (x % 128) as f32, (y % 128) as f32, 1.0]
}

fn measure_image_store(ctx: &Context, rates: &OverheadRates) -> Result<LookupRate> {
    let image = bench_image(ctx, "roofline.image_store")?;
    let result = (|| {
        image.clear(ctx)?;
        let push = LOOKUP_INVOCATIONS.to_le_bytes();
        let want = [LOOKUP_ITERATIONS as f32, 0.0, 0.0, 0.0];
        let check = |out: &[[f32; 4]]| {
            for (i, got) in out.iter().enumerate() {
                if *got != want {
                    return Err(skipped(IMAGE_STORE_SHADER, i, *got, want));
                }
            }
            Ok(())
        };
        let r = lookup_rate(
            ctx,
            rates,
            IMAGE_STORE_SHADER,
            &[(BindingKind::StorageImage, Binding::Image(&image))],
            &push,
            |o| o.image_stores,
            &check,
        )?;
        // Every texel holds what its one store wrote (the image was cleared first).
        check_texels(ctx, &image, IMAGE_STORE_SHADER, image_store_expected)?;
        Ok(r)
    })();
    image.destroy(ctx);
    result
}

/// Reads `image` (an [`IMAGE_SIZE`]² benchmark image) back and checks that texel (x, y)
/// holds `expected(x, y)`: every store `shader` is credited with was made.
fn check_texels(
    ctx: &Context,
    image: &crate::vk::Image,
    shader: &str,
    expected: fn(u32, u32) -> [f32; 4],
) -> Result<()> {
    let texels: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&image.download(ctx)?);
    if texels.len() != (IMAGE_SIZE * IMAGE_SIZE) as usize {
        return Err(Error::InvalidArgument(format!(
            "roofline: {} texels read back from {shader}'s image",
            texels.len()
        )));
    }
    for (k, got) in texels.iter().enumerate() {
        let want = expected(k as u32 % IMAGE_SIZE, k as u32 / IMAGE_SIZE);
        if *got != want {
            return Err(skipped(shader, k, *got, want));
        }
    }
    Ok(())
}

/// What the invocation benchmark leaves in texel (`x`, `y`): (x, y, its 8×8 workgroup's
/// index, 1), see `shaders/bench/roofline_invocation.comp`.
pub fn invocation_expected(x: u32, y: u32) -> [f32; 4] {
    let group = x / 8 + (y / 8) * (IMAGE_SIZE / 8);
    [x as f32, y as f32, group as f32, 1.0]
}

/// Invocations per second of [`INVOCATION_SHADER`] with their one store (at
/// `image_store_g`) and their counted arithmetic and integer work taken out: the launch
/// cost of an invocation (floored, like the others, at a tenth of the time).
fn measure_invocation(
    ctx: &Context,
    rates: &OverheadRates,
    image_store_g: f64,
) -> Result<LookupRate> {
    let ops = pass_ops(INVOCATION_SHADER, &Variant::default())?;
    let per_invocation = ops.fixed;
    let pipeline = load_pipeline(
        ctx,
        INVOCATION_SHADER,
        &Variant::default(),
        &[BindingKind::StorageImage],
        0,
    )?;
    let image = match bench_image(ctx, "roofline.invocation") {
        Ok(i) => i,
        Err(e) => {
            pipeline.destroy(ctx);
            return Err(e);
        }
    };
    let result = (|| {
        image.clear(ctx)?;
        let side = IMAGE_SIZE / 8;
        let run_ms = time_dispatches(
            ctx,
            &pipeline,
            &[Binding::Image(&image)],
            &[],
            [side, side, 1],
        )?;
        check_texels(ctx, &image, INVOCATION_SHADER, invocation_expected)?;
        let invocations = f64::from(IMAGE_SIZE * IMAGE_SIZE);
        let median_s = super::metrics::Stats::of(&run_ms).median * 1e-3;
        let work_s = invocations
            * (per_invocation.image_stores / image_store_g
                + per_invocation.arith / rates.gflops
                + per_invocation.int_ops / rates.integer_g)
            * 1e-9;
        let own_s = (median_s - work_s).max(0.1 * median_s);
        Ok(LookupRate {
            shader: INVOCATION_SHADER,
            g_per_s: invocations / own_s * 1e-9,
            run_ms,
            per_iteration: per_invocation,
        })
    })();
    image.destroy(ctx);
    pipeline.destroy(ctx);
    result
}

/// Modelled FLOPs per pixel of an environment strategy with `samples` samples and
/// the pass specialized to `brdf`: fixed + samples × in-loop counts from
/// [`pass_ops`]. `prefiltered` has no sample loop (its tables are built once per map
/// and not counted). For `grid`, rows × cols ≤ samples directions are taken; this
/// uses samples, an upper bound.
pub fn flops_per_pixel(strategy: Strategy, samples: u32, brdf: BrdfKind) -> Result<f64> {
    let variant =
        strategy.specialize(Variant::default().with(shader::BRDF_CONSTANT_ID, brdf as u32));
    let ops = pass_ops(strategy.shader(), &variant)?;
    Ok(ops.fixed.flops() + f64::from(samples) * ops.in_loops.flops())
}
