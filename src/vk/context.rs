//! The Vulkan instance, device, queue, allocator and command pool, plus the
//! validation-message log and live-resource counter the tests use as canaries.

use std::ffi::{c_void, CStr, CString};
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, Allocator, AllocatorCreateDesc};
use gpu_allocator::AllocationError;

use crate::error::{MemoryKind, VkResultExt};
use crate::{Error, Result};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Whether to enable the Khronos validation layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validation {
    /// Never enable it.
    Off,
    /// Enable it when `VK_LAYER_KHRONOS_validation` is installed; run without it otherwise.
    IfAvailable,
    /// Enable it, and fail [`Context::new`] with [`Error::Tool`] when it is not installed.
    Required,
}

/// How [`Context::new`] sets Vulkan up.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ContextOptions {
    /// Whether to enable the validation layer.
    pub validation: Validation,
    /// Case-insensitive substring the device name must contain; `None` takes the first
    /// usable device.
    pub device_filter: Option<String>,
    /// Directory of the on-disk pipeline cache (see [`Context::pipeline_cache_file`]);
    /// `None` keeps the cache in memory only.
    pub pipeline_cache_dir: Option<std::path::PathBuf>,
}

impl Default for ContextOptions {
    /// Validation is [`Validation::IfAvailable`] in debug builds and [`Validation::Off`]
    /// in release builds, the first usable device, and no on-disk pipeline cache. The
    /// library reads no environment variable: the command line maps `BURNISH_DEVICE`,
    /// `BURNISH_VALIDATION` and `BURNISH_PIPELINE_CACHE` onto these fields.
    fn default() -> Self {
        Self {
            validation: if cfg!(debug_assertions) {
                Validation::IfAvailable
            } else {
                Validation::Off
            },
            device_filter: None,
            pipeline_cache_dir: None,
        }
    }
}

impl ContextOptions {
    /// Options for tests: validation whenever the layer is installed, and mandatory on CI
    /// ([`on_ci`]) so that a CI image missing the layer fails loudly instead of silently
    /// testing less. No device filter (the tests set one from `BURNISH_DEVICE`) and no
    /// on-disk pipeline cache: tests stay hermetic.
    pub fn for_tests() -> Self {
        Self {
            validation: if on_ci() {
                Validation::Required
            } else {
                Validation::IfAvailable
            },
            device_filter: None,
            pipeline_cache_dir: None,
        }
    }
}

/// Whether this process runs under CI: env `CI` set to anything but empty, `0` or
/// `false` (`.ci/run` sets `CI=1`). The one place that decides it: under CI, tests that
/// would otherwise print SKIPPED (missing data, no Vulkan device, no validation layer)
/// fail instead.
pub fn on_ci() -> bool {
    std::env::var("CI")
        .map(|v| !v.is_empty() && v != "0" && !v.eq_ignore_ascii_case("false"))
        .unwrap_or(false)
}

/// The device extensions burnish needs; enable every one of them at `vkCreateDevice`
/// for a device given to [`Context::from_external`]. burnish needs no optional
/// device features beyond Vulkan 1.2 core (all its storage images have a format
/// qualifier, so no `shaderStorageImage*WithoutFormat`).
pub fn required_device_extensions() -> &'static [&'static CStr] {
    // Pipelines take their bindings as push descriptors: no descriptor pools or sets
    // to allocate, so recording a frame allocates nothing.
    &[ash::khr::push_descriptor::NAME]
}

/// Whether `physical` supports every extension of [`required_device_extensions`]
/// and Vulkan 1.2; the error names what is missing.
pub fn check_device_support(instance: &ash::Instance, physical: vk::PhysicalDevice) -> Result<()> {
    // SAFETY: `physical` was enumerated from `instance` (the caller's contract).
    let (props, exts) = unsafe {
        (
            instance.get_physical_device_properties(physical),
            instance
                .enumerate_device_extension_properties(physical)
                .vk("vkEnumerateDeviceExtensionProperties")?,
        )
    };
    let name = props
        .device_name_as_c_str()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    if props.api_version < vk::API_VERSION_1_2 {
        return Err(Error::NoDevice(format!(
            "{name} supports Vulkan {}.{}, burnish needs 1.2",
            vk::api_version_major(props.api_version),
            vk::api_version_minor(props.api_version)
        )));
    }
    let missing: Vec<String> = required_device_extensions()
        .iter()
        .filter(|req| {
            !exts
                .iter()
                .any(|e| e.extension_name_as_c_str() == Ok(**req))
        })
        .map(|req| req.to_string_lossy().into_owned())
        .collect();
    if !missing.is_empty() {
        return Err(Error::NoDevice(format!(
            "{name} lacks {}, which burnish requires",
            missing.join(", ")
        )));
    }
    Ok(())
}

/// The caller's Vulkan objects a [`Context::from_external`] context runs on. burnish
/// keeps clones of the ash handles (function tables) and destroys none of them.
#[derive(Clone)]
pub struct ExternalDevice {
    /// The loader entry the instance was created from.
    pub entry: ash::Entry,
    /// The caller's instance (Vulkan 1.2 or later).
    pub instance: ash::Instance,
    /// The physical device `device` was created on.
    pub physical_device: vk::PhysicalDevice,
    /// The caller's device, created with [`required_device_extensions`] enabled.
    pub device: ash::Device,
    /// Family of `queue`; it must support compute.
    pub queue_family: u32,
    /// The queue burnish's own uploads are submitted to (frames are submitted by the
    /// caller).
    pub queue: vk::Queue,
    /// The caller's allocator, for burnish to allocate from; `None` makes burnish
    /// create (and later destroy) its own.
    pub allocator: Option<Arc<Mutex<Allocator>>>,
    /// Whether to install a debug messenger recording validation messages into
    /// [`Context::validation_messages`]; only if the instance was created with
    /// `VK_EXT_debug_utils` enabled.
    pub capture_validation: bool,
    /// Directory of the on-disk pipeline cache; `None` keeps it in memory.
    pub pipeline_cache_dir: Option<std::path::PathBuf>,
}

