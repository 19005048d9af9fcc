//! The on-disk caches: converged reference frames, factorizations
//! ([`crate::factor`]) and pipelines ([`crate::vk::ContextOptions::pipeline_cache_dir`]).
//!
//! Where they live is the application's choice, not the library's: the library reads
//! no environment variable, and keeps nothing on disk until [`set_cache_dir`] names a
//! directory (the command line names `$BURNISH_CACHE_DIR`, else
//! `$XDG_CACHE_HOME/burnish`, else `$HOME/.cache/burnish`).
//!
//! A reference costs minutes on lavapipe, so it is computed once per set of inputs and
//! kept as an EXR under [`cache_dir`]`/reference/<key>.exr`. The key is a 64-bit
//! FNV-1a hash of everything the frame depends on: the scene (geometry, camera,
//! materials, lights, size), the environment map's texels, the sample count, the
//! shader sources and the device name. Next to it, `<key>.stderr.exr` holds the
//! reference's own error estimate (per pixel and channel, the standard error of its
//! independent batches, [`crate::render::Renderer::render_reference_with_error`]).
//! The directory is safe to delete at any time.

use std::path::{Path, PathBuf};

use crate::render::Frame;
use crate::scene::Scene;
use crate::{Error, Result};

static CACHE_DIR: std::sync::RwLock<Option<PathBuf>> = std::sync::RwLock::new(None);

/// Sets the directory of the on-disk caches for this process (`None`: keep nothing on
/// disk, the default). One setting for the process, like a logger's: caches are
/// shared by everything that renders, and passing a path through every call that may
/// reach one would put it on the whole API.
pub fn set_cache_dir(dir: Option<PathBuf>) {
    *CACHE_DIR
        .write()
        .unwrap_or_else(std::sync::PoisonError::into_inner) = dir;
}

/// The directory set by [`set_cache_dir`], if any.
pub fn cache_dir() -> Option<PathBuf> {
    CACHE_DIR
        .read()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .clone()
}

pub use crate::hash::Fnv64;

/// The cache key of a reference frame.
pub fn reference_key(
    scene: &Scene,
    env_texels: &[[f32; 3]],
    env_size: (u32, u32),
    samples: u32,
    device: &str,
) -> u64 {
    let mut h = Fnv64::default();
    // The scene's Debug text covers every field with full float precision.
    h.write(format!("{scene:?}").as_bytes());
    // A factored BRDF's maps are not in the scene (src/brdf/factorized.rs): each
    // table's words, in the order the frame packs them (nothing for other scenes, so
    // their keys are unchanged).
    if scene
        .materials
        .iter()
        .any(|m| m.kind == crate::brdf::BrdfKind::Factorized)
    {
        if let Ok((words, _)) = crate::brdf::factorized::pack(&scene.materials) {
            h.write(bytemuck::cast_slice(&words));
        }
    }
    h.write(&env_size.0.to_le_bytes())
        .write(&env_size.1.to_le_bytes());
    h.write(bytemuck::cast_slice(env_texels));
    h.write(&samples.to_le_bytes());
    h.write(device.as_bytes());
    for (path, text) in crate::shader::sources::SHADERS {
        h.write(path.as_bytes()).write(text.as_bytes());
    }
    h.finish()
}

/// Path of the cached frame for `key` (`None` without a [`cache_dir`]).
pub fn reference_path(key: u64) -> Option<PathBuf> {
    Some(
        cache_dir()?
            .join("reference")
            .join(format!("{key:016x}.exr")),
    )
}

/// Path of the cached error estimate for `key` (`None` without a [`cache_dir`]).
pub fn stderr_path(key: u64) -> Option<PathBuf> {
    Some(
        cache_dir()?
            .join("reference")
            .join(format!("{key:016x}.stderr.exr")),
    )
}

fn load_exr(path: &Path, width: u32, height: u32) -> Option<Frame> {
    let img = image::open(path).ok()?.into_rgba32f();
    if img.dimensions() != (width, height) {
        return None;
    }
    Some(Frame {
        width,
        height,
        pixels: img.pixels().map(|p| p.0).collect(),
        shading_ns: 0.0,
    })
}

/// Loads a cached frame, if there is a readable one of the expected size.
pub fn load(key: u64, width: u32, height: u32) -> Option<Frame> {
    load_exr(&reference_path(key)?, width, height)
}

/// Loads a cached error estimate, if there is a readable one of the expected size.
pub fn load_stderr(key: u64, width: u32, height: u32) -> Option<Vec<[f32; 3]>> {
    load_exr(&stderr_path(key)?, width, height)
        .map(|f| f.pixels.iter().map(|p| [p[0], p[1], p[2]]).collect())
}

