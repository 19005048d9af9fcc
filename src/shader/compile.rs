//! naga: GLSL → validated IR → overrides resolved per variant → SPIR-V.

use std::collections::BTreeMap;

use naga::back::spv;
use naga::front::glsl;
use naga::valid::{Capabilities, ValidationFlags, Validator};

use super::preprocess::{self, Expanded};
use crate::{Error, Result};

/// A pipeline variant: values for a shader's specialization constants, by
/// `constant_id`. Constants not given keep the default written in the shader.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Variant {
    constants: BTreeMap<u32, u32>,
}

impl Variant {
    /// The default variant: every constant at its GLSL default.
    pub fn default_variant() -> Variant {
        Variant::default()
    }

    /// Sets `constant_id = id` to an unsigned value.
    pub fn with(mut self, id: u32, value: u32) -> Variant {
        self.constants.insert(id, value);
        self
    }

    /// The constants set in this variant.
    pub fn constants(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.constants.iter().map(|(k, v)| (*k, *v))
    }
}

/// The entry point every pass uses.
pub const ENTRY: &str = "main";

/// The pipeline stage of a shader file, by its extension: `.vert` vertex, `.frag`
/// fragment, anything else (`.comp`) compute.
pub fn stage_of(pass: &str) -> naga::ShaderStage {
    if pass.ends_with(".vert") {
        naga::ShaderStage::Vertex
    } else if pass.ends_with(".frag") {
        naga::ShaderStage::Fragment
    } else {
        naga::ShaderStage::Compute
    }
}

/// Compiles a pass (path relative to `shaders/`; its stage from [`stage_of`]) to SPIR-V words.
///
/// The output is deterministic (no debug info, fixed writer flags), so the
/// committed `spirv/` files can be compared byte for byte.
pub fn compile(pass: &str, variant: &Variant) -> Result<Vec<u32>> {
    let (module, info) = module(pass, variant)?;
    write_spirv(pass, &module, &info)
}

/// Parses and validates a pass (path relative to `shaders/`) and resolves the
/// variant's specialization constants: the naga IR that [`compile()`] writes as
/// SPIR-V (used e.g. to count a pass's arithmetic, `crate::bench::roofline`).
pub fn module(pass: &str, variant: &Variant) -> Result<(naga::Module, naga::valid::ModuleInfo)> {
    let src = preprocess::expand(pass)?;
    let module = glsl::Frontend::default()
        .parse(&glsl::Options::from(stage_of(pass)), &src.text)
        .map_err(|errs| {
            let msgs: Vec<String> = errs
                .errors
                .iter()
                .map(|e| {
                    let loc = e.meta.location(&src.text);
                    format!("{}: {}", src.origin(loc.line_number as usize), e.kind)
                })
                .collect();
            shader_error(pass, format!("GLSL parse failed:\n  {}", msgs.join("\n  ")))
        })?;
    let info = validator()
        .validate(&module)
        .map_err(|e| shader_error(pass, validation_message(&src, e.as_inner(), e.spans())))?;

    let constants: naga::back::PipelineConstants = variant
        .constants()
        .map(|(id, v)| (id.to_string(), v as f64))
        .collect();
    let (module, info) = naga::back::pipeline_constants::process_overrides(
        &module,
        &info,
        Some((stage_of(pass), ENTRY)),
        &constants,
    )
    .map_err(|e| {
        shader_error(
            pass,
            format!("resolving specialization constants {variant:?}: {e}"),
        )
    })?;
    Ok((module.into_owned(), info.into_owned()))
}

fn write_spirv(
    pass: &str,
    module: &naga::Module,
    info: &naga::valid::ModuleInfo,
) -> Result<Vec<u32>> {
    let options = spv::Options {
        // SPIR-V 1.3 is core in Vulkan 1.1; burnish targets Vulkan 1.2.
        lang_version: (1, 3),
        // Explicit flags: naga's default adds debug info in debug builds, which
        // would make `spirv/` differ between debug and release.
        flags: spv::WriterFlags::empty(),
        ..Default::default()
    };
    let pipeline = spv::PipelineOptions {
        shader_stage: stage_of(pass),
        entry_point: ENTRY.to_string(),
    };
    spv::write_vec(module, info, &options, Some(&pipeline))
        .map_err(|e| shader_error(pass, format!("SPIR-V generation failed: {e}")))
}

fn validator() -> Validator {
    Validator::new(ValidationFlags::all(), Capabilities::all())
}

fn validation_message<'a>(
    src: &Expanded,
    err: &dyn std::error::Error,
    spans: impl Iterator<Item = &'a (naga::Span, String)>,
) -> String {
    let mut msg = format!("naga validation failed: {err}");
    let mut source = err.source();
    while let Some(s) = source {
        msg.push_str(&format!(": {s}"));
        source = s.source();
    }
    for (span, label) in spans {
        if span.is_defined() {
            let loc = span.location(&src.text);
            msg.push_str(&format!(
                "\n  {}: {label}",
                src.origin(loc.line_number as usize)
            ));
        }
    }
    msg
}

fn shader_error(file: &str, message: String) -> Error {
    Error::Shader {
        file: file.to_string(),
        message,
    }
}

/// SPIR-V words as little-endian bytes (the on-disk `.spv` format).
pub fn words_to_bytes(words: &[u32]) -> Vec<u8> {
    words.iter().flat_map(|w| w.to_le_bytes()).collect()
}

/// Parses `.spv` bytes into words, checking the magic number.
pub fn bytes_to_words(bytes: &[u8]) -> Result<Vec<u32>> {
    if !bytes.len().is_multiple_of(4) || bytes.len() < 20 {
        return Err(Error::InvalidArgument(format!(
            "not a SPIR-V module: {} bytes",
            bytes.len()
        )));
    }
    let words: Vec<u32> = bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    if words[0] != 0x0723_0203 {
        return Err(Error::InvalidArgument(
            "not a SPIR-V module: bad magic number".into(),
        ));
    }
    Ok(words)
}