/// Messages recorded by the debug messenger. Boxed so its address stays fixed while the
/// messenger holds a raw pointer to it.
type MessageLog = Mutex<Vec<String>>;

/// The Vulkan device burnish runs on, with everything needed to create resources and
/// submit work.
///
/// See the [module docs](crate::vk) for the lifetime rule: resources are destroyed
/// explicitly, before the `Context` is dropped.
pub struct Context {
    // Field order is irrelevant for destruction: `Drop` tears everything down explicitly.
    _entry: ash::Entry,
    instance: ash::Instance,
    debug_utils_instance: Option<ash::ext::debug_utils::Instance>,
    messenger: vk::DebugUtilsMessengerEXT,
    physical_device: vk::PhysicalDevice,
    device: ash::Device,
    debug_utils_device: Option<ash::ext::debug_utils::Device>,
    push_descriptor: ash::khr::push_descriptor::Device,
    queue_family: u32,
    queue: vk::Queue,
    /// Guards `queue` and `command_pool`, both of which Vulkan requires to be externally
    /// synchronised; without it a `&Context` shared between threads could race.
    submit_lock: Mutex<vk::CommandPool>,
    /// Shared with the caller for a [`Context::from_external`] context given one.
    allocator: ManuallyDrop<Arc<Mutex<Allocator>>>,
    /// Whether this context created (and so destroys) the instance and device; false
    /// for [`Context::from_external`].
    owns_device: bool,
    device_name: String,
    driver_info: String,
    limits: vk::PhysicalDeviceLimits,
    max_push_descriptors: u32,
    timestamp_valid_bits: u32,
    validation_enabled: bool,
    messages: Box<MessageLog>,
    live_resources: AtomicUsize,
    /// Bytes of device memory allocated through [`Context::allocate`] and not freed.
    memory_in_use: AtomicU64,
    /// [`Context::set_memory_budget`]; `u64::MAX` for none.
    memory_budget: AtomicU64,
    pipeline_cache: super::pipeline_cache::PipelineCache,
}

/// What starts each validation message echoed to stderr (followed by `[error]` or
/// `[warning]`): the command-line tests fail any run whose stderr holds it.
pub const VALIDATION_ECHO: &str = "burnish: vulkan ";

