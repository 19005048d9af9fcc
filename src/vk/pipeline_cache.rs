//! The driver's pipeline cache, kept on disk between runs so that a second run does
//! not pay the driver's shader compilation again (on lavapipe, LLVM's).
//!
//! The file is `<dir>/<vendor>-<device>-<pipelineCacheUUID>.bin` (by default
//! `dir` = [`crate::cache::cache_dir`]`/pipelines`), written by
//! [`Context::save_pipeline_cache`](super::Context::save_pipeline_cache) and when the
//! context is dropped. It is safe to delete at any time. Data whose header does not
//! name this device and driver (Vulkan spec, "Pipeline Cache Header") is not handed to
//! the driver; a file that cannot be read starts an empty cache. Either way the cache
//! only ever makes pipeline creation faster, never different.

use std::path::{Path, PathBuf};

use ash::vk;

use crate::{Error, Result};

/// A `VkPipelineCache` and where it is saved.
pub(crate) struct PipelineCache {
    pub(crate) raw: vk::PipelineCache,
    path: Option<PathBuf>,
    /// Bytes of initial data handed to the driver (0: a cold cache).
    pub(crate) loaded_bytes: usize,
}

/// The cache file of a device in `dir`.
pub(crate) fn file_name(dir: &Path, props: &vk::PhysicalDeviceProperties) -> PathBuf {
    let uuid: String = props
        .pipeline_cache_uuid
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    dir.join(format!(
        "{:04x}-{:04x}-{uuid}.bin",
        props.vendor_id, props.device_id
    ))
}

/// Whether `data` starts with a version-one pipeline cache header of this device.
fn header_matches(data: &[u8], props: &vk::PhysicalDeviceProperties) -> bool {
    let word = |i: usize| {
        data.get(4 * i..4 * i + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    data.len() >= 32
        && word(0).is_some_and(|len| len >= 32)
        && word(1) == Some(vk::PipelineCacheHeaderVersion::ONE.as_raw() as u32)
        && word(2) == Some(props.vendor_id)
        && word(3) == Some(props.device_id)
        && data[16..32] == props.pipeline_cache_uuid
}

impl PipelineCache {
    /// Creates the cache, seeded from `path` when it holds data of this device. A
    /// driver that cannot create a cache gives a null one (pipelines compile without).
    pub(crate) fn new(
        device: &ash::Device,
        props: &vk::PhysicalDeviceProperties,
        path: Option<PathBuf>,
    ) -> PipelineCache {
        let data = path
            .as_deref()
            .and_then(|p| std::fs::read(p).ok())
            .filter(|d| header_matches(d, props))
            .unwrap_or_default();
        let info = vk::PipelineCacheCreateInfo::default().initial_data(&data);
        // SAFETY: valid device; `data` is empty or carries this device's header.
        match unsafe { device.create_pipeline_cache(&info, None) } {
            Ok(raw) => PipelineCache {
                raw,
                path,
                loaded_bytes: data.len(),
            },
            Err(e) => {
                eprintln!("burnish: warning: no pipeline cache ({e}); pipelines compile without");
                PipelineCache {
                    raw: vk::PipelineCache::null(),
                    path: None,
                    loaded_bytes: 0,
                }
            }
        }
    }

    /// Where the cache is saved, if anywhere.
    pub(crate) fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// Writes the cache's data to its file (atomically: a temporary file, renamed).
    pub(crate) fn save(&self, device: &ash::Device) -> Result<()> {
        let Some(path) = &self.path else {
            return Ok(());
        };
        if self.raw == vk::PipelineCache::null() {
            return Ok(());
        }
        // SAFETY: valid device and cache, not in use by another thread's creation
        // (the context creates pipelines through `&self` but the driver synchronizes
        // access to a pipeline cache internally, as the spec requires).
        let data = unsafe { device.get_pipeline_cache_data(self.raw) }
            .map_err(|result| crate::error::vk_error("vkGetPipelineCacheData", result))?;
        let io = |e: std::io::Error| Error::Io {
            path: path.clone(),
            source: e,
        };
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let tmp = path.with_extension(format!("tmp{}", std::process::id()));
        std::fs::write(&tmp, &data).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// Destroys the cache (the device must be idle).
    pub(crate) fn destroy(&self, device: &ash::Device) {
        if self.raw != vk::PipelineCache::null() {
            // SAFETY: valid device; no pipeline creation is in flight.
            unsafe { device.destroy_pipeline_cache(self.raw, None) };
        }
    }
}
