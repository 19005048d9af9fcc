//! One error type for the whole library. Every variant names what went wrong and,
//! where there is one, the thing it happened to (file, row, parameter, Vulkan call).

use std::path::PathBuf;

/// Result alias used throughout burnish.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can fail in burnish.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The Vulkan loader (libvulkan.so.1) could not be loaded.
    #[error(
        "no Vulkan loader found ({0}); install it with `sudo apt-get install libvulkan1 mesa-vulkan-drivers` \
         (mesa-vulkan-drivers provides lavapipe, a CPU Vulkan driver)"
    )]
    NoVulkanLoader(String),
    /// The loader works but no usable device (or none matching the device filter) exists.
    #[error("{0}; install a Vulkan driver, e.g. `sudo apt-get install mesa-vulkan-drivers` for lavapipe")]
    NoDevice(String),
    /// A Vulkan call returned an error code.
    #[error("Vulkan call {call} failed: {result}")]
    Vk {
        /// The Vulkan function (or short description) that failed.
        call: &'static str,
        /// The error code it returned.
        result: ash::vk::Result,
    },
    /// Device or host memory ran out: `VK_ERROR_OUT_OF_DEVICE_MEMORY` or
    /// `VK_ERROR_OUT_OF_HOST_MEMORY` from a Vulkan call or the allocator, an allocation
    /// beyond the context's memory budget ([`crate::vk::Context::set_memory_budget`]),
    /// or a request larger than any memory heap the resource may live in (refused
    /// before Vulkan sees it). Whatever the failed operation had created is destroyed,
    /// and the context stays usable: free something, or try a smaller frame.
    #[error("out of {memory} memory: {what}")]
    OutOfMemory {
        /// Which memory ran out.
        memory: MemoryKind,
        /// What was being created and, where known, how much it needed and what was left.
        what: String,
    },
    /// Device memory allocation failed for another reason than running out of memory.
    #[error("GPU memory allocation for '{name}' failed: {source}")]
    Alloc {
        /// Debug name of the resource being allocated.
        name: String,
        /// The allocator's error.
        source: gpu_allocator::AllocationError,
    },
    /// A shader failed to preprocess, parse, validate or compile.
    #[error("shader {file}: {message}")]
    Shader {
        /// Shader file (relative to `shaders/`).
        file: String,
        /// What went wrong, with line numbers where known.
        message: String,
    },
    /// A BRDF, parameter or option had a bad name or value.
    #[error("{0}")]
    InvalidArgument(String),
    /// A CSV input was malformed.
    #[error("{file}: row {row}: {message}")]
    Csv {
        /// The CSV file.
        file: PathBuf,
        /// 1-based row number, counting the header as row 1.
        row: usize,
        /// What is wrong with the row.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Encoding or decoding an image file failed.
    #[error("{path}: {source}")]
    Image {
        /// The image file.
        path: PathBuf,
        /// The codec's error.
        source: image::ImageError,
    },
    /// An environment map file decoded but is unusable (wrong format, no texels).
    #[error("environment map {path}: {message}")]
    EnvMap {
        /// The map file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// An external tool (glslangValidator, spirv-val) failed or is missing.
    #[error("{0}")]
    Tool(String),
    /// A glTF file is malformed, or uses something burnish cannot render.
    #[error("{path}: {json_path}: {message}")]
    Gltf {
        /// The .gltf or .glb file.
        path: PathBuf,
        /// Where in its JSON, e.g. `meshes[0].primitives[1].indices` (`(file)` for the
        /// file as a whole).
        json_path: String,
        /// What is wrong there.
        message: String,
    },
    /// A benchmark suite file is malformed or names something that does not exist.
    #[error("{path}:{line}: {message}")]
    Suite {
        /// The suite file (or `builtin:NAME`).
        path: PathBuf,
        /// 1-based line of the offending value.
        line: usize,
        /// What is wrong there.
        message: String,
    },
}

/// The memory an [`Error::OutOfMemory`] ran out of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MemoryKind {
    /// Device memory (`VK_ERROR_OUT_OF_DEVICE_MEMORY`, the allocator, the budget).
    Device,
    /// Host memory (`VK_ERROR_OUT_OF_HOST_MEMORY`).
    Host,
}

impl std::fmt::Display for MemoryKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            MemoryKind::Device => "device",
            MemoryKind::Host => "host",
        })
    }
}

/// Converts an `ash` error code into [`Error::Vk`] naming the call, or into
/// [`Error::OutOfMemory`] for the two out-of-memory codes, so a caller can tell running
/// out of memory from a bug by the error's type.
pub(crate) trait VkResultExt<T> {
    /// Attach the name of the Vulkan call that produced this result.
    fn vk(self, call: &'static str) -> Result<T>;
}

impl<T> VkResultExt<T> for std::result::Result<T, ash::vk::Result> {
    fn vk(self, call: &'static str) -> Result<T> {
        self.map_err(|result| vk_error(call, result))
    }
}

/// [`Error::OutOfMemory`] for the out-of-memory codes, else [`Error::Vk`].
pub(crate) fn vk_error(call: &'static str, result: ash::vk::Result) -> Error {
    let memory = match result {
        ash::vk::Result::ERROR_OUT_OF_DEVICE_MEMORY => MemoryKind::Device,
        ash::vk::Result::ERROR_OUT_OF_HOST_MEMORY => MemoryKind::Host,
        _ => return Error::Vk { call, result },
    };
    Error::OutOfMemory {
        memory,
        what: format!("{call} returned {result}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_memory_codes_become_typed_errors() {
        let host: Result<()> = Err(ash::vk::Result::ERROR_OUT_OF_HOST_MEMORY).vk("vkCreateImage");
        assert!(matches!(
            host,
            Err(Error::OutOfMemory { memory: MemoryKind::Host, ref what }) if what.contains("vkCreateImage")
        ));
        let device: Result<()> =
            Err(ash::vk::Result::ERROR_OUT_OF_DEVICE_MEMORY).vk("vkAllocateMemory");
        assert!(matches!(
            device,
            Err(Error::OutOfMemory {
                memory: MemoryKind::Device,
                ..
            })
        ));
        let other: Result<()> = Err(ash::vk::Result::ERROR_DEVICE_LOST).vk("vkQueueSubmit");
        assert!(matches!(
            other,
            Err(Error::Vk {
                call: "vkQueueSubmit",
                ..
            })
        ));
    }
}