fn store_exr(path: Option<PathBuf>, frame: &Frame) -> Result<()> {
    let Some(path) = path else {
        return Ok(());
    };
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    crate::output::write_exr(&tmp, frame)?;
    std::fs::rename(&tmp, &path).map_err(|source| Error::Io { path, source })
}

/// Stores a frame under `key` (written to a temporary file, then renamed, so a
/// reader never sees half a file); nothing without a [`cache_dir`].
pub fn store(key: u64, frame: &Frame) -> Result<()> {
    store_exr(reference_path(key), frame)
}

/// Stores an error estimate of a `width`×`height` frame under `key`, as
/// [`store`] does.
pub fn store_stderr(key: u64, width: u32, height: u32, stderr: &[[f32; 3]]) -> Result<()> {
    let frame = Frame {
        width,
        height,
        pixels: stderr.iter().map(|e| [e[0], e[1], e[2], 1.0]).collect(),
        shading_ns: 0.0,
    };
    store_exr(stderr_path(key), &frame)
}

/// The batch size of a reference of `samples` pairs: at most 4,096, halved (while it
/// divides evenly) until there are at least 8 batches, so that the batch variance
/// gives an error estimate.
pub fn reference_batch(samples: u32) -> u32 {
    let mut batch = samples.clamp(1, 4096);
    while samples / batch < 8 && batch.is_multiple_of(2) {
        batch /= 2;
    }
    batch
}

/// Where [`reference()`] found its frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Origin {
    /// Read from the disk cache (the file is given).
    Cached,
    /// Rendered now, and stored for next time (a failure to store is reported on
    /// stderr, not returned: the frame is still good).
    Rendered,
}

/// The converged reference of `scene` under `map` (uploaded as `env`) with `samples`
/// MIS sample pairs per pixel, in batches of [`reference_batch`]: from the disk cache
/// when the same inputs were rendered before, else rendered and stored. It renders with
/// `renderer` if given (built with
/// [`Strategy::Reference`](crate::pass::environment::Strategy::Reference)), else with
/// one of its own, built only when the cache misses.
pub fn reference(
    ctx: &crate::vk::Context,
    renderer: Option<&crate::render::Renderer>,
    scene: &Scene,
    map: &crate::env::EnvMap,
    env: &crate::env::GpuEnvironment,
    samples: u32,
) -> Result<(Frame, Origin)> {
    reference_with_error(ctx, renderer, scene, map, env, samples).map(|(f, _, o)| (f, o))
}

/// [`reference()`] and its error estimate (per pixel and channel, the standard error
/// of the batch means; `None` for a single batch or a cache entry without one).
#[allow(clippy::type_complexity)]
pub fn reference_with_error(
    ctx: &crate::vk::Context,
    renderer: Option<&crate::render::Renderer>,
    scene: &Scene,
    map: &crate::env::EnvMap,
    env: &crate::env::GpuEnvironment,
    samples: u32,
) -> Result<(Frame, Option<Vec<[f32; 3]>>, Origin)> {
    reference_with_progress(ctx, renderer, scene, map, env, samples, &mut |_| {})
}

/// [`reference_with_error`], calling `progress(samples done)` after each batch when
/// the frame is rendered (not when it is read from the cache).
#[allow(clippy::type_complexity)]
pub fn reference_with_progress(
    ctx: &crate::vk::Context,
    renderer: Option<&crate::render::Renderer>,
    scene: &Scene,
    map: &crate::env::EnvMap,
    env: &crate::env::GpuEnvironment,
    samples: u32,
    progress: &mut dyn FnMut(u32),
) -> Result<(Frame, Option<Vec<[f32; 3]>>, Origin)> {
    let key = reference_key(
        scene,
        map.texels(),
        (map.width(), map.height()),
        samples,
        ctx.device_name(),
    );
    if let Some(frame) = load(key, scene.width, scene.height) {
        let stderr = load_stderr(key, scene.width, scene.height);
        return Ok((frame, stderr, Origin::Cached));
    }
    let batch = reference_batch(samples);
    let rendered = match renderer {
        Some(r) => r.render_reference_with_progress(ctx, scene, env, samples, batch, progress),
        None => {
            let r = crate::render::Renderer::with_environment(
                ctx,
                crate::pass::environment::Strategy::Reference,
            )?;
            let rendered =
                r.render_reference_with_progress(ctx, scene, env, samples, batch, progress);
            r.destroy(ctx);
            rendered
        }
    };
    let (rendered, stderr) = rendered?;
    let frame = rendered.frame;
    // The error estimate first: a cached frame then comes with one.
    let stored = match &stderr {
        Some(e) => store_stderr(key, frame.width, frame.height, e),
        None => Ok(()),
    }
    .and_then(|()| store(key, &frame));
    if let Err(e) = stored {
        eprintln!("warning: could not cache the reference: {e}");
    }
    Ok((frame, stderr, Origin::Rendered))
}
