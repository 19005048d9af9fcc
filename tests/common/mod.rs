//! Shared test support: a Vulkan context whose validation canary is checked when
//! it goes out of scope, deterministic random numbers, and error metrics.
#![allow(dead_code)]

use std::ops::Deref;

use burnish::vk::{Context, ContextOptions};

/// [`ContextOptions::for_tests`] on the device `BURNISH_DEVICE` names, if set.
pub fn test_options() -> ContextOptions {
    ContextOptions {
        device_filter: std::env::var("BURNISH_DEVICE")
            .ok()
            .filter(|s| !s.trim().is_empty()),
        ..ContextOptions::for_tests()
    }
}

/// A context for one test. On drop (unless the test is already failing) it asserts
/// that the validation layer reported nothing and that every resource was destroyed.
pub struct Gpu {
    ctx: Option<Context>,
}

impl Gpu {
    /// Creates the context with validation on (required when `CI` is set).
    pub fn new() -> Gpu {
        let ctx = Context::new(&test_options()).unwrap_or_else(|e| panic!("{e}"));
        if !ctx.validation_enabled() {
            eprintln!(
                "warning: VK_LAYER_KHRONOS_validation not installed; validation canary inactive"
            );
        }
        Gpu { ctx: Some(ctx) }
    }
}

impl Deref for Gpu {
    type Target = Context;
    fn deref(&self) -> &Context {
        self.ctx.as_ref().expect("context present until drop")
    }
}

impl Drop for Gpu {
    fn drop(&mut self) {
        let Some(ctx) = self.ctx.take() else { return };
        if std::thread::panicking() {
            return;
        }
        let messages = ctx.validation_messages();
        let live = ctx.live_resources();
        drop(ctx);
        assert!(
            messages.is_empty(),
            "validation messages:\n{}",
            messages.join("\n")
        );
        assert_eq!(live, 0, "{live} Vulkan resources were not destroyed");
    }
}

/// SplitMix64: small, deterministic, good enough for test inputs.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    /// Log-uniform in [a, b].
    pub fn log_range(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.uniform()).exp()
    }
}

/// Writes an RGBA32F frame as EXR under target/test-artifacts/ (for failing golden
/// comparisons) and returns the path.
pub fn write_artifact(
    name: &str,
    width: u32,
    height: u32,
    pixels: &[[f32; 4]],
) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("artifacts");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.exr"));
    let frame = burnish::render::Frame {
        width,
        height,
        pixels: pixels.to_vec(),
        shading_ns: 0.0,
    };
    burnish::output::write_exr(&path, &frame).unwrap();
    path
}

/// The sun-dominated map the environment tests share: a 128×64 sky of radiance
/// (0.02, 0.03, 0.05) with a 0.01 rad sun of 6.8e4 (the peak of chinese_garden_1k.hdr)
/// towards (0.3, 0.8, 0.5) — a single texel.
pub fn sun_map() -> burnish::env::EnvMap {
    burnish::env::EnvMap::synthetic_sun().unwrap()
}

/// The path of a data file, or `None` (after printing SKIPPED) when it is absent and
/// not under CI. Panics when it is absent under CI.
pub fn data_file(name: &str) -> Option<std::path::PathBuf> {
    let root = std::env::var_os("BURNISH_DATA")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data")
        });
    let path = root.join("env").join(name);
    if path.is_file() {
        return Some(path);
    }
    let msg = format!(
        "{} not found (set BURNISH_DATA to the directory holding env/)",
        path.display()
    );
    if burnish::vk::on_ci() {
        panic!("CI is set but test data is missing: {msg}");
    }
    eprintln!("SKIPPED: {msg}");
    None
}
