//! A host renderer that embeds burnish as one pass of its frame.
//!
//! The host owns everything: its instance and device (created with
//! `burnish::vk::required_device_extensions()` enabled, and with synchronization
//! validation when the validation layer is installed), its gpu-allocator (which
//! burnish allocates from), its G-buffer, output and tone-mapped images, its command
//! buffers and fences, two frames in flight. Each frame records
//! 1. its own G-buffer pass: a compute shader ray-casting a sphere on a ground plane
//!    from a pinhole camera orbiting the scene;
//! 2. burnish's [`ShadingPass`], over the host's images (position and normal in
//!    GENERAL, tangent and material in SHADER_READ_ONLY_OPTIMAL, output UNDEFINED);
//! 3. its own tone map (a compute shader: x / (1 + x), then gamma 2.2) into RGBA8.
//!
//! The camera and a point light move every frame. After the last frame the host
//! copies the tone-mapped image, burnish's output and the G-buffer back and writes the
//! tone-mapped image as a PNG.
//!
//! `cargo run --release --example embed [OUT.png] [FRAMES] [WxH]` (defaults
//! `embed.png`, 100, 256x256). `tests/embed.rs` runs the same host and checks that
//! burnish's output equals the standalone `Renderer`'s for the same G-buffer.

// Shared with tests/embed.rs, which uses more of it than `main` does.
#![allow(dead_code)]

use std::sync::{Arc, Mutex};

use anyhow::{anyhow, bail, Context as _, Result};
use ash::vk;
use burnish::brdf::{BrdfKind, Material};
use burnish::embed::{FrameTargets, PassDesc, ShadingPass, TargetImage};
use burnish::gbuffer::CpuGBuffer;
use burnish::scene::{Camera, Light, Scene};
use glam::{DVec3, Vec3};
use gpu_allocator::vulkan::{
    Allocation, AllocationCreateDesc, AllocationScheme, Allocator, AllocatorCreateDesc,
};
use gpu_allocator::MemoryLocation;

const GBUFFER_GLSL: &str = r#"#version 450
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, rgba32f) uniform writeonly image2D o_position;
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D o_normal;
layout(set = 0, binding = 2, rgba32f) uniform writeonly image2D o_tangent;
layout(set = 0, binding = 3, r32ui) uniform writeonly uimage2D o_material;
layout(push_constant) uniform Cam {
    vec4 eye;
    vec4 forward;
    vec4 right;
    vec4 up;
    uvec4 size;
} cam;
void main() {
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= cam.size.x || p.y >= cam.size.y) {
        return;
    }
    vec2 ndc = (vec2(p) + 0.5) / vec2(cam.size.xy) * 2.0 - 1.0;
    vec3 d = normalize(cam.forward.xyz + ndc.x * cam.right.xyz - ndc.y * cam.up.xyz);
    vec3 o = cam.eye.xyz;
    float t = 1e30;
    vec3 n = vec3(0.0);
    vec4 tg = vec4(0.0);
    uint id = 4294967295u;
    // Unit sphere at the origin.
    float b = dot(o, d);
    float disc = b * b - (dot(o, o) - 1.0);
    if (disc >= 0.0) {
        float ts = -b - sqrt(disc);
        if (ts > 0.0) {
            t = ts;
            n = o + ts * d;
            tg = vec4(normalize(cross(vec3(0.0, 1.0, 0.0), n) + vec3(1e-4, 0.0, 0.0)), 1.0);
            id = 0u;
        }
    }
    // Ground plane y = -1.
    if (abs(d.y) > 1e-6) {
        float tp = (-1.0 - o.y) / d.y;
        if (tp > 0.0 && tp < t) {
            t = tp;
            n = vec3(0.0, 1.0, 0.0);
            tg = vec4(1.0, 0.0, 0.0, 1.0);
            id = 1u;
        }
    }
    vec3 pos = id == 4294967295u ? vec3(0.0) : o + t * d;
    ivec2 q = ivec2(p);
    imageStore(o_position, q, vec4(pos, 1.0));
    imageStore(o_normal, q, vec4(n, 0.0));
    imageStore(o_tangent, q, tg);
    imageStore(o_material, q, uvec4(id, 0u, 0u, 0u));
}
"#;

