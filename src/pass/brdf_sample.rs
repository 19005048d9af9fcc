//! BRDF importance sampling on the GPU (`shaders/pass/brdf_sample.comp`): for a list of
//! (wo, material, sequence index, seed) queries, the sampled wi, its pdf and weight
//! (conventions in [`crate::brdf`]). The uniform numbers come from
//! `shaders/include/sequence.glsl`, bit for bit those of [`crate::sampling::Sequence`],
//! or are given explicitly per query.

use super::{load_pipeline, run_table_pass};
use crate::brdf::Material;
use crate::gpu::GpuSampleQuery;
use crate::sampling::Sequence;
use crate::shader::Variant;
use crate::vk::{BindingKind, ComputePipeline, Context};
use crate::{Error, Result};

/// The shader file of this pass.
pub const SHADER: &str = "pass/brdf_sample.comp";

/// Queries, materials, results, the factored BRDF's table.
const BINDINGS: [BindingKind; 4] = [BindingKind::StorageBuffer; 4];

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
        let (kind, count, rotate, explicit) = match source {
            UniformSource::Sequence(s) => (s.kind as u32, s.count, s.rotate as u32, 0),
            UniformSource::Explicit => (0, 1, 0, 1),
        };
        let material_count = materials.len() as u32;
        let read = run_table_pass(
            ctx,
            &self.pipeline,
            "brdf_sample",
            &gpu_queries,
            materials,
            2,
            |n| bytemuck::bytes_of(&[n, material_count, kind, count, rotate, explicit]).to_vec(),
        )?;
        Ok(read
            .chunks_exact(2)
            .map(|v| GpuSample {
                wi: [v[0][0], v[0][1], v[0][2]],
                pdf: v[0][3],
                weight: [v[1][0], v[1][1], v[1][2]],
                ok: v[1][3] != 0.0,
            })
            .collect())
    }

    /// Destroys the pipeline.
    pub fn destroy(self, ctx: &Context) {
        self.pipeline.destroy(ctx);
    }
}
