//! burnish: anisotropic BRDFs shading a G-buffer in Vulkan compute shaders.
//!
//! Data flows one way: [`scene`] → G-buffer ([`gbuffer`]) → shading passes ([`pass`])
//! → image ([`render`], [`output`]). The BRDF library lives in [`brdf`] (f64
//! references) and `shaders/brdf/` (GLSL), one file per model with matching names.
//! [`vk`] is the Vulkan layer (raw `ash`), [`shader`] the GLSL → SPIR-V compiler
//! (naga), [`gpu`] the struct layouts shared with the shaders.
//!
//! # Embedding burnish
//!
//! Inside another Vulkan renderer, burnish is one pass of the host's frame: a
//! [`vk::Context`] built on the host's device ([`vk::Context::from_external`]) and an
//! [`embed::ShadingPass`] created once and recorded into the host's command buffer
//! every frame, over the host's G-buffer and output images. The [`embed`] module is
//! the guide: frame flow, who owns what, the layout and synchronization contract,
//! frames in flight and a minimal listing; `examples/embed.rs` is a complete host.
//! The standalone [`render::Renderer`] (its own device, images and submissions, used
//! by the command line, the tests and the benchmarks) records through the same
//! executor ([`embed`]'s plan walker).
//!
//! The `cli` cargo feature (on by default) adds the command line ([`cli`]) and the
//! benchmark harness ([`mod@bench`]); `--no-default-features` builds the library alone.

#[cfg(feature = "cli")]
pub mod bench;
pub mod brdf;
pub mod cache;
#[cfg(feature = "cli")]
pub mod cli;
pub mod color;
pub mod embed;
pub mod env;
pub mod error;
pub mod factor;
pub mod gbuffer;
pub mod gpu;
pub mod hash;
pub mod names;
pub mod output;
pub mod pass;
pub mod plan;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod shader;
pub mod vk;

pub use error::{Error, Result};