const TONEMAP_GLSL: &str = r#"#version 450
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, rgba32f) uniform readonly image2D radiance;
layout(set = 0, binding = 1, rgba8) uniform writeonly image2D ldr;
void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 s = imageSize(radiance);
    if (p.x >= s.x || p.y >= s.y) {
        return;
    }
    vec4 c = imageLoad(radiance, p);
    vec3 m = max(c.rgb, vec3(0.0)) / (vec3(1.0) + max(c.rgb, vec3(0.0)));
    imageStore(ldr, p, vec4(pow(m, vec3(1.0 / 2.2)), 1.0));
}
"#;

/// GLSL → SPIR-V with naga (the host's own shaders; burnish compiles its own).
fn compile(src: &str) -> Result<Vec<u32>> {
    let module = naga::front::glsl::Frontend::default()
        .parse(
            &naga::front::glsl::Options::from(naga::ShaderStage::Compute),
            src,
        )
        .map_err(|e| anyhow!("GLSL: {e:?}"))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| anyhow!("naga validation: {e:?}"))?;
    let options = naga::back::spv::Options {
        lang_version: (1, 3),
        flags: naga::back::spv::WriterFlags::empty(),
        ..Default::default()
    };
    let pipeline = naga::back::spv::PipelineOptions {
        shader_stage: naga::ShaderStage::Compute,
        entry_point: "main".into(),
    };
    Ok(naga::back::spv::write_vec(
        &module,
        &info,
        &options,
        Some(&pipeline),
    )?)
}

/// The materials: an anisotropic Ward sphere on an anisotropic GGX ground.
pub fn materials() -> Vec<Material> {
    vec![
        burnish::scene::showcase_material(BrdfKind::Ward),
        burnish::scene::showcase_material(BrdfKind::GgxAniso),
    ]
}

/// The camera of frame `f`: orbiting the sphere.
pub fn camera(f: u32) -> Camera {
    let a = f as f32 * 0.05;
    Camera::Pinhole {
        eye: Vec3::new(3.5 * a.sin(), 1.2, 3.5 * a.cos()),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 45.0,
    }
}

/// The lights of frame `f`: a fixed fill and a point light circling the other way.
pub fn lights(f: u32) -> Vec<Light> {
    let a = -(f as f64) * 0.08;
    vec![
        Light::Point {
            position: DVec3::new(3.0 * a.cos(), 3.0, 3.0 * a.sin()),
            intensity: DVec3::new(12.0, 11.0, 9.0),
        },
        Light::Directional {
            direction: DVec3::new(-0.3, 1.0, 0.4).normalize(),
            irradiance: DVec3::new(0.3, 0.35, 0.45),
        },
    ]
}

/// The scene burnish is told about for frame `f` (no primitives: the host draws them).
pub fn scene(f: u32, width: u32, height: u32) -> Scene {
    Scene {
        primitives: Vec::new(),
        camera: camera(f),
        materials: materials(),
        lights: lights(f),
        width,
        height,
    }
}

/// The host's Vulkan objects.
pub struct Host {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub physical: vk::PhysicalDevice,
    pub device: ash::Device,
    pub queue_family: u32,
    pub queue: vk::Queue,
    pub allocator: Arc<Mutex<Allocator>>,
    /// Whether the validation layer (with synchronization validation) is on.
    pub validation: bool,
}

