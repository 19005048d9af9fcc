//! An in-memory cache of compiled pipelines keyed by (shader, [`Variant`]): a variant
//! is compiled (naga) and created (driver) at most once per cache.

use std::cell::{Cell, Ref, RefCell};
use std::collections::HashMap;
use std::time::Duration;

use crate::hash::FnvBuild;
use crate::shader::{self, Variant};
use crate::vk::{BindingKind, ComputePipeline, Context};
use crate::Result;

/// Pipelines by (shader, variant), created on first use.
#[derive(Default)]
pub struct VariantCache {
    /// By shader, then variant: two levels so that a lookup borrows both keys and
    /// allocates nothing (recording a frame looks pipelines up).
    pipelines: RefCell<HashMap<String, HashMap<Variant, ComputePipeline, FnvBuild>, FnvBuild>>,
    compilations: Cell<usize>,
    creation_time: Cell<Duration>,
    compile_time: Cell<Duration>,
}

impl VariantCache {
    /// An empty cache.
    pub fn new() -> VariantCache {
        VariantCache::default()
    }

    /// Compiles `shader` (relative to `shaders/`) with `variant` and creates its
    /// pipeline, unless the cache already has it.
    pub fn ensure(
        &self,
        ctx: &Context,
        shader: &str,
        variant: &Variant,
        bindings: &[BindingKind],
        push_constant_size: u32,
    ) -> Result<()> {
        if self.contains(shader, variant) {
            return Ok(());
        }
        let started = std::time::Instant::now();
        let words = shader::compile(shader, variant)?;
        self.compile_time
            .set(self.compile_time.get() + started.elapsed());
        self.insert_spirv(ctx, shader, variant, &words, bindings, push_constant_size)
    }

    /// Creates a pipeline from given SPIR-V words and files it under (shader,
    /// variant), replacing nothing: an existing entry is kept. Counts as a compilation.
    pub fn insert_spirv(
        &self,
        ctx: &Context,
        shader: &str,
        variant: &Variant,
        words: &[u32],
        bindings: &[BindingKind],
        push_constant_size: u32,
    ) -> Result<()> {
        if self.contains(shader, variant) {
            return Ok(());
        }
        let pipeline = ComputePipeline::new(
            ctx,
            shader,
            words,
            shader::compile::ENTRY,
            bindings,
            push_constant_size,
            &[],
        )?;
        self.compilations.set(self.compilations.get() + 1);
        self.creation_time
            .set(self.creation_time.get() + pipeline.creation_time());
        self.pipelines
            .borrow_mut()
            .entry(shader.to_string())
            .or_default()
            .insert(variant.clone(), pipeline);
        Ok(())
    }

    /// Whether the cache has (shader, variant).
    pub fn contains(&self, shader: &str, variant: &Variant) -> bool {
        self.pipelines
            .borrow()
            .get(shader)
            .is_some_and(|m| m.contains_key(variant))
    }

    /// The cached pipeline of (shader, variant), if any.
    pub fn get(&self, shader: &str, variant: &Variant) -> Option<Ref<'_, ComputePipeline>> {
        Ref::filter_map(self.pipelines.borrow(), |m| {
            m.get(shader).and_then(|v| v.get(variant))
        })
        .ok()
    }

    /// How many pipelines this cache has compiled and created so far.
    pub fn compilations(&self) -> usize {
        self.compilations.get()
    }

    /// Driver time spent creating this cache's pipelines (see
    /// [`ComputePipeline::creation_time`]).
    pub fn creation_time(&self) -> Duration {
        self.creation_time.get()
    }

    /// Time naga spent compiling GLSL to SPIR-V for this cache.
    pub fn compile_time(&self) -> Duration {
        self.compile_time.get()
    }

    /// The cached (shader, variant) keys, sorted.
    pub fn keys(&self) -> Vec<(String, Variant)> {
        let mut k: Vec<_> = self
            .pipelines
            .borrow()
            .iter()
            .flat_map(|(s, m)| m.keys().map(move |v| (s.clone(), v.clone())))
            .collect();
        k.sort();
        k
    }

    /// Destroys every pipeline.
    pub fn destroy(self, ctx: &Context) {
        for (_, m) in self.pipelines.into_inner() {
            for (_, p) in m {
                p.destroy(ctx);
            }
        }
    }
}