/// Records WARNING and ERROR messages into the context's log (and echoes them to stderr,
/// since a validation error is a bug someone should see even outside the tests).
///
/// # Safety
///
/// Only the Vulkan loader calls this, with the arguments the debug-utils spec defines and
/// the `user_data` pointer registered in [`Context::new`].
unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    let label = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        "error"
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        "warning"
    } else {
        return vk::FALSE;
    };
    // SAFETY: the layer passes a valid callback-data struct (or null, which we tolerate)
    // whose message, when non-null, is a NUL-terminated string valid for this call.
    let text = unsafe {
        data.as_ref()
            .filter(|d| !d.p_message.is_null())
            .map(|d| CStr::from_ptr(d.p_message).to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let line = format!("[{label}] {text}");
    eprintln!("{VALIDATION_ECHO}{line}");
    // SAFETY: `user_data` is the address of the `Box<MessageLog>` owned by the `Context`,
    // which outlives the messenger and the instance (it is freed only after both are
    // destroyed). Unwinding out of an `extern "system"` fn aborts, so a poisoned lock is
    // recovered rather than unwrapped.
    if let Some(log) = unsafe { (user_data as *const MessageLog).as_ref() } {
        log.lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push(line);
    }
    vk::FALSE
}

impl Context {
    /// Loads Vulkan, picks a device and creates the queue, allocator and command pool.
    ///
    /// Fails with [`Error::NoVulkanLoader`] when libvulkan cannot be loaded,
    /// [`Error::NoDevice`] when no device (or none matching the filter, or none with
    /// `VK_KHR_push_descriptor`) exists, and [`Error::Tool`] when validation is
    /// [`Validation::Required`] but the layer is not installed.
    pub fn new(opts: &ContextOptions) -> Result<Context> {
        // SAFETY: loading the system Vulkan loader runs its initialisation code; that is
        // the documented, intended use of `Entry::load`.
        let entry =
            unsafe { ash::Entry::load() }.map_err(|e| Error::NoVulkanLoader(e.to_string()))?;

        // SAFETY: plain global queries on a freshly loaded entry.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }
            .vk("vkEnumerateInstanceLayerProperties")?;
        let layer_present = layers
            .iter()
            .any(|l| l.layer_name_as_c_str() == Ok(VALIDATION_LAYER));
        let validation_enabled = match opts.validation {
            Validation::Off => false,
            Validation::IfAvailable => layer_present,
            Validation::Required if layer_present => true,
            Validation::Required => {
                return Err(Error::Tool(
                    "VK_LAYER_KHRONOS_validation is required (CI) but not installed: \
                     apt-get install vulkan-validationlayers"
                        .into(),
                ))
            }
        };

        // VK_EXT_debug_utils comes from the loader, a driver or the validation layer; it is
        // harmless without validation and gives objects names in tools like RenderDoc.
        let has_debug_utils = |layer: Option<&CStr>| -> Result<bool> {
            // SAFETY: global query; `layer` is a valid NUL-terminated name or None.
            let exts = unsafe { entry.enumerate_instance_extension_properties(layer) }
                .vk("vkEnumerateInstanceExtensionProperties")?;
            Ok(exts
                .iter()
                .any(|e| e.extension_name_as_c_str() == Ok(ash::ext::debug_utils::NAME)))
        };
        let debug_utils = has_debug_utils(None)?
            || (validation_enabled && has_debug_utils(Some(VALIDATION_LAYER))?);

        let messages: Box<MessageLog> = Box::default();
        let mut messenger_info = messenger_info(&messages);

        let app_info = vk::ApplicationInfo::default()
            .application_name(c"burnish")
            .application_version(0)
            .engine_name(c"burnish")
            .api_version(vk::API_VERSION_1_2);
        let layer_ptrs: Vec<*const i8> = if validation_enabled {
            vec![VALIDATION_LAYER.as_ptr()]
        } else {
            Vec::new()
        };
        let ext_ptrs: Vec<*const i8> = if debug_utils {
            vec![ash::ext::debug_utils::NAME.as_ptr()]
        } else {
            Vec::new()
        };
        let mut instance_info = vk::InstanceCreateInfo::default()
            .application_info(&app_info)
            .enabled_layer_names(&layer_ptrs)
            .enabled_extension_names(&ext_ptrs);
        if debug_utils {
            // Chained so that messages about instance creation/destruction are caught too.
            instance_info = instance_info.push_next(&mut messenger_info);
        }

        // SAFETY: all pointers in `instance_info` reference locals that outlive the call.
        let instance = match unsafe { entry.create_instance(&instance_info, None) } {
            Ok(i) => i,
            Err(vk::Result::ERROR_INCOMPATIBLE_DRIVER) => {
                return Err(Error::NoDevice("no Vulkan device found".into()))
            }
            Err(e) => return Err(crate::error::vk_error("vkCreateInstance", e)),
        };

        // From here on a partially built context must be torn down on error; `Partial`
        // does that in reverse order on drop unless it is disarmed.
        let mut partial = Partial {
            instance,
            debug_utils: None,
            messenger: vk::DebugUtilsMessengerEXT::null(),
            device: None,
            armed: true,
        };

        if debug_utils {
            let du = ash::ext::debug_utils::Instance::new(&entry, &partial.instance);
            // SAFETY: the extension is enabled on this instance; the user-data pointer is
            // valid until after the instance is destroyed (see `debug_callback`).
            partial.messenger = unsafe { du.create_debug_utils_messenger(&messenger_info, None) }
                .vk("vkCreateDebugUtilsMessengerEXT")?;
            partial.debug_utils = Some(du);
        }

        let chosen = pick_device(&partial.instance, opts.device_filter.as_deref())?;
        let instance = partial.instance.clone();

        let (props, driver_info, max_push_descriptors) =
            device_properties(&instance, chosen.physical);

        let priorities = [1.0_f32];
        let queue_infos = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(chosen.queue_family)
            .queue_priorities(&priorities)];
        let device_exts = [ash::khr::push_descriptor::NAME.as_ptr()];
        let device_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_infos)
            .enabled_extension_names(&device_exts);
        // SAFETY: the queue family and extension were checked by `pick_device`; pointers
        // reference locals that outlive the call.
        let device = unsafe { instance.create_device(chosen.physical, &device_info, None) }
            .vk("vkCreateDevice")?;
        partial.device = Some(device.clone());

        // SAFETY: family `queue_family`, index 0 was requested at device creation.
        let queue = unsafe { device.get_device_queue(chosen.queue_family, 0) };
        let push_descriptor = ash::khr::push_descriptor::Device::new(&instance, &device);
        let debug_utils_device =
            debug_utils.then(|| ash::ext::debug_utils::Device::new(&instance, &device));

        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: chosen.physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .map_err(|source| Error::Alloc {
            name: "allocator".into(),
            source,
        })?;

        let pool_info = vk::CommandPoolCreateInfo::default()
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)
            .queue_family_index(chosen.queue_family);
        // SAFETY: valid device and queue family.
        let command_pool = match unsafe { device.create_command_pool(&pool_info, None) } {
            Ok(pool) => pool,
            Err(result) => {
                // The allocator must go before `partial` destroys the device.
                drop(allocator);
                return Err(crate::error::vk_error("vkCreateCommandPool", result));
            }
        };

        let cache_file = opts
            .pipeline_cache_dir
            .as_deref()
            .map(|d| super::pipeline_cache::file_name(d, &props));
        let pipeline_cache = super::pipeline_cache::PipelineCache::new(&device, &props, cache_file);
        let (instance, debug_utils_instance, messenger) = partial.disarm();
        let ctx = Context {
            _entry: entry,
            instance,
            debug_utils_instance,
            messenger,
            physical_device: chosen.physical,
            device,
            debug_utils_device,
            push_descriptor,
            queue_family: chosen.queue_family,
            queue,
            submit_lock: Mutex::new(command_pool),
            allocator: ManuallyDrop::new(Arc::new(Mutex::new(allocator))),
            owns_device: true,
            device_name: chosen.name,
            driver_info,
            limits: props.limits,
            max_push_descriptors,
            timestamp_valid_bits: chosen.timestamp_valid_bits,
            validation_enabled,
            messages,
            live_resources: AtomicUsize::new(0),
            memory_in_use: AtomicU64::new(0),
            memory_budget: AtomicU64::new(u64::MAX),
            pipeline_cache,
        };
        ctx.set_name(ctx.device.handle(), "burnish device");
        ctx.set_name(ctx.queue, "burnish compute queue");
        ctx.set_name(command_pool, "burnish command pool");
        Ok(ctx)
    }

    /// Builds a context on the caller's device ("bring your own device"): burnish
    /// creates only its command pool (for the uploads made while creating resources),
    /// its pipeline cache, an allocator unless [`ExternalDevice::allocator`] gives one,
    /// and a debug messenger if [`ExternalDevice::capture_validation`] asks for one, and
    /// destroys only those when dropped. The instance, device and queue stay the
    /// caller's; the caller destroys them after this context.
    ///
    /// The device must have been created with every extension of
    /// [`required_device_extensions`] enabled and a queue of `queue_family` that
    /// supports compute; otherwise this fails with [`Error::NoDevice`] naming what is
    /// missing, before anything is created.
    ///
    /// [`Context::one_shot`] (used by resource creation and the standalone
    /// [`Renderer`](crate::render::Renderer), never by
    /// [`ShadingPass::record`](crate::embed::ShadingPass::record)) submits to the given
    /// queue: the caller must not submit to that queue from another thread meanwhile.
    pub fn from_external(ext: ExternalDevice) -> Result<Context> {
        let ExternalDevice {
            entry,
            instance,
            physical_device,
            device,
            queue_family,
            queue,
            allocator,
            capture_validation,
            pipeline_cache_dir,
        } = ext;
        check_device_support(&instance, physical_device)?;
        // SAFETY: `physical_device` belongs to `instance` (the caller's contract).
        let families =
            unsafe { instance.get_physical_device_queue_family_properties(physical_device) };
        let family = families.get(queue_family as usize).ok_or_else(|| {
            Error::NoDevice(format!(
                "queue family {queue_family} does not exist (the device has {})",
                families.len()
            ))
        })?;
        if !family.queue_flags.contains(vk::QueueFlags::COMPUTE) {
            return Err(Error::NoDevice(format!(
                "queue family {queue_family} does not support compute, which burnish needs"
            )));
        }
        // A device created without the extension enabled hands out no function pointer
        // for its commands (vkGetDeviceProcAddr returns NULL for commands of extensions
        // not enabled), which is the one way to ask a device what was enabled.
        // SAFETY: valid device; the name is NUL-terminated.
        let push_fn = unsafe {
            (instance.fp_v1_0().get_device_proc_addr)(
                device.handle(),
                c"vkCmdPushDescriptorSetKHR".as_ptr(),
            )
        };
        if push_fn.is_none() {
            return Err(Error::NoDevice(
                "the device was created without VK_KHR_push_descriptor enabled; enable every \
                 extension of burnish::vk::required_device_extensions() at vkCreateDevice"
                    .into(),
            ));
        }
        let (props, driver_info, max_push_descriptors) =
            device_properties(&instance, physical_device);
        let device_name = props
            .device_name_as_c_str()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|_| "<unnamed>".into());

        let messages: Box<MessageLog> = Box::default();
        let (debug_utils_instance, messenger) = if capture_validation {
            let du = ash::ext::debug_utils::Instance::new(&entry, &instance);
            let info = messenger_info(&messages);
            // SAFETY: the caller enabled VK_EXT_debug_utils on the instance (the contract
            // of `capture_validation`); the user-data pointer is valid until the messenger
            // is destroyed in `Drop`, before the log is freed.
            let m = unsafe { du.create_debug_utils_messenger(&info, None) }
                .vk("vkCreateDebugUtilsMessengerEXT")?;
            (Some(du), m)
        } else {
            (None, vk::DebugUtilsMessengerEXT::null())
        };
        let destroy_messenger = |du: &Option<ash::ext::debug_utils::Instance>| {
            if let Some(du) = du {
                // SAFETY: created above, unused by anything else.
                unsafe { du.destroy_debug_utils_messenger(messenger, None) };
            }
        };

        let allocator = match allocator {
            Some(a) => a,
            None => match Allocator::new(&AllocatorCreateDesc {
                instance: instance.clone(),
                device: device.clone(),
                physical_device,
                debug_settings: Default::default(),
                buffer_device_address: false,
                allocation_sizes: Default::default(),
            }) {
                Ok(a) => Arc::new(Mutex::new(a)),
                Err(source) => {
                    destroy_messenger(&debug_utils_instance);
                    return Err(Error::Alloc {
                        name: "allocator".into(),
                        source,
                    });
                }
            },
        };
        let pool_info = vk::CommandPoolCreateInfo::default()
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)
            .queue_family_index(queue_family);
        // SAFETY: valid device and queue family (checked above).
        let command_pool = match unsafe { device.create_command_pool(&pool_info, None) } {
            Ok(pool) => pool,
            Err(result) => {
                drop(allocator);
                destroy_messenger(&debug_utils_instance);
                return Err(crate::error::vk_error("vkCreateCommandPool", result));
            }
        };
        let cache_file = pipeline_cache_dir
            .as_deref()
            .map(|d| super::pipeline_cache::file_name(d, &props));
        let pipeline_cache = super::pipeline_cache::PipelineCache::new(&device, &props, cache_file);
        let push_descriptor = ash::khr::push_descriptor::Device::new(&instance, &device);
        let debug_utils_device = debug_utils_instance
            .as_ref()
            .map(|_| ash::ext::debug_utils::Device::new(&instance, &device));
        let ctx = Context {
            _entry: entry,
            instance,
            debug_utils_instance,
            messenger,
            physical_device,
            device,
            debug_utils_device,
            push_descriptor,
            queue_family,
            queue,
            submit_lock: Mutex::new(command_pool),
            allocator: ManuallyDrop::new(allocator),
            owns_device: false,
            device_name,
            driver_info,
            limits: props.limits,
            max_push_descriptors,
            timestamp_valid_bits: family.timestamp_valid_bits,
            validation_enabled: capture_validation,
            messages,
            live_resources: AtomicUsize::new(0),
            memory_in_use: AtomicU64::new(0),
            memory_budget: AtomicU64::new(u64::MAX),
            pipeline_cache,
        };
        ctx.set_name(command_pool, "burnish command pool");
        Ok(ctx)
    }

    /// Whether this context created its instance and device ([`Context::new`]) rather
    /// than borrowing the caller's ([`Context::from_external`]).
    pub fn owns_device(&self) -> bool {
        self.owns_device
    }

    /// The allocator every burnish buffer and image is allocated from: the caller's,
    /// for a [`Context::from_external`] context given one.
    pub fn shared_allocator(&self) -> Arc<Mutex<Allocator>> {
        Arc::clone(&self.allocator)
    }

    /// The logical device.
    pub fn device(&self) -> &ash::Device {
        &self.device
    }

    /// The pipeline cache every pipeline is created with (null if the driver has none).
    pub fn pipeline_cache(&self) -> vk::PipelineCache {
        self.pipeline_cache.raw
    }

    /// The file the pipeline cache is saved to, if it is saved.
    pub fn pipeline_cache_file(&self) -> Option<&std::path::Path> {
        self.pipeline_cache.path()
    }

    /// Bytes of saved cache data the context started with (0: a cold cache).
    pub fn pipeline_cache_loaded_bytes(&self) -> usize {
        self.pipeline_cache.loaded_bytes
    }

    /// Writes the pipeline cache to its file now (dropping the context also does, and
    /// reports a failure on stderr).
    pub fn save_pipeline_cache(&self) -> Result<()> {
        self.pipeline_cache.save(&self.device)
    }

    /// The Vulkan instance.
    pub fn instance(&self) -> &ash::Instance {
        &self.instance
    }

    /// The physical device in use.
    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.physical_device
    }

    /// The compute queue all work is submitted to. Submitting to it directly bypasses the
    /// context's queue lock; prefer [`Context::one_shot`].
    pub fn queue(&self) -> vk::Queue {
        self.queue
    }

    /// Index of the queue family of [`Context::queue`].
    pub fn queue_family(&self) -> u32 {
        self.queue_family
    }

    /// The device name, e.g. `llvmpipe (LLVM 15.0.6, 256 bits)`.
    pub fn device_name(&self) -> &str {
        &self.device_name
    }

    /// Driver name and version string, e.g. `llvmpipe (Mesa 22.3.6 (LLVM 15.0.6))`.
    pub fn driver_info(&self) -> String {
        self.driver_info.clone()
    }

    /// Nanoseconds per timestamp tick.
    pub fn timestamp_period_ns(&self) -> f32 {
        self.limits.timestamp_period
    }

    /// Valid bits of timestamps on the queue family in use; 0 means timestamps are
    /// unsupported there.
    pub fn timestamp_valid_bits(&self) -> u32 {
        self.timestamp_valid_bits
    }

    /// The device's limits.
    pub fn limits(&self) -> &vk::PhysicalDeviceLimits {
        &self.limits
    }

    /// Maximum number of descriptors one push-descriptor set may hold.
    pub fn max_push_descriptors(&self) -> u32 {
        self.max_push_descriptors
    }

    /// The `VK_KHR_push_descriptor` device functions.
    pub fn push_descriptor(&self) -> &ash::khr::push_descriptor::Device {
        &self.push_descriptor
    }

    /// The memory allocator. Do not hold the guard across another call that allocates.
    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        // A panic while allocating leaves the allocator's bookkeeping intact enough to
        // keep going; refusing all further allocations would be worse.
        self.allocator
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
    }

    /// Whether the validation layer is active.
    pub fn validation_enabled(&self) -> bool {
        self.validation_enabled
    }

    /// All WARNING and ERROR messages the debug messenger has recorded so far, as
    /// `"[severity] message"`.
    pub fn validation_messages(&self) -> Vec<String> {
        self.messages
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    /// Like [`Context::validation_messages`], but also clears the log.
    pub fn take_validation_messages(&self) -> Vec<String> {
        std::mem::take(&mut *self.messages.lock().unwrap_or_else(PoisonError::into_inner))
    }

    /// Number of resources (buffers, images, pipelines, timers) created and not yet
    /// destroyed.
    pub fn live_resources(&self) -> usize {
        self.live_resources.load(Ordering::SeqCst)
    }

    /// Caps the device memory this context's resources may hold at `bytes` (`None`:
    /// no cap beyond the device's own). An allocation that would pass it fails with
    /// [`Error::OutOfMemory`] before the allocator is asked, so a host sharing its
    /// device with burnish can bound burnish's share, and the out-of-memory path can be
    /// exercised on any device. Counted are the sizes of burnish's allocations, not
    /// the allocator's memory blocks they are carved from.
    pub fn set_memory_budget(&self, bytes: Option<u64>) {
        self.memory_budget
            .store(bytes.unwrap_or(u64::MAX), Ordering::SeqCst);
    }

    /// The cap set by [`Context::set_memory_budget`].
    pub fn memory_budget(&self) -> Option<u64> {
        Some(self.memory_budget.load(Ordering::SeqCst)).filter(|&b| b != u64::MAX)
    }

    /// Bytes of device memory held by this context's live buffers and images.
    pub fn memory_in_use(&self) -> u64 {
        self.memory_in_use.load(Ordering::SeqCst)
    }

    /// The size of the largest memory heap that one of `memory_type_bits`' types lives
    /// in: no single allocation of those types can be larger.
    pub(crate) fn largest_heap(&self, memory_type_bits: u32) -> u64 {
        // SAFETY: the physical device belongs to this instance.
        let props = unsafe {
            self.instance
                .get_physical_device_memory_properties(self.physical_device)
        };
        props.memory_types[..props.memory_type_count as usize]
            .iter()
            .enumerate()
            .filter(|(i, _)| memory_type_bits & (1 << i) != 0)
            .map(|(_, t)| props.memory_heaps[t.heap_index as usize].size)
            .max()
            .unwrap_or(0)
    }

    /// Allocates memory for `desc` through the allocator, within the memory budget and
    /// the heaps' sizes; running out of memory is an [`Error::OutOfMemory`].
    pub(crate) fn allocate(&self, desc: &AllocationCreateDesc<'_>) -> Result<Allocation> {
        let (name, size) = (desc.name, desc.requirements.size);
        let heap = self.largest_heap(desc.requirements.memory_type_bits);
        if size > heap {
            return Err(Error::OutOfMemory {
                memory: MemoryKind::Device,
                what: format!(
                    "'{name}' needs {size} bytes, more than the largest memory heap it may \
                     use on {} ({heap} bytes)",
                    self.device_name
                ),
            });
        }
        let budget = self.memory_budget.load(Ordering::SeqCst);
        // Reserve first, so that two threads cannot both pass the check.
        let before = self.memory_in_use.fetch_add(size, Ordering::SeqCst);
        if before.saturating_add(size) > budget {
            self.memory_in_use.fetch_sub(size, Ordering::SeqCst);
            return Err(Error::OutOfMemory {
                memory: MemoryKind::Device,
                what: format!(
                    "'{name}' needs {size} bytes; {before} of the context's {budget}-byte \
                     memory budget are in use"
                ),
            });
        }
        let result = self.allocator().allocate(desc);
        match result {
            Ok(allocation) => {
                // Keep the count in the allocation's own size, which `free` subtracts.
                self.memory_in_use
                    .fetch_add(allocation.size(), Ordering::SeqCst);
                self.memory_in_use.fetch_sub(size, Ordering::SeqCst);
                Ok(allocation)
            }
            Err(e) => {
                self.memory_in_use.fetch_sub(size, Ordering::SeqCst);
                Err(match e {
                    AllocationError::OutOfMemory => Error::OutOfMemory {
                        memory: MemoryKind::Device,
                        what: format!("the allocator found no memory for '{name}' ({size} bytes)"),
                    },
                    source => Error::Alloc {
                        name: name.into(),
                        source,
                    },
                })
            }
        }
    }

    /// Returns an allocation made by [`Context::allocate`].
    pub(crate) fn free(&self, allocation: Allocation) -> Result<()> {
        self.memory_in_use
            .fetch_sub(allocation.size(), Ordering::SeqCst);
        self.allocator()
            .free(allocation)
            .map_err(|source| Error::Alloc {
                name: "free".into(),
                source,
            })
    }

    pub(crate) fn resource_created(&self) {
        self.live_resources.fetch_add(1, Ordering::SeqCst);
    }

    pub(crate) fn resource_destroyed(&self) {
        self.live_resources.fetch_sub(1, Ordering::SeqCst);
    }

    /// Gives `handle` a debug name (shown by validation messages and debuggers). A no-op
    /// without `VK_EXT_debug_utils`; naming failures are ignored since names are cosmetic.
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(du) = &self.debug_utils_device else {
            return;
        };
        let name = CString::new(name.replace('\0', " ")).unwrap_or_default();
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&name);
        // SAFETY: `handle` is a handle of this device (the callers name their own
        // objects); the name outlives the call.
        let _ = unsafe { du.set_debug_utils_object_name(&info) };
    }

    /// Records commands with `record` into a fresh primary command buffer, submits it and
    /// waits for it to finish. The command buffer and fence are freed on every path.
    ///
    /// Submissions are serialised by a lock, so `record` must not call `one_shot` itself
    /// (or anything that does, such as [`crate::vk::Image::new_2d`]).
    pub fn one_shot<F>(&self, name: &str, record: F) -> Result<()>
    where
        F: FnOnce(vk::CommandBuffer) -> Result<()>,
    {
        let pool = self
            .submit_lock
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        let alloc_info = vk::CommandBufferAllocateInfo::default()
            .command_pool(*pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool belongs to this device and is locked by `submit_lock`.
        let cmd = unsafe { self.device.allocate_command_buffers(&alloc_info) }
            .vk("vkAllocateCommandBuffers")?[0];
        self.set_name(cmd, name);

        // SAFETY: valid device.
        let fence = match unsafe {
            self.device
                .create_fence(&vk::FenceCreateInfo::default(), None)
        }
        .vk("vkCreateFence")
        {
            Ok(f) => f,
            Err(e) => {
                // SAFETY: `cmd` came from `pool` and was never submitted.
                unsafe { self.device.free_command_buffers(*pool, &[cmd]) };
                return Err(e);
            }
        };
        self.set_name(fence, name);

        let result = self.record_and_submit(cmd, fence, record);

        // SAFETY: either the submission completed (fence waited on) or it was never
        // submitted, so neither object is in use by the device. If waiting itself failed
        // the device is lost, in which case freeing is still permitted.
        unsafe {
            self.device.destroy_fence(fence, None);
            self.device.free_command_buffers(*pool, &[cmd]);
        }
        result
    }

    fn record_and_submit<F>(
        &self,
        cmd: vk::CommandBuffer,
        fence: vk::Fence,
        record: F,
    ) -> Result<()>
    where
        F: FnOnce(vk::CommandBuffer) -> Result<()>,
    {
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: `cmd` is a freshly allocated primary command buffer.
        unsafe { self.device.begin_command_buffer(cmd, &begin) }.vk("vkBeginCommandBuffer")?;
        record(cmd)?;
        // SAFETY: `cmd` is in the recording state.
        unsafe { self.device.end_command_buffer(cmd) }.vk("vkEndCommandBuffer")?;
        let cmds = [cmd];
        let submit = vk::SubmitInfo::default().command_buffers(&cmds);
        // SAFETY: the queue is externally synchronised by `submit_lock`, held by the
        // caller; `cmd` is executable and `fence` unsignalled.
        unsafe {
            self.device
                .queue_submit(self.queue, &[submit], fence)
                .vk("vkQueueSubmit")?;
            self.device
                .wait_for_fences(&[fence], true, u64::MAX)
                .vk("vkWaitForFences")
        }
    }

    /// Records a global barrier making compute-shader and transfer writes visible to later
    /// compute-shader and transfer reads and writes.
    ///
    /// `cmd` must be in the recording state, e.g. the one [`Context::one_shot`] passes.
    pub fn compute_barrier(&self, cmd: vk::CommandBuffer) {
        let stages = vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER;
        let barrier = vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(
                vk::AccessFlags::SHADER_READ
                    | vk::AccessFlags::SHADER_WRITE
                    | vk::AccessFlags::TRANSFER_READ
                    | vk::AccessFlags::TRANSFER_WRITE,
            );
        // SAFETY: documented precondition: `cmd` is recording on this device.
        unsafe {
            self.device.cmd_pipeline_barrier(
                cmd,
                stages,
                stages,
                vk::DependencyFlags::empty(),
                &[barrier],
                &[],
                &[],
            );
        }
    }

    /// Records a global barrier making compute-shader writes visible to later indirect
    /// dispatches' reads of their arguments, and to later compute shaders.
    pub fn indirect_barrier(&self, cmd: vk::CommandBuffer) {
        let barrier = vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_WRITE)
            .dst_access_mask(
                vk::AccessFlags::INDIRECT_COMMAND_READ
                    | vk::AccessFlags::SHADER_READ
                    | vk::AccessFlags::SHADER_WRITE,
            );
        // SAFETY: documented precondition: `cmd` is recording on this device.
        unsafe {
            self.device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::DRAW_INDIRECT | vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::DependencyFlags::empty(),
                &[barrier],
                &[],
                &[],
            );
        }
    }

    /// Records a global barrier making compute-shader and transfer writes visible to the
    /// host, needed before reading a host-visible buffer the GPU wrote (the fence wait
    /// alone orders execution but does not make the writes visible).
    ///
    /// `cmd` must be in the recording state, e.g. the one [`Context::one_shot`] passes.
    pub fn transfer_to_host_barrier(&self, cmd: vk::CommandBuffer) {
        let barrier = vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_WRITE | vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ);
        // SAFETY: documented precondition: `cmd` is recording on this device.
        unsafe {
            self.device.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[barrier],
                &[],
                &[],
            );
        }
    }
}