impl Host {
    /// Creates the instance (with the validation layer, synchronization validation and
    /// debug utils when `validation` and the layer is installed) and the device.
    pub fn new(validation: bool) -> Result<Host> {
        // SAFETY: loading the system loader, as intended.
        let entry = unsafe { ash::Entry::load() }?;
        let layer = c"VK_LAYER_KHRONOS_validation";
        // SAFETY: global query.
        let have_layer = unsafe { entry.enumerate_instance_layer_properties() }?
            .iter()
            .any(|l| l.layer_name_as_c_str() == Ok(layer));
        let validation = validation && have_layer;
        let app = vk::ApplicationInfo::default()
            .application_name(c"burnish embed example")
            .api_version(vk::API_VERSION_1_2);
        let layers = [layer.as_ptr()];
        let exts = [
            ash::ext::debug_utils::NAME.as_ptr(),
            ash::ext::validation_features::NAME.as_ptr(),
        ];
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let mut info = vk::InstanceCreateInfo::default().application_info(&app);
        if validation {
            info = info
                .enabled_layer_names(&layers)
                .enabled_extension_names(&exts)
                .push_next(&mut features);
        }
        // SAFETY: every pointer references a local that outlives the call.
        let instance = unsafe { entry.create_instance(&info, None) }?;
        let made = Self::with_instance(entry.clone(), instance.clone(), validation);
        if made.is_err() {
            // SAFETY: nothing was created from the instance that still lives.
            unsafe { instance.destroy_instance(None) };
        }
        made
    }

    fn with_instance(entry: ash::Entry, instance: ash::Instance, validation: bool) -> Result<Host> {
        // SAFETY: valid instance.
        let physicals = unsafe { instance.enumerate_physical_devices() }?;
        let (physical, queue_family) = physicals
            .iter()
            .find_map(|&p| {
                burnish::vk::check_device_support(&instance, p).ok()?;
                // SAFETY: `p` was enumerated from `instance`.
                let families = unsafe { instance.get_physical_device_queue_family_properties(p) };
                let family = families
                    .iter()
                    .position(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE))?;
                Some((p, family as u32))
            })
            .ok_or_else(|| anyhow!("no Vulkan device burnish can run on"))?;
        let priorities = [1.0f32];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        let exts: Vec<*const i8> = burnish::vk::required_device_extensions()
            .iter()
            .map(|e| e.as_ptr())
            .collect();
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .enabled_extension_names(&exts);
        // SAFETY: the family and extensions were checked above.
        let device = unsafe { instance.create_device(physical, &info, None) }?;
        // SAFETY: queue 0 of the family was requested.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let allocator = match Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device: physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        }) {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: nothing uses the device yet.
                unsafe { device.destroy_device(None) };
                return Err(e.into());
            }
        };
        Ok(Host {
            entry,
            instance,
            physical,
            device,
            queue_family,
            queue,
            allocator: Arc::new(Mutex::new(allocator)),
            validation,
        })
    }

    /// What burnish needs to build its context on this host's device.
    pub fn external(&self) -> burnish::vk::ExternalDevice {
        burnish::vk::ExternalDevice {
            entry: self.entry.clone(),
            instance: self.instance.clone(),
            physical_device: self.physical,
            device: self.device.clone(),
            queue_family: self.queue_family,
            queue: self.queue,
            allocator: Some(Arc::clone(&self.allocator)),
            capture_validation: self.validation,
            pipeline_cache_dir: None,
        }
    }

    /// A 2D image of one level with a view, memory from the host's allocator.
    pub fn image(
        &self,
        width: u32,
        height: u32,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
    ) -> Result<HostImage> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device and create info.
        let image = unsafe { self.device.create_image(&info, None) }?;
        // SAFETY: `image` belongs to this device.
        let requirements = unsafe { self.device.get_image_memory_requirements(image) };
        let allocation = self
            .allocator
            .lock()
            .map_err(|_| anyhow!("poisoned"))?
            .allocate(&AllocationCreateDesc {
                name: "host image",
                requirements,
                location: MemoryLocation::GpuOnly,
                linear: false,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })?;
        // SAFETY: the allocation satisfies the requirements.
        unsafe {
            self.device
                .bind_image_memory(image, allocation.memory(), allocation.offset())
        }?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(COLOR);
        // SAFETY: the image is bound.
        let view = unsafe { self.device.create_image_view(&view_info, None) }?;
        Ok(HostImage {
            image,
            view,
            allocation: Some(allocation),
            format,
            usage,
            width,
            height,
        })
    }

    /// A host-visible buffer.
    pub fn buffer(&self, size: u64, usage: vk::BufferUsageFlags) -> Result<HostBuffer> {
        let info = vk::BufferCreateInfo::default().size(size).usage(usage);
        // SAFETY: valid device and create info.
        let buffer = unsafe { self.device.create_buffer(&info, None) }?;
        // SAFETY: `buffer` belongs to this device.
        let requirements = unsafe { self.device.get_buffer_memory_requirements(buffer) };
        let allocation = self
            .allocator
            .lock()
            .map_err(|_| anyhow!("poisoned"))?
            .allocate(&AllocationCreateDesc {
                name: "host readback",
                requirements,
                location: MemoryLocation::GpuToCpu,
                linear: true,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })?;
        // SAFETY: the allocation satisfies the requirements.
        unsafe {
            self.device
                .bind_buffer_memory(buffer, allocation.memory(), allocation.offset())
        }?;
        Ok(HostBuffer {
            buffer,
            allocation: Some(allocation),
        })
    }

    /// A compute pipeline of `spirv` with `bindings` storage images in set 0 and
    /// `push` bytes of push constants.
    pub fn pipeline(&self, spirv: &[u32], bindings: u32, push: u32) -> Result<HostPipeline> {
        let d = &self.device;
        let slots: Vec<_> = (0..bindings)
            .map(|i| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i)
                    .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        // SAFETY (this block): valid device; every create info references live locals.
        unsafe {
            let set_layout = d.create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&slots),
                None,
            )?;
            let ranges = [vk::PushConstantRange {
                stage_flags: vk::ShaderStageFlags::COMPUTE,
                offset: 0,
                size: push,
            }];
            let set_layouts = [set_layout];
            let mut layout_info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
            if push > 0 {
                layout_info = layout_info.push_constant_ranges(&ranges);
            }
            let layout = d.create_pipeline_layout(&layout_info, None)?;
            let module =
                d.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(spirv), None)?;
            let stage = vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::COMPUTE)
                .module(module)
                .name(c"main");
            let created = d.create_compute_pipelines(
                vk::PipelineCache::null(),
                &[vk::ComputePipelineCreateInfo::default()
                    .stage(stage)
                    .layout(layout)],
                None,
            );
            d.destroy_shader_module(module, None);
            let pipeline = created.map_err(|(_, e)| e)?[0];
            Ok(HostPipeline {
                pipeline,
                layout,
                set_layout,
            })
        }
    }

    /// Destroys the device, allocator and instance (everything else destroyed first).
    pub fn destroy(self) {
        // SAFETY: the caller destroyed every object of the device; the allocator goes
        // before the device (this is the last handle once burnish's context is dropped).
        unsafe {
            let _ = self.device.device_wait_idle();
            drop(self.allocator);
            self.device.destroy_device(None);
            self.instance.destroy_instance(None);
        }
    }
}

