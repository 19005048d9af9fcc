//! BRDF tabulation on the GPU (`shaders/pass/brdf_eval.comp`): f(wi, wo) and the
//! sampling pdf(wo, wi) for a list of local-frame direction pairs, each with its own
//! material.

use super::{load_pipeline, run_table_pass};
use crate::brdf::Material;
use crate::gpu::GpuEvalQuery;
use crate::shader::Variant;
use crate::vk::{BindingKind, ComputePipeline, Context};
use crate::{Error, Result};

/// The shader file of this pass.
pub const SHADER: &str = "pass/brdf_eval.comp";

/// Queries, materials, results, the factored BRDF's table.
const BINDINGS: [BindingKind; 4] = [BindingKind::StorageBuffer; 4];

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
        let gpu_queries: Vec<GpuEvalQuery> = queries
            .iter()
            .map(|q| GpuEvalQuery {
                wi: [q.wi[0], q.wi[1], q.wi[2], 0.0],
                wo: [q.wo[0], q.wo[1], q.wo[2], 0.0],
                material: q.material,
                ..Default::default()
            })
            .collect();
        let material_count = materials.len() as u32;
        run_table_pass(
            ctx,
            &self.pipeline,
            "brdf_eval",
            &gpu_queries,
            materials,
            1,
            |count| bytemuck::bytes_of(&[count, material_count]).to_vec(),
        )
    }

    /// Destroys the pipeline.
    pub fn destroy(self, ctx: &Context) {
        self.pipeline.destroy(ctx);
    }
}