/// The debug messenger of both ways in (own instance, caller's instance): warnings and
/// errors of every type, into `messages`, which must outlive the messenger.
fn messenger_info(messages: &MessageLog) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(debug_callback))
        .user_data(std::ptr::from_ref::<MessageLog>(messages) as *mut c_void)
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: waiting is always valid; afterwards nothing is in flight, so the objects
        // below can be destroyed in reverse creation order. Errors are ignored: there is
        // nobody to report them to in `drop`, and teardown must proceed regardless. A
        // borrowed device is not waited on: its queues are the caller's, and the caller
        // guarantees burnish's work is done before dropping the context.
        if self.owns_device {
            unsafe {
                let _ = self.device.device_wait_idle();
            }
        }
        let live = self.live_resources();
        if live > 0 {
            eprintln!(
                "burnish: warning: Vulkan context dropped with {live} live resource(s) \
                 not destroyed (buffers, images, pipelines or timers leaked)"
            );
        }
        if let Err(e) = self.pipeline_cache.save(&self.device) {
            eprintln!("burnish: warning: pipeline cache not saved: {e}");
        }
        self.pipeline_cache.destroy(&self.device);
        let pool = *self
            .submit_lock
            .get_mut()
            .unwrap_or_else(PoisonError::into_inner);
        // SAFETY: see above; the allocator handle is dropped exactly once, here, before
        // the device it allocates from (a caller's allocator lives on in the caller's
        // handle); the message log outlives the instance because it is a field dropped
        // after this function returns. Only objects this context created are destroyed.
        unsafe {
            self.device.destroy_command_pool(pool, None);
            ManuallyDrop::drop(&mut self.allocator);
            if self.owns_device {
                self.device.destroy_device(None);
            }
            if let Some(du) = &self.debug_utils_instance {
                du.destroy_debug_utils_messenger(self.messenger, None);
            }
            if self.owns_device {
                self.instance.destroy_instance(None);
            }
        }
    }
}