const COLOR: vk::ImageSubresourceRange = vk::ImageSubresourceRange {
    aspect_mask: vk::ImageAspectFlags::COLOR,
    base_mip_level: 0,
    level_count: 1,
    base_array_layer: 0,
    layer_count: 1,
};

pub struct HostImage {
    pub image: vk::Image,
    pub view: vk::ImageView,
    allocation: Option<Allocation>,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
    pub width: u32,
    pub height: u32,
}

impl HostImage {
    /// How burnish is to use it this frame.
    pub fn target(&self, layout: vk::ImageLayout, final_layout: vk::ImageLayout) -> TargetImage {
        TargetImage {
            image: self.image,
            view: self.view,
            format: self.format,
            extent: vk::Extent2D {
                width: self.width,
                height: self.height,
            },
            usage: self.usage,
            layout,
            final_layout,
        }
    }

    pub fn destroy(mut self, host: &Host) {
        // SAFETY: the GPU is done with the image (the caller waited).
        unsafe {
            host.device.destroy_image_view(self.view, None);
            host.device.destroy_image(self.image, None);
        }
        if let (Some(a), Ok(mut alloc)) = (self.allocation.take(), host.allocator.lock()) {
            let _ = alloc.free(a);
        }
    }
}

pub struct HostBuffer {
    pub buffer: vk::Buffer,
    allocation: Option<Allocation>,
}

