//! BRDF importance sampling on the GPU (`shaders/pass/brdf_sample.comp`): for a list of
//! (wo, material, sequence index, seed) queries, the sampled wi, its pdf and weight
//! (conventions in [`crate::brdf`]). The uniform numbers come from
//! `shaders/include/sequence.glsl`, bit for bit those of [`crate::sampling::Sequence`],
//! or are given explicitly per query.

use super::load_pipeline;
use crate::brdf::Material;
use crate::gpu::{GpuMaterial, GpuSampleQuery};
use crate::sampling::Sequence;
use crate::shader::Variant;
use crate::vk::{raw, Binding, BindingKind, Buffer, ComputePipeline, Context, MemoryLocation};
use crate::{Error, Result};

/// The shader file of this pass.
pub const SHADER: &str = "pass/brdf_sample.comp";

/// Queries per dispatch: 64 per workgroup, well under 65535 workgroups.
const BATCH: usize = 1 << 20;

const BINDINGS: [BindingKind; 3] = [
    BindingKind::StorageBuffer,
    BindingKind::StorageBuffer,
    BindingKind::StorageBuffer,
];

/// One query in host form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleQuery {
    /// Outgoing direction, local frame.
    pub wo: [f32; 3],
    /// Index into the material list.
    pub material: u32,
    /// Sequence index.
    pub index: u32,
    /// Seed (hashed sequence, rotation).
    pub seed: u32,
    /// Explicit uniform numbers, used with [`UniformSource::Explicit`].
    pub u: [f32; 2],
}

/// Where the pass takes its uniform numbers from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum UniformSource {
    /// The sequence, at each query's index and seed.
    Sequence(Sequence),
    /// Each query's `u`.
    Explicit,
}

/// One GPU sample: wi, pdf, weight (rgb); `ok` false for a failed sample (then pdf
/// and weight are 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpuSample {
    /// Sampled direction (local frame).
    pub wi: [f32; 3],
    /// Solid-angle pdf.
    pub pdf: f32,
    /// f cos θi / pdf.
    pub weight: [f32; 3],
    /// Whether the sample succeeded.
    pub ok: bool,
}

/// The BRDF-sampling pipeline.
pub struct BrdfSamplePass {
    pipeline: ComputePipeline,
}

impl BrdfSamplePass {
    /// Compiles the pass.
    pub fn new(ctx: &Context) -> Result<BrdfSamplePass> {
        let pipeline = load_pipeline(ctx, SHADER, &Variant::default(), &BINDINGS, 24)?;
        Ok(BrdfSamplePass { pipeline })
    }

    /// Samples every query.
    pub fn sample(
        &self,
        ctx: &Context,
        queries: &[SampleQuery],
        materials: &[Material],
        source: UniformSource,
    ) -> Result<Vec<GpuSample>> {
        if queries.is_empty() {
            return Ok(Vec::new());
        }
        if let Some(q) = queries
            .iter()
            .find(|q| q.material as usize >= materials.len())
        {
            return Err(Error::InvalidArgument(format!(
                "query uses material {} but only {} are given",
                q.material,
                materials.len()
            )));
        }
        if let UniformSource::Sequence(s) = source {
            if s.count == 0 || s.count > 1 << 31 {
                return Err(Error::InvalidArgument(format!(
                    "sequence point count {} must be in 1..=2^31",
                    s.count
                )));
            }
        }
        let gpu_materials: Vec<GpuMaterial> = materials.iter().map(|m| m.to_gpu()).collect();
        let usage = raw::BufferUsageFlags::STORAGE_BUFFER;
        let mbuf = Buffer::from_slice(ctx, &gpu_materials, usage, "brdf_sample.materials")?;
        let mut results = Vec::with_capacity(queries.len());
        let mut status = Ok(());
        for batch in queries.chunks(BATCH) {
            status = self.sample_batch(
                ctx,
                batch,
                &mbuf,
                materials.len() as u32,
                source,
                &mut results,
            );
            if status.is_err() {
                break;
            }
        }
        mbuf.destroy(ctx);
        status.map(|_| results)
    }

    fn sample_batch(
        &self,
        ctx: &Context,
        queries: &[SampleQuery],
        materials: &Buffer,
        material_count: u32,
        source: UniformSource,
        results: &mut Vec<GpuSample>,
    ) -> Result<()> {
        let gpu_queries: Vec<GpuSampleQuery> = queries
            .iter()
            .map(|q| GpuSampleQuery {
                wo: [q.wo[0], q.wo[1], q.wo[2], 0.0],
                u: [q.u[0], q.u[1], 0.0, 0.0],
                material: q.material,
                index: q.index,
                seed: q.seed,
                pad0: 0,
            })
            .collect();
        let usage = raw::BufferUsageFlags::STORAGE_BUFFER;
        let qbuf = Buffer::from_slice(ctx, &gpu_queries, usage, "brdf_sample.queries")?;
        let out = match Buffer::new(
            ctx,
            (queries.len() * 32) as u64,
            usage,
            MemoryLocation::GpuToCpu,
            "brdf_sample.results",
        ) {
            Ok(b) => b,
            Err(e) => {
                qbuf.destroy(ctx);
                return Err(e);
            }
        };
        let (kind, count, rotate, explicit) = match source {
            UniformSource::Sequence(s) => (s.kind as u32, s.count, s.rotate as u32, 0),
            UniformSource::Explicit => (0, 1, 0, 1),
        };
        let push: [u32; 6] = [
            queries.len() as u32,
            material_count,
            kind,
            count,
            rotate,
            explicit,
        ];
        let read = ctx
            .one_shot("brdf_sample", |cmd| {
                let bindings = [
                    Binding::Buffer(&qbuf),
                    Binding::Buffer(materials),
                    Binding::Buffer(&out),
                ];
                let groups = [(queries.len() as u32).div_ceil(64), 1, 1];
                self.pipeline
                    .dispatch(ctx, cmd, &bindings, bytemuck::bytes_of(&push), groups)?;
                ctx.transfer_to_host_barrier(cmd);
                Ok(())
            })
            .and_then(|_| out.read::<[f32; 4]>());
        out.destroy(ctx);
        qbuf.destroy(ctx);
        let read = read?;
        results.extend(read.chunks_exact(2).take(queries.len()).map(|v| GpuSample {
            wi: [v[0][0], v[0][1], v[0][2]],
            pdf: v[0][3],
            weight: [v[1][0], v[1][1], v[1][2]],
            ok: v[1][3] != 0.0,
        }));
        Ok(())
    }

    /// Destroys the pipeline.
    pub fn destroy(self, ctx: &Context) {
        self.pipeline.destroy(ctx);
    }
}