/// The properties, driver description and push-descriptor limit of `physical`.
fn device_properties(
    instance: &ash::Instance,
    physical: vk::PhysicalDevice,
) -> (vk::PhysicalDeviceProperties, String, u32) {
    // SAFETY: `physical` was enumerated from `instance` (both callers guarantee it).
    unsafe {
        let props = instance.get_physical_device_properties(physical);
        let mut push = vk::PhysicalDevicePushDescriptorPropertiesKHR::default();
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let has_driver_props = props.api_version >= vk::API_VERSION_1_2;
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut push);
        if has_driver_props {
            props2 = props2.push_next(&mut driver);
        }
        instance.get_physical_device_properties2(physical, &mut props2);
        let driver_info = if has_driver_props {
            format!(
                "{} ({})",
                driver
                    .driver_name_as_c_str()
                    .unwrap_or_default()
                    .to_string_lossy(),
                driver
                    .driver_info_as_c_str()
                    .unwrap_or_default()
                    .to_string_lossy()
            )
        } else {
            format!("driver version {:#x}", props.driver_version)
        };
        (props, driver_info, push.max_push_descriptors)
    }
}

/// The device [`pick_device`] chose.
struct ChosenDevice {
    physical: vk::PhysicalDevice,
    name: String,
    queue_family: u32,
    timestamp_valid_bits: u32,
}