impl HostBuffer {
    pub fn bytes(&self) -> Result<&[u8]> {
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .ok_or_else(|| anyhow!("readback buffer not mapped"))
    }

    pub fn destroy(mut self, host: &Host) {
        // SAFETY: the GPU is done with the buffer.
        unsafe { host.device.destroy_buffer(self.buffer, None) };
        if let (Some(a), Ok(mut alloc)) = (self.allocation.take(), host.allocator.lock()) {
            let _ = alloc.free(a);
        }
    }
}

pub struct HostPipeline {
    pub pipeline: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    pub set_layout: vk::DescriptorSetLayout,
}

impl HostPipeline {
    pub fn destroy(self, host: &Host) {
        // SAFETY: the GPU is done with the pipeline.
        unsafe {
            host.device.destroy_pipeline(self.pipeline, None);
            host.device.destroy_pipeline_layout(self.layout, None);
            host.device
                .destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

/// Records an image barrier on `image` (all stages/accesses on both sides: the host's
/// own passes keep it simple).
pub fn barrier(
    d: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    old: vk::ImageLayout,
    new: vk::ImageLayout,
) {
    let b = vk::ImageMemoryBarrier::default()
        .src_access_mask(vk::AccessFlags::MEMORY_WRITE)
        .dst_access_mask(vk::AccessFlags::MEMORY_READ | vk::AccessFlags::MEMORY_WRITE)
        .old_layout(old)
        .new_layout(new)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(COLOR);
    // SAFETY: `cmd` is recording; the image is live.
    unsafe {
        d.cmd_pipeline_barrier(
            cmd,
            vk::PipelineStageFlags::ALL_COMMANDS,
            vk::PipelineStageFlags::ALL_COMMANDS,
            vk::DependencyFlags::empty(),
            &[],
            &[],
            &[b],
        )
    };
}

/// One frame slot's images and command objects.
struct FrameSlot {
    gbuffer: [HostImage; 4],
    output: HostImage,
    ldr: HostImage,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    set_gbuffer: vk::DescriptorSet,
    set_tonemap: vk::DescriptorSet,
}

/// What a run of the host hands back.
pub struct EmbedRun {
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    /// burnish's output of the last frame (linear radiance).
    pub radiance: Vec<[f32; 4]>,
    /// The host's tone-mapped last frame.
    pub ldr: Vec<[u8; 4]>,
    /// The G-buffer of the last frame.
    pub gbuffer: CpuGBuffer,
    /// Validation messages (the layer with synchronization validation, if installed).
    pub messages: Vec<String>,
    pub validation: bool,
}

/// Runs `frames` frames of `width`×`height`, two in flight.
pub fn run(frames: u32, width: u32, height: u32, validation: bool) -> Result<EmbedRun> {
    if frames == 0 {
        bail!("at least one frame");
    }
    let host = Host::new(validation)?;
    let result = run_on(&host, frames, width, height);
    host.destroy();
    result
}

fn run_on(host: &Host, frames: u32, width: u32, height: u32) -> Result<EmbedRun> {
    let ctx = burnish::vk::Context::from_external(host.external())?;
    let d = &host.device;
    let storage = vk::ImageUsageFlags::STORAGE;
    let rgba32 = vk::Format::R32G32B32A32_SFLOAT;
    let copy_src = vk::ImageUsageFlags::TRANSFER_SRC;

    let gbuffer_pipe = host.pipeline(&compile(GBUFFER_GLSL)?, 4, 80)?;
    let tonemap_pipe = host.pipeline(&compile(TONEMAP_GLSL)?, 2, 0)?;
    let pool_sizes = [vk::DescriptorPoolSize {
        ty: vk::DescriptorType::STORAGE_IMAGE,
        descriptor_count: 12,
    }];
    // SAFETY (setup): valid device; create infos reference live locals.
    let (desc_pool, cmd_pool) = unsafe {
        (
            d.create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default()
                    .max_sets(4)
                    .pool_sizes(&pool_sizes),
                None,
            )?,
            d.create_command_pool(
                &vk::CommandPoolCreateInfo::default()
                    .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)
                    .queue_family_index(host.queue_family),
                None,
            )?,
        )
    };
    let mut slots = Vec::new();
    for _ in 0..2 {
        // SAMPLED: the tangent and material spend part of the frame in
        // SHADER_READ_ONLY_OPTIMAL, which needs it.
        let sampled = vk::ImageUsageFlags::SAMPLED;
        let gb = |f| host.image(width, height, f, storage | sampled | copy_src);
        let gbuffer = [
            gb(rgba32)?,
            gb(rgba32)?,
            gb(rgba32)?,
            gb(vk::Format::R32_UINT)?,
        ];
        let output = host.image(
            width,
            height,
            rgba32,
            burnish::embed::OUTPUT_USAGE | copy_src,
        )?;
        let ldr = host.image(
            width,
            height,
            vk::Format::R8G8B8A8_UNORM,
            storage | copy_src,
        )?;
        // SAFETY: valid pool and layouts; the writes reference live views.
        let (cmd, fence, set_gbuffer, set_tonemap) = unsafe {
            let cmd = d.allocate_command_buffers(
                &vk::CommandBufferAllocateInfo::default()
                    .command_pool(cmd_pool)
                    .command_buffer_count(1),
            )?[0];
            let fence = d.create_fence(
                &vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED),
                None,
            )?;
            let layouts = [gbuffer_pipe.set_layout, tonemap_pipe.set_layout];
            let sets = d.allocate_descriptor_sets(
                &vk::DescriptorSetAllocateInfo::default()
                    .descriptor_pool(desc_pool)
                    .set_layouts(&layouts),
            )?;
            let info = |v| {
                [vk::DescriptorImageInfo {
                    sampler: vk::Sampler::null(),
                    image_view: v,
                    image_layout: vk::ImageLayout::GENERAL,
                }]
            };
            let infos = [
                info(gbuffer[0].view),
                info(gbuffer[1].view),
                info(gbuffer[2].view),
                info(gbuffer[3].view),
                info(output.view),
                info(ldr.view),
            ];
            let writes: Vec<_> = (0..6)
                .map(|i| {
                    let (set, binding) = if i < 4 {
                        (sets[0], i)
                    } else {
                        (sets[1], i - 4)
                    };
                    vk::WriteDescriptorSet::default()
                        .dst_set(set)
                        .dst_binding(binding as u32)
                        .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
                        .image_info(&infos[i])
                })
                .collect();
            d.update_descriptor_sets(&writes, &[]);
            (cmd, fence, sets[0], sets[1])
        };
        slots.push(FrameSlot {
            gbuffer,
            output,
            ldr,
            cmd,
            fence,
            set_gbuffer,
            set_tonemap,
        });
    }
    let texels = u64::from(width) * u64::from(height);
    let readback: Vec<HostBuffer> = [16, 16, 16, 4, 16, 4]
        .iter()
        .map(|&b| host.buffer(texels * b, vk::BufferUsageFlags::TRANSFER_DST))
        .collect::<Result<_>>()?;

