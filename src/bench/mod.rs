//! Benchmarks that measure what accuracy costs in time, on whatever device is present.
//!
//! `burnish bench [--suite quick|full|env|FILE.toml]` runs a [`suite::Suite`] through the
//! one harness ([`harness`], [`metrics`], [`report`], [`plot`]); `burnish bench env` is
//! the built-in `env` suite with its flags applied; `burnish bench factor` measures the
//! factored BRDFs ([`factor`]); `burnish bench gltf` a glTF scene's raster and shading
//! passes ([`gltf`]); `burnish bench embed` what the embedding API costs ([`embed`]).
//!
//! Times are GPU timestamps around the shading pass (G-buffer generation and
//! read-back excluded): the median of `runs` dispatches after one warm-up dispatch.
//! Errors are against the converged `reference` (MIS with the suite's
//! `reference_samples` per pixel, cached on disk, see [`crate::cache`]), over the
//! pixels the object covers; see [`metrics`].

pub mod embed;
pub mod factor;
pub mod gltf;
pub mod harness;
pub mod metrics;
pub mod plan;
pub mod plot;
pub mod report;
pub mod roofline;
pub mod suite;
