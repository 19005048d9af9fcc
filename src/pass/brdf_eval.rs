//! BRDF tabulation on the GPU (`shaders/pass/brdf_eval.comp`): f(wi, wo) and the
//! sampling pdf(wo, wi) for a list of local-frame direction pairs, each with its own
//! material.

use super::load_pipeline;
use crate::brdf::Material;
use crate::gpu::{GpuEvalQuery, GpuMaterial};
use crate::shader::Variant;
use crate::vk::{raw, Binding, BindingKind, Buffer, ComputePipeline, Context, MemoryLocation};
use crate::{Error, Result};

/// The shader file of this pass.
pub const SHADER: &str = "pass/brdf_eval.comp";

/// Queries per dispatch: 64 per workgroup, well under 65535 workgroups.
const BATCH: usize = 1 << 20;

const BINDINGS: [BindingKind; 3] = [
    BindingKind::StorageBuffer,
    BindingKind::StorageBuffer,
    BindingKind::StorageBuffer,
];

/// The BRDF-evaluation pipeline.
pub struct BrdfEvalPass {
    pipeline: ComputePipeline,
}

/// One query in host form: unit directions (rounded to f32 by the caller's choice)
/// and a material index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvalQuery {
    /// Incident direction, local frame.
    pub wi: [f32; 3],
    /// Outgoing direction, local frame.
    pub wo: [f32; 3],
    /// Index into the material list.
    pub material: u32,
}

impl BrdfEvalPass {
    /// Compiles the pass.
    pub fn new(ctx: &Context) -> Result<BrdfEvalPass> {
        let pipeline = load_pipeline(ctx, SHADER, &Variant::default(), &BINDINGS, 8)?;
        Ok(BrdfEvalPass { pipeline })
    }

    /// Evaluates every query; returns rgb f(wi, wo) per query.
    pub fn eval(
        &self,
        ctx: &Context,
        queries: &[EvalQuery],
        materials: &[Material],
    ) -> Result<Vec<[f32; 3]>> {
        Ok(self
            .eval_with_pdf(ctx, queries, materials)?
            .into_iter()
            .map(|v| [v[0], v[1], v[2]])
            .collect())
    }

    /// Evaluates every query; returns (f.rgb, pdf(wo, wi)) per query, the pdf being the
    /// solid-angle density of the material's importance sampler.
    pub fn eval_with_pdf(
        &self,
        ctx: &Context,
        queries: &[EvalQuery],
        materials: &[Material],
    ) -> Result<Vec<[f32; 4]>> {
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
        let gpu_materials: Vec<GpuMaterial> = materials.iter().map(|m| m.to_gpu()).collect();
        let usage = raw::BufferUsageFlags::STORAGE_BUFFER;
        let mbuf = Buffer::from_slice(ctx, &gpu_materials, usage, "brdf_eval.materials")?;
        let mut results = Vec::with_capacity(queries.len());
        let mut status = Ok(());
        // Batches keep the dispatch within the guaranteed 65535 workgroups.
        for batch in queries.chunks(BATCH) {
            status = self.eval_batch(ctx, batch, &mbuf, materials.len() as u32, &mut results);
            if status.is_err() {
                break;
            }
        }
        mbuf.destroy(ctx);
        status.map(|_| results)
    }

    fn eval_batch(
        &self,
        ctx: &Context,
        queries: &[EvalQuery],
        materials: &Buffer,
        material_count: u32,
        results: &mut Vec<[f32; 4]>,
    ) -> Result<()> {
        let gpu_queries: Vec<GpuEvalQuery> = queries
            .iter()
            .map(|q| GpuEvalQuery {
                wi: [q.wi[0], q.wi[1], q.wi[2], 0.0],
                wo: [q.wo[0], q.wo[1], q.wo[2], 0.0],
                material: q.material,
                ..Default::default()
            })
            .collect();
        let usage = raw::BufferUsageFlags::STORAGE_BUFFER;
        let qbuf = Buffer::from_slice(ctx, &gpu_queries, usage, "brdf_eval.queries")?;
        let out = match Buffer::new(
            ctx,
            (queries.len() * 16) as u64,
            usage,
            MemoryLocation::GpuToCpu,
            "brdf_eval.results",
        ) {
            Ok(b) => b,
            Err(e) => {
                qbuf.destroy(ctx);
                return Err(e);
            }
        };
        let push: [u32; 2] = [queries.len() as u32, material_count];
        let read = ctx
            .one_shot("brdf_eval", |cmd| {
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
        results.extend(read?.into_iter().take(queries.len()));
        Ok(())
    }

    /// Destroys the pipeline.
    pub fn destroy(self, ctx: &Context) {
        self.pipeline.destroy(ctx);
    }
}