    let first = scene(0, width, height);
    let mut pass = ShadingPass::new(&ctx, &PassDesc::new(&first))?;
    let groups = [width.div_ceil(8), height.div_ceil(8)];
    let general = vk::ImageLayout::GENERAL;
    let read_only = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;
    let looped = (|| -> Result<()> {
        for f in 0..frames {
            let slot = &slots[(f % 2) as usize];
            let last = f + 1 == frames;
            // SAFETY (frame): the fence guards the slot's command buffer and images;
            // everything recorded references live objects.
            unsafe {
                d.wait_for_fences(&[slot.fence], true, u64::MAX)?;
                d.reset_fences(&[slot.fence])?;
                d.begin_command_buffer(slot.cmd, &vk::CommandBufferBeginInfo::default())?;
            }
            let cam = camera(f);
            pass.set_camera(cam);
            pass.set_lights(&ctx, &lights(f))?;

            // 1. The host's G-buffer pass.
            for img in &slot.gbuffer {
                barrier(d, slot.cmd, img.image, vk::ImageLayout::UNDEFINED, general);
            }
            let g = cam.to_gpu(width, height, 0);
            let mut push = Vec::with_capacity(80);
            for v in [g.origin, g.forward, g.right, g.up] {
                push.extend(bytemuck::cast_slice::<f32, u8>(&v));
            }
            push.extend(bytemuck::cast_slice::<u32, u8>(&[width, height, 0, 0]));
            // SAFETY: as above.
            unsafe {
                d.cmd_bind_pipeline(
                    slot.cmd,
                    vk::PipelineBindPoint::COMPUTE,
                    gbuffer_pipe.pipeline,
                );
                d.cmd_bind_descriptor_sets(
                    slot.cmd,
                    vk::PipelineBindPoint::COMPUTE,
                    gbuffer_pipe.layout,
                    0,
                    &[slot.set_gbuffer],
                    &[],
                );
                d.cmd_push_constants(
                    slot.cmd,
                    gbuffer_pipe.layout,
                    vk::ShaderStageFlags::COMPUTE,
                    0,
                    &push,
                );
                d.cmd_dispatch(slot.cmd, groups[0], groups[1], 1);
            }
            // Tangent and material go to SHADER_READ_ONLY_OPTIMAL, as a renderer that
            // samples them elsewhere would have them; burnish takes them from there.
            for img in &slot.gbuffer[2..] {
                barrier(d, slot.cmd, img.image, general, read_only);
            }

            // 2. burnish.
            let [p, n, t, m] = &slot.gbuffer;
            let targets = FrameTargets {
                position: p.target(general, general),
                normal: n.target(general, general),
                tangent: t.target(read_only, general),
                material: m.target(read_only, general),
                output: slot.output.target(vk::ImageLayout::UNDEFINED, general),
                pixel_material: None,
            };
            pass.record(&ctx, slot.cmd, u64::from(f), &targets, None)?;

            // 3. The host's tone map, reading burnish's output (burnish's closing barrier
            // made it visible).
            barrier(
                d,
                slot.cmd,
                slot.ldr.image,
                vk::ImageLayout::UNDEFINED,
                general,
            );
            // SAFETY: as above.
            unsafe {
                d.cmd_bind_pipeline(
                    slot.cmd,
                    vk::PipelineBindPoint::COMPUTE,
                    tonemap_pipe.pipeline,
                );
                d.cmd_bind_descriptor_sets(
                    slot.cmd,
                    vk::PipelineBindPoint::COMPUTE,
                    tonemap_pipe.layout,
                    0,
                    &[slot.set_tonemap],
                    &[],
                );
                d.cmd_dispatch(slot.cmd, groups[0], groups[1], 1);
            }
            if last {
                let images = [
                    &slot.gbuffer[0],
                    &slot.gbuffer[1],
                    &slot.gbuffer[2],
                    &slot.gbuffer[3],
                    &slot.output,
                    &slot.ldr,
                ];
                for (img, buf) in images.iter().zip(&readback) {
                    barrier(
                        d,
                        slot.cmd,
                        img.image,
                        general,
                        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    );
                    let region = vk::BufferImageCopy {
                        image_subresource: vk::ImageSubresourceLayers {
                            aspect_mask: vk::ImageAspectFlags::COLOR,
                            mip_level: 0,
                            base_array_layer: 0,
                            layer_count: 1,
                        },
                        image_extent: vk::Extent3D {
                            width,
                            height,
                            depth: 1,
                        },
                        ..Default::default()
                    };
                    // SAFETY: as above; the buffer holds the tightly packed image.
                    unsafe {
                        d.cmd_copy_image_to_buffer(
                            slot.cmd,
                            img.image,
                            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                            buf.buffer,
                            &[region],
                        )
                    };
                }
                let to_host = vk::MemoryBarrier::default()
                    .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                    .dst_access_mask(vk::AccessFlags::HOST_READ);
                // SAFETY: as above.
                unsafe {
                    d.cmd_pipeline_barrier(
                        slot.cmd,
                        vk::PipelineStageFlags::TRANSFER,
                        vk::PipelineStageFlags::HOST,
                        vk::DependencyFlags::empty(),
                        &[to_host],
                        &[],
                        &[],
                    )
                };
            }
            // SAFETY: as above; the queue is this host's, used by nobody else now.
            unsafe {
                d.end_command_buffer(slot.cmd)?;
                let cmds = [slot.cmd];
                d.queue_submit(
                    host.queue,
                    &[vk::SubmitInfo::default().command_buffers(&cmds)],
                    slot.fence,
                )?;
            }
        }
        let fences: Vec<_> = slots.iter().map(|s| s.fence).collect();
        // SAFETY: valid fences.
        unsafe { d.wait_for_fences(&fences, true, u64::MAX) }?;
        Ok(())
    })();
    let out = looped.and_then(|()| {
        let bytes: Vec<&[u8]> = readback.iter().map(|b| b.bytes()).collect::<Result<_>>()?;
        Ok(EmbedRun {
            width,
            height,
            frames,
            gbuffer: CpuGBuffer {
                width,
                height,
                position: bytemuck::pod_collect_to_vec(bytes[0]),
                normal: bytemuck::pod_collect_to_vec(bytes[1]),
                tangent: bytemuck::pod_collect_to_vec(bytes[2]),
                material: bytemuck::pod_collect_to_vec(bytes[3]),
            },
            radiance: bytemuck::pod_collect_to_vec(bytes[4]),
            ldr: bytemuck::pod_collect_to_vec(bytes[5]),
            messages: Vec::new(),
            validation: host.validation,
        })
    });
    // Teardown, children first: burnish's pass, then the host's objects, then the
    // context (the host destroys its device afterwards).
    // SAFETY: the device is idle (waited above, or waited here on the error path).
    unsafe {
        let _ = d.device_wait_idle();
    }
    pass.destroy(&ctx);
    for b in readback {
        b.destroy(host);
    }
    for s in slots {
        for img in s.gbuffer {
            img.destroy(host);
        }
        s.output.destroy(host);
        s.ldr.destroy(host);
        // SAFETY: idle device.
        unsafe { d.destroy_fence(s.fence, None) };
    }
    // SAFETY: idle device; command buffers and sets go with their pools.
    unsafe {
        d.destroy_command_pool(cmd_pool, None);
        d.destroy_descriptor_pool(desc_pool, None);
    }
    gbuffer_pipe.destroy(host);
    tonemap_pipe.destroy(host);
    let live = ctx.live_resources();
    let messages = ctx.take_validation_messages();
    drop(ctx);
    let mut out = out?;
    if live != 0 {
        bail!("{live} burnish resources alive after destroy");
    }
    out.messages = messages;
    Ok(out)
}

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| "embed.png".into());
    let frames: u32 = args.next().map_or(Ok(100), |s| s.parse())?;
    let size = args.next().unwrap_or_else(|| "256x256".into());
    let (w, h) = size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)))
        .ok_or_else(|| anyhow!("size '{size}' is not WxH"))?;
    let run = run(frames, w, h, true)?;
    for m in &run.messages {
        eprintln!("{m}");
    }
    let img = image::RgbaImage::from_raw(w, h, run.ldr.concat())
        .context("tone-mapped image of the wrong size")?;
    img.save(&path)?;
    println!(
        "embed: {} frames of {w}x{h}, two in flight, validation {}: {} messages; wrote {path}",
        run.frames,
        if run.validation {
            "on (synchronization)"
        } else {
            "off (layer not installed)"
        },
        run.messages.len()
    );
    if !run.messages.is_empty() {
        bail!("{} validation messages", run.messages.len());
    }
    Ok(())
}