fn pick_device(instance: &ash::Instance, filter: Option<&str>) -> Result<ChosenDevice> {
    // SAFETY: valid instance.
    let physicals =
        unsafe { instance.enumerate_physical_devices() }.vk("vkEnumeratePhysicalDevices")?;
    if physicals.is_empty() {
        return Err(Error::NoDevice("no Vulkan device found".into()));
    }
    let filter_lc = filter.map(str::to_lowercase);
    let mut seen = Vec::new();
    let mut without_push_descriptor = Vec::new();
    for physical in physicals {
        // SAFETY: `physical` was enumerated from `instance`.
        let (props, families, exts) = unsafe {
            (
                instance.get_physical_device_properties(physical),
                instance.get_physical_device_queue_family_properties(physical),
                instance
                    .enumerate_device_extension_properties(physical)
                    .vk("vkEnumerateDeviceExtensionProperties")?,
            )
        };
        let name = props
            .device_name_as_c_str()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|_| "<unnamed>".into());
        seen.push(name.clone());
        if let Some(f) = &filter_lc {
            if !name.to_lowercase().contains(f.as_str()) {
                continue;
            }
        }
        // Prefer a compute family with timestamps; fall back to any compute family and
        // let `GpuTimer::new` report the missing timestamps.
        let compute: Vec<(u32, &vk::QueueFamilyProperties)> = (0u32..)
            .zip(&families)
            .filter(|(_, f)| f.queue_flags.contains(vk::QueueFlags::COMPUTE))
            .collect();
        let Some(&(queue_family, family)) = compute
            .iter()
            .find(|(_, f)| f.timestamp_valid_bits > 0)
            .or_else(|| compute.first())
        else {
            continue;
        };
        let has_push_descriptor = exts
            .iter()
            .any(|e| e.extension_name_as_c_str() == Ok(ash::khr::push_descriptor::NAME));
        if !has_push_descriptor {
            without_push_descriptor.push(name);
            continue;
        }
        return Ok(ChosenDevice {
            physical,
            name,
            queue_family,
            timestamp_valid_bits: family.timestamp_valid_bits,
        });
    }
    let found = seen.join(", ");
    Err(Error::NoDevice(if !without_push_descriptor.is_empty() {
        format!(
            "Vulkan device(s) {} lack VK_KHR_push_descriptor, which burnish requires",
            without_push_descriptor.join(", ")
        )
    } else if let Some(f) = filter {
        format!(
            "no Vulkan device with a compute queue matches the device filter {f:?} (found: {found})"
        )
    } else {
        format!("no Vulkan device with a compute queue found (found: {found})")
    }))
}

/// Owns the objects created so far by [`Context::new`] and destroys them, in reverse
/// order, if construction fails part-way.
struct Partial {
    instance: ash::Instance,
    debug_utils: Option<ash::ext::debug_utils::Instance>,
    messenger: vk::DebugUtilsMessengerEXT,
    device: Option<ash::Device>,
    armed: bool,
}

impl Partial {
    /// Hands ownership of the instance-level objects to the caller; nothing is destroyed.
    fn disarm(
        mut self,
    ) -> (
        ash::Instance,
        Option<ash::ext::debug_utils::Instance>,
        vk::DebugUtilsMessengerEXT,
    ) {
        self.armed = false;
        (
            self.instance.clone(),
            self.debug_utils.clone(),
            self.messenger,
        )
    }
}

impl Drop for Partial {
    fn drop(&mut self) {
        if !self.armed {
            return;
        }
        // SAFETY: nothing has been submitted yet, so every object here is idle; each is
        // destroyed once, children before parents.
        unsafe {
            if let Some(device) = &self.device {
                device.destroy_device(None);
            }
            if let Some(du) = &self.debug_utils {
                du.destroy_debug_utils_messenger(self.messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}
