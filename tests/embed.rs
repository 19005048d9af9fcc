//! burnish embedded in a host's frame (`burnish::embed`), through the host program of
//! `examples/embed.rs`: the image equals the standalone renderer's, the layouts and
//! usage checks, frames in flight with nothing allocated per frame, the caller's
//! allocator, a device without what burnish needs, and `set_materials` / `resize`
//! between frames (the next frames equal the renderer's at the new state).
//!
//! Validation: the host enables the Khronos layer with synchronization validation when
//! it is installed (mandatory when `CI` is set); every message fails the test.

#[path = "../examples/embed.rs"]
mod example;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use ash::vk;
use burnish::embed::{FrameTargets, PassDesc, ShadingPass};
use burnish::render::Renderer;
use burnish::vk::{Context, ContextOptions};
use burnish::Error;
use example::Host;

/// Counts the heap allocations of each thread (Rust's; the Vulkan driver and layers
/// allocate through libc, which is not what "burnish allocates per frame" is about).
/// Per thread, since the other tests run concurrently.
struct Counting;

thread_local! {
    // Const-initialized and without a destructor: touching it never allocates.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

fn count() {
    // `try_with`: during thread teardown the slot may be gone.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: forwards to the system allocator unchanged; the counter has no effect on it.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// [`ContextOptions::for_tests`] on the device `BURNISH_DEVICE` names, if set.
fn test_options() -> ContextOptions {
    ContextOptions {
        device_filter: std::env::var("BURNISH_DEVICE")
            .ok()
            .filter(|s| !s.trim().is_empty()),
        ..ContextOptions::for_tests()
    }
}

fn on_ci() -> bool {
    std::env::var("CI")
        .map(|v| !v.is_empty() && v != "0" && !v.eq_ignore_ascii_case("false"))
        .unwrap_or(false)
}

/// The host, or `None` (printing SKIPPED) without Vulkan off CI.
fn host(validation: bool) -> Option<Host> {
    match Host::new(validation) {
        Ok(h) => {
            if validation && !h.validation {
                assert!(
                    !on_ci(),
                    "CI needs VK_LAYER_KHRONOS_validation for synchronization validation"
                );
                eprintln!("note: validation layer not installed; running without it");
            }
            Some(h)
        }
        Err(e) => {
            assert!(!on_ci(), "no Vulkan host on CI: {e}");
            eprintln!("SKIPPED: no Vulkan host: {e}");
            None
        }
    }
}

#[test]
fn example_frame_equals_the_standalone_renderer() {
    let (w, h, frames) = (64, 48, 100);
    let run = match example::run(frames, w, h, true) {
        Ok(r) => r,
        Err(e) if !on_ci() && format!("{e}").contains("Vulkan") => {
            eprintln!("SKIPPED: {e}");
            return;
        }
        Err(e) => panic!("embed example failed: {e:#}"),
    };
    assert!(
        run.messages.is_empty(),
        "validation messages in the host's frames:\n{}",
        run.messages.join("\n")
    );
    assert!(run.validation || !on_ci());

    let ctx = Context::new(&test_options()).expect("context");
    let renderer = Renderer::new(&ctx).expect("renderer");
    let scene = example::scene(frames - 1, w, h);
    let frame = renderer.shade(&ctx, &scene, &run.gbuffer).expect("shade");
    renderer.destroy(&ctx);
    assert_eq!(ctx.live_resources(), 0);
    assert!(ctx.take_validation_messages().is_empty());

    let max_diff = frame
        .pixels
        .iter()
        .zip(&run.radiance)
        .flat_map(|(a, b)| (0..4).map(move |c| (a[c] - b[c]).abs()))
        .fold(0.0f32, f32::max);
    eprintln!("embedded vs standalone: max |difference| {max_diff:e} over {w}x{h}");
    assert!(max_diff <= 1e-5, "embedded frame differs by {max_diff}");

    // Not a blank frame: the sphere, the ground and the background are all there.
    let ids = &run.gbuffer.material;
    for id in [0, 1, burnish::gbuffer::BACKGROUND_ID] {
        assert!(
            ids.contains(&id),
            "material id {id} missing from the host's G-buffer"
        );
    }
    let lit = run
        .radiance
        .iter()
        .zip(ids)
        .filter(|(p, &id)| id != burnish::gbuffer::BACKGROUND_ID && p[0] + p[1] + p[2] > 1e-3)
        .count();
    assert!(lit * 4 > ids.len() / 4, "only {lit} lit surface pixels");
    // The tone map saw burnish's output: a lit pixel is not black after it.
    let (i, _) = run
        .radiance
        .iter()
        .enumerate()
        .max_by(|a, b| a.1[0].total_cmp(&b.1[0]))
        .unwrap();
    assert!(
        run.ldr[i][0] > 64,
        "tone-mapped brightest pixel {:?}",
        run.ldr[i]
    );
}

/// A host with a burnish context on its device, a pass and one frame slot of images.
struct Rig {
    host: Host,
    ctx: Option<Context>,
    images: Vec<example::HostImage>,
    pool: vk::CommandPool,
    cmds: Vec<vk::CommandBuffer>,
    fences: Vec<vk::Fence>,
}

impl Rig {
    fn new(validation: bool, w: u32, h: u32, slots: usize) -> Option<Rig> {
        let host = host(validation)?;
        let ctx = Context::from_external(host.external()).expect("context on the host device");
        let rgba = vk::Format::R32G32B32A32_SFLOAT;
        // SAMPLED for the frames whose inputs arrive in SHADER_READ_ONLY_OPTIMAL.
        let usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED;
        let mut images = Vec::new();
        for _ in 0..slots {
            for f in [rgba, rgba, rgba, vk::Format::R32_UINT] {
                images.push(host.image(w, h, f, usage).expect("image"));
            }
            images.push(
                host.image(w, h, rgba, burnish::embed::OUTPUT_USAGE)
                    .expect("image"),
            );
        }
        let d = &host.device;
        // SAFETY: valid device and family.
        let (pool, cmds, fences) = unsafe {
            let pool = d
                .create_command_pool(
                    &vk::CommandPoolCreateInfo::default()
                        .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)
                        .queue_family_index(host.queue_family),
                    None,
                )
                .expect("pool");
            let cmds = d
                .allocate_command_buffers(
                    &vk::CommandBufferAllocateInfo::default()
                        .command_pool(pool)
                        .command_buffer_count(slots as u32),
                )
                .expect("cmds");
            let fences = (0..slots)
                .map(|_| {
                    d.create_fence(
                        &vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED),
                        None,
                    )
                    .expect("fence")
                })
                .collect();
            (pool, cmds, fences)
        };
        Some(Rig {
            host,
            ctx: Some(ctx),
            images,
            pool,
            cmds,
            fences,
        })
    }

    fn ctx(&self) -> &Context {
        self.ctx.as_ref().unwrap()
    }

    /// Slot `s`'s targets: inputs in `input_layout`, output UNDEFINED, all left GENERAL.
    fn targets(&self, s: usize, input_layout: vk::ImageLayout) -> FrameTargets {
        let general = vk::ImageLayout::GENERAL;
        let i = &self.images[5 * s..5 * s + 5];
        FrameTargets {
            position: i[0].target(input_layout, general),
            normal: i[1].target(input_layout, general),
            tangent: i[2].target(input_layout, general),
            material: i[3].target(input_layout, general),
            output: i[4].target(vk::ImageLayout::UNDEFINED, general),
            pixel_material: None,
        }
    }

    /// Records the host's part of a frame: moves slot `s`'s G-buffer images from
    /// UNDEFINED to `layout` (what they hold does not matter to these tests).
    fn host_prologue(&self, cmd: vk::CommandBuffer, s: usize, layout: vk::ImageLayout) {
        for img in &self.images[5 * s..5 * s + 4] {
            example::barrier(
                &self.host.device,
                cmd,
                img.image,
                vk::ImageLayout::UNDEFINED,
                layout,
            );
        }
    }

    fn wait(&self) {
        // SAFETY: valid device.
        unsafe { self.host.device.device_wait_idle().unwrap() };
    }

    fn finish(mut self) {
        let d = &self.host.device;
        // SAFETY: idle device, objects of this device.
        unsafe {
            d.device_wait_idle().unwrap();
            for &f in &self.fences {
                d.destroy_fence(f, None);
            }
            d.destroy_command_pool(self.pool, None);
        }
        for img in self.images.drain(..) {
            img.destroy(&self.host);
        }
        let ctx = self.ctx.take().unwrap();
        assert_eq!(
            ctx.live_resources(),
            0,
            "burnish resources alive after destroy"
        );
        let messages = ctx.take_validation_messages();
        drop(ctx);
        self.host.destroy();
        assert!(
            messages.is_empty(),
            "validation messages:\n{}",
            messages.join("\n")
        );
    }
}

fn submit(rig: &Rig, slot: usize, record: impl FnOnce(vk::CommandBuffer)) {
    let d = &rig.host.device;
    let (cmd, fence) = (rig.cmds[slot], rig.fences[slot]);
    // SAFETY: the fence guards the command buffer; the queue is the test's own.
    unsafe {
        d.wait_for_fences(&[fence], true, u64::MAX).unwrap();
        d.reset_fences(&[fence]).unwrap();
        d.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())
            .unwrap();
        record(cmd);
        d.end_command_buffer(cmd).unwrap();
        let cmds = [cmd];
        d.queue_submit(
            rig.host.queue,
            &[vk::SubmitInfo::default().command_buffers(&cmds)],
            fence,
        )
        .unwrap();
    }
}

#[test]
fn wrong_targets_are_errors_before_anything_is_recorded() {
    let Some(rig) = Rig::new(true, 16, 16, 1) else {
        return;
    };
    let scene = example::scene(0, 16, 16);
    let mut pass = ShadingPass::new(rig.ctx(), &PassDesc::new(&scene)).unwrap();
    let general = vk::ImageLayout::GENERAL;
    let good = rig.targets(0, general);
    type Case = (&'static str, fn(&mut FrameTargets), &'static [&'static str]);
    let cases: [Case; 6] = [
        (
            "wrong format",
            |t| t.normal.format = vk::Format::R16G16B16A16_SFLOAT,
            &["caller.normal", "format"],
        ),
        (
            "missing storage usage",
            |t| t.material.usage = vk::ImageUsageFlags::SAMPLED,
            &["caller.material", "STORAGE"],
        ),
        (
            "output without transfer-dst",
            |t| t.output.usage = vk::ImageUsageFlags::STORAGE,
            &["caller.output", "TRANSFER_DST"],
        ),
        (
            "wrong extent",
            |t| t.position.extent.width = 17,
            &["caller.position", "17x16"],
        ),
        (
            "undefined input",
            |t| t.tangent.layout = vk::ImageLayout::UNDEFINED,
            &["caller.tangent", "UNDEFINED"],
        ),
        (
            "undefined final layout",
            |t| t.output.final_layout = vk::ImageLayout::UNDEFINED,
            &["caller.output", "UNDEFINED"],
        ),
    ];
    for (what, spoil, words) in cases {
        let mut t = good;
        spoil(&mut t);
        // The command buffer is not recording: had `record` recorded anything, the
        // validation layer would report it (and the rig's finish fails on messages).
        match pass.record(rig.ctx(), rig.cmds[0], 0, &t, None) {
            Err(Error::InvalidArgument(msg)) => {
                for w in words {
                    assert!(msg.contains(w), "{what}: '{msg}' does not name {w}");
                }
            }
            Err(e) => panic!("{what}: unexpected error {e}"),
            Ok(()) => panic!("{what}: accepted"),
        }
    }
    // The good targets, arriving in GENERAL and in SHADER_READ_ONLY_OPTIMAL.
    for (f, layout) in [general, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL]
        .into_iter()
        .enumerate()
    {
        submit(&rig, 0, |cmd| {
            rig.host_prologue(cmd, 0, layout);
            pass.record(rig.ctx(), cmd, f as u64, &rig.targets(0, layout), None)
                .unwrap();
        });
    }
    rig.wait();
    pass.destroy(rig.ctx());
    rig.finish();
}

#[test]
fn frames_in_flight_allocate_nothing_and_leave_nothing() {
    // Validation off: this loop is about memory, and 10,000 validated frames would
    // take minutes on lavapipe; the other tests cover the frames' synchronization.
    let frames: u64 = std::env::var("EMBED_FRAMES").map_or(10_000, |v| v.parse().unwrap());
    let Some(rig) = Rig::new(std::env::var("EMBED_VALIDATION").is_ok(), 16, 16, 2) else {
        return;
    };
    let report = |rig: &Rig| rig.host.allocator.lock().unwrap().generate_report();
    let host_bytes = report(&rig).total_allocated_bytes;
    let scene = example::scene(0, 16, 16);
    let mut pass = ShadingPass::new(rig.ctx(), &PassDesc::new(&scene)).unwrap();
    // burnish allocates from the caller's allocator, not one of its own.
    let names: Vec<String> = report(&rig)
        .allocations
        .iter()
        .map(|a| a.name.clone())
        .collect();
    for n in ["frame.tiles", "scene.materials", "scene.lights"] {
        assert!(
            names.iter().any(|a| a == n),
            "'{n}' is not in the caller's allocator: {names:?}"
        );
    }
    // The counter counts (so that the zero below can fail).
    let before = allocations();
    drop(std::hint::black_box(vec![1u8; 16]));
    assert!(
        allocations() > before,
        "the allocation counter counts nothing"
    );
    let mut device_bytes = 0;
    let mut allocations_before = 0;
    let started = std::time::Instant::now();
    for f in 0..frames {
        if f == 100 {
            device_bytes = report(&rig).total_allocated_bytes;
            allocations_before = allocations();
        }
        let s = (f % 2) as usize;
        pass.set_camera(example::camera(f as u32));
        submit(&rig, s, |cmd| {
            rig.host_prologue(cmd, s, vk::ImageLayout::GENERAL);
            pass.record(
                rig.ctx(),
                cmd,
                f,
                &rig.targets(s, vk::ImageLayout::GENERAL),
                None,
            )
            .unwrap();
        });
    }
    let allocations = allocations() - allocations_before;
    let elapsed = started.elapsed();
    assert_eq!(
        report(&rig).total_allocated_bytes,
        device_bytes,
        "device memory grew"
    );
    eprintln!(
        "{frames} frames in {elapsed:.2?}: {allocations} heap allocations over frames 100..{frames}"
    );
    assert_eq!(
        allocations, 0,
        "heap allocations while recording and submitting frames"
    );
    rig.wait();
    pass.destroy(rig.ctx());
    assert_eq!(rig.ctx().live_resources(), 0);
    assert_eq!(
        report(&rig).total_allocated_bytes,
        host_bytes,
        "burnish left memory allocated"
    );
    rig.finish();
}

#[test]
fn a_device_without_push_descriptors_is_refused() {
    let Some(host) = host(false) else {
        return;
    };
    let priorities = [1.0f32];
    let queues = [vk::DeviceQueueCreateInfo::default()
        .queue_family_index(host.queue_family)
        .queue_priorities(&priorities)];
    // SAFETY: valid instance and physical device; no extensions.
    let bare = unsafe {
        host.instance.create_device(
            host.physical,
            &vk::DeviceCreateInfo::default().queue_create_infos(&queues),
            None,
        )
    }
    .unwrap();
    let mut ext = host.external();
    ext.device = bare.clone();
    ext.allocator = None;
    // SAFETY: queue 0 of the family was requested.
    ext.queue = unsafe { bare.get_device_queue(host.queue_family, 0) };
    match Context::from_external(ext) {
        Err(Error::NoDevice(msg)) => assert!(msg.contains("VK_KHR_push_descriptor"), "{msg}"),
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("a device without VK_KHR_push_descriptor was accepted"),
    }
    // SAFETY: nothing was created on it.
    unsafe { bare.destroy_device(None) };
    host.destroy();
}

/// burnish's own context (validation as [`ContextOptions::for_tests`]), or `None`
/// (printing SKIPPED) without Vulkan off CI.
fn own_context() -> Option<Context> {
    match Context::new(&test_options()) {
        Ok(c) => Some(c),
        Err(e @ (Error::NoVulkanLoader(_) | Error::NoDevice(_))) if !on_ci() => {
            eprintln!("SKIPPED: {e}");
            None
        }
        Err(e) => panic!("context: {e}"),
    }
}

/// Fails on a live burnish object or a validation message.
fn nothing_left(ctx: &Context) {
    assert_eq!(ctx.live_resources(), 0);
    let messages = ctx.take_validation_messages();
    assert!(messages.is_empty(), "validation:\n{}", messages.join("\n"));
}

#[test]
fn environment_frames_equal_the_renderer_and_strategies_switch_between_frames() {
    use burnish::env::{EnvMap, GpuEnvironment};
    use burnish::pass::environment::{EnvSettings, Strategy};
    use burnish::render::Environment;

    let Some(ctx) = own_context() else {
        return;
    };
    let sun = EnvMap::sun(
        64,
        32,
        glam::DVec3::new(0.3, 0.8, 0.5),
        0.05,
        [2.0e3; 3],
        [0.02, 0.03, 0.05],
    )
    .unwrap();
    let map = GpuEnvironment::upload_with_prefiltered(&ctx, &sun).unwrap();
    let mut scene = burnish::scene::Scene::builtin("default", None).unwrap();
    (scene.width, scene.height) = (48, 32);
    let (w, h) = (scene.width, scene.height);
    let gbuffer = burnish::gbuffer::GBuffer::new(&ctx, w, h).unwrap();
    let output =
        burnish::vk::Image::new_2d(&ctx, w, h, vk::Format::R32G32B32A32_SFLOAT, "test.output")
            .unwrap();
    let targets = FrameTargets::of_images(&gbuffer, &output);
    let mut desc = PassDesc::new(&scene);
    desc.environment = Some(EnvSettings::new(Strategy::Mis, 8));
    desc.timestamps = true;
    let mut pass = ShadingPass::new(&ctx, &desc).unwrap();
    for (f, strategy) in [Strategy::Mis, Strategy::Prefiltered]
        .into_iter()
        .enumerate()
    {
        let settings = EnvSettings::new(strategy, 8);
        let renderer = Renderer::with_environment(&ctx, strategy).unwrap();
        let env = Environment {
            map: &map,
            settings,
        };
        let want = renderer.render_lit(&ctx, &scene, Some(env)).unwrap();
        renderer.destroy(&ctx);
        gbuffer.upload(&ctx, &want.gbuffer).unwrap();
        pass.set_environment(&ctx, Some(settings)).unwrap();
        ctx.one_shot("test.embed", |cmd| {
            pass.record(&ctx, cmd, f as u64, &targets, Some(&map))
        })
        .unwrap();
        let got: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&output.download(&ctx).unwrap());
        let worst = got
            .iter()
            .zip(&want.frame.pixels)
            .flat_map(|(a, b)| (0..4).map(move |c| (a[c] - b[c]).abs()))
            .fold(0.0f32, f32::max);
        let times = pass.stage_times(&ctx, f as u64).unwrap().unwrap();
        eprintln!(
            "{}: embedded vs renderer max |difference| {worst:e}; GPU {:.0} µs",
            strategy.name(),
            times.total() / 1e3
        );
        assert!(worst <= 1e-5, "{}: differs by {worst}", strategy.name());
        assert!(times.environment > 0.0, "no environment time measured");
        // Recording without the map is an error, not a frame without the environment.
        let missing = ctx.one_shot("test.embed", |cmd| {
            pass.record(&ctx, cmd, 0, &targets, None)
        });
        assert!(
            matches!(&missing, Err(Error::InvalidArgument(m)) if m.contains("map")),
            "{missing:?}"
        );
    }
    pass.destroy(&ctx);
    output.destroy(&ctx);
    gbuffer.destroy(&ctx);
    map.destroy(&ctx);
    nothing_left(&ctx);
}

/// Records frame `f` of `pass` over `targets` alone and reads `output` back.
fn embedded_frame(
    ctx: &Context,
    pass: &mut ShadingPass,
    f: u64,
    targets: &FrameTargets,
    output: &burnish::vk::Image,
) -> Vec<[f32; 4]> {
    ctx.one_shot("test.embed", |cmd| pass.record(ctx, cmd, f, targets, None))
        .unwrap();
    bytemuck::pod_collect_to_vec(&output.download(ctx).unwrap())
}

fn worst_difference(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    assert_eq!(a.len(), b.len(), "frames of different sizes");
    a.iter()
        .zip(b)
        .flat_map(|(a, b)| (0..4).map(move |c| (a[c] - b[c]).abs()))
        .fold(0.0f32, f32::max)
}

#[test]
fn set_materials_and_resize_between_frames_give_the_frame_of_the_new_state() {
    let Some(ctx) = own_context() else {
        return;
    };
    // Starts with one GGX material; then the default scene's geometry and its
    // materials of every kind (more than the slots' tables hold, so they regrow and
    // new variants compile); then those reversed (same count: written in place);
    // then a smaller extent.
    let mut first = burnish::scene::Scene::builtin("sphere", None).unwrap();
    (first.width, first.height) = (48, 32);
    let default = burnish::scene::Scene::builtin("default", None).unwrap();
    let every_kind = burnish::scene::Scene {
        primitives: default.primitives.clone(),
        materials: default.materials.clone(),
        ..first.clone()
    };
    assert!(every_kind.materials.len() > first.materials.len());
    let mut reversed = every_kind.clone();
    reversed.materials.reverse();
    let smaller = burnish::scene::Scene {
        width: 40,
        height: 24,
        ..reversed.clone()
    };
    let renderer = Renderer::new(&ctx).unwrap();
    let mut desc = PassDesc::new(&first);
    desc.frames_in_flight = 2;
    let mut pass = ShadingPass::new(&ctx, &desc).unwrap();
    let mut frame = 0u64;
    for (step, scene) in [&first, &every_kind, &reversed, &smaller]
        .into_iter()
        .enumerate()
    {
        match step {
            0 => {}
            1 | 2 => pass.set_materials(&ctx, &scene.materials).unwrap(),
            _ => pass.resize(&ctx, scene.width, scene.height).unwrap(),
        }
        assert_eq!(pass.extent(), (scene.width, scene.height));
        let want = renderer.render(&ctx, scene).unwrap();
        let (w, h) = (scene.width, scene.height);
        let gbuffer = burnish::gbuffer::GBuffer::new(&ctx, w, h).unwrap();
        gbuffer.upload(&ctx, &want.gbuffer).unwrap();
        let output =
            burnish::vk::Image::new_2d(&ctx, w, h, vk::Format::R32G32B32A32_SFLOAT, "test.output")
                .unwrap();
        let targets = FrameTargets::of_images(&gbuffer, &output);
        // Both slots: each brings its own tables up to the new state.
        for _ in 0..2 {
            let got = embedded_frame(&ctx, &mut pass, frame, &targets, &output);
            let worst = worst_difference(&got, &want.frame.pixels);
            eprintln!("step {step}, frame {frame}: max |difference| {worst:e}");
            assert!(
                worst <= 1e-5,
                "step {step}, frame {frame}: the embedded frame differs by {worst}"
            );
            frame += 1;
        }
        // The new materials changed what the frame shows (so the comparison can fail).
        if step == 1 || step == 2 {
            let before = [&first, &every_kind][step - 1];
            let stale = renderer.render(&ctx, before).unwrap();
            assert!(
                worst_difference(&stale.frame.pixels, &want.frame.pixels) > 1e-3,
                "step {step} changed nothing visible"
            );
        }
        output.destroy(&ctx);
        gbuffer.destroy(&ctx);
    }
    pass.destroy(&ctx);
    renderer.destroy(&ctx);
    nothing_left(&ctx);
}

/// Texels of `map` as RGBA32F bytes (alpha 1), as a caller's image holds them.
fn rgba_bytes(map: &burnish::env::EnvMap) -> Vec<u8> {
    let rgba: Vec<[f32; 4]> = map
        .texels()
        .iter()
        .map(|t| [t[0], t[1], t[2], 1.0])
        .collect();
    bytemuck::cast_slice(&rgba).to_vec()
}

/// `v` truncated to a value f16 represents exactly (0 below f16's normal range, clamped
/// to its largest finite value).
fn f16_exact(v: f32) -> f32 {
    if v < 2f32.powi(-14) {
        return 0.0;
    }
    f32::from_bits(v.min(65504.0).to_bits() & !0x1fff)
}

/// The f16 bits of a value [`f16_exact`] returned.
fn f16_bits(v: f32) -> u16 {
    if v == 0.0 {
        return 0;
    }
    let b = v.to_bits();
    let exp = ((b >> 23) & 0xff) as i32 - 127 + 15;
    ((exp as u32) << 10 | ((b >> 13) & 0x3ff)) as u16
}

/// Largest |a - b| over every channel, relative to the largest |b|.
fn worst_relative(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    let peak = b.iter().flatten().fold(0.0f32, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..4).map(move |c| (x[c] - y[c]).abs()))
        .fold(0.0f32, f32::max)
        / peak
}

#[test]
fn a_callers_environment_image_gives_the_frame_of_the_loaded_map_and_follows_its_rewrites() {
    use burnish::env::build::EnvImage;
    use burnish::env::{EnvMap, GpuEnvironment};
    use burnish::pass::environment::{EnvSettings, Strategy};

    // Synchronization validation on (when the layer is installed; mandatory on CI).
    let Some(rig) = Rig::new(true, 8, 8, 1) else {
        return;
    };
    let ctx = rig.ctx();
    let (ew, eh) = (64, 32);
    let sun_at = |d: glam::DVec3| {
        EnvMap::sun(
            ew,
            eh,
            d.normalize(),
            0.08,
            [800.0, 700.0, 500.0],
            [0.05, 0.08, 0.2],
        )
        .unwrap()
    };
    let first = sun_at(glam::DVec3::new(0.3, 0.8, 0.5));
    let second = sun_at(glam::DVec3::new(-0.7, 0.4, -0.3));
    let files = [first.clone(), second.clone()].map(|m| GpuEnvironment::upload(ctx, &m).unwrap());
    let caller =
        burnish::vk::Image::new_2d(ctx, ew, eh, vk::Format::R32G32B32A32_SFLOAT, "test.env")
            .unwrap();
    caller.upload_level(ctx, 0, &rgba_bytes(&first)).unwrap();
    let general = vk::ImageLayout::GENERAL;
    let image = EnvImage {
        image: caller.raw(),
        view: caller.view(),
        format: caller.format(),
        extent: vk::Extent2D {
            width: ew,
            height: eh,
        },
        usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        layout: general,
        final_layout: general,
    };

    let mut scene = burnish::scene::Scene::builtin("default", None).unwrap();
    (scene.width, scene.height) = (48, 32);
    let (w, h) = (scene.width, scene.height);
    let renderer = Renderer::new(ctx).unwrap();
    let cpu = renderer.render(ctx, &scene).unwrap().gbuffer;
    renderer.destroy(ctx);
    let gbuffer = burnish::gbuffer::GBuffer::new(ctx, w, h).unwrap();
    gbuffer.upload(ctx, &cpu).unwrap();
    let output =
        burnish::vk::Image::new_2d(ctx, w, h, vk::Format::R32G32B32A32_SFLOAT, "test.output")
            .unwrap();
    let targets = FrameTargets::of_images(&gbuffer, &output);
    let mut desc = PassDesc::new(&scene);
    desc.environment = Some(EnvSettings::new(Strategy::Mis, 16));
    let mut pass = ShadingPass::new(ctx, &desc).unwrap();
    pass.set_environment_image(ctx, Some((ew, eh))).unwrap();
    let download = |img: &burnish::vk::Image| -> Vec<[f32; 4]> {
        bytemuck::pod_collect_to_vec(&img.download(ctx).unwrap())
    };

    // The same texels as the loaded map: the same frame. mc and fis read the map and
    // its mip chain, which the GPU builds from identical level-0 texels with the same
    // shader in both paths, so they agree to f32 rounding; mis also reads the sampling
    // table, summed in compensated f32 on the GPU and in f64 on the CPU: entries that
    // differ in their last bits move the pdf of low-probability texels a little (7e-6
    // of the peak measured on lavapipe).
    let mut f = 0u64;
    for (strategy, tolerance) in [
        (Strategy::Mc, 1e-6),
        (Strategy::Fis, 1e-6),
        (Strategy::Mis, 1e-4),
        (Strategy::Grid, 1e-6),
    ] {
        pass.set_environment(ctx, Some(EnvSettings::new(strategy, 16)))
            .unwrap();
        ctx.one_shot("test.file", |cmd| {
            pass.record(ctx, cmd, f, &targets, Some(&files[0]))
        })
        .unwrap();
        let want = download(&output);
        f += 1;
        ctx.one_shot("test.caller", |cmd| {
            pass.record_with_environment_image(ctx, cmd, f, &targets, &image)
        })
        .unwrap();
        let got = download(&output);
        f += 1;
        let worst = worst_relative(&got, &want);
        eprintln!(
            "{}: caller image vs loaded map, max |difference| / peak {worst:e}",
            strategy.name()
        );
        assert!(
            worst <= tolerance,
            "{}: differs by {worst} of the peak",
            strategy.name()
        );
    }

    // The caller rewrites its texels: until told, frames keep the old environment (and
    // differ visibly from the new one); after environment_changed they follow.
    pass.set_environment(ctx, Some(EnvSettings::new(Strategy::Mis, 16)))
        .unwrap();
    let frame_of = |pass: &mut ShadingPass, f: u64, env: Option<&GpuEnvironment>| {
        ctx.one_shot("test.frame", |cmd| match env {
            Some(e) => pass.record(ctx, cmd, f, &targets, Some(e)),
            None => pass.record_with_environment_image(ctx, cmd, f, &targets, &image),
        })
        .unwrap();
        download(&output)
    };
    let old = frame_of(&mut pass, f, Some(&files[0]));
    let new = frame_of(&mut pass, f + 1, Some(&files[1]));
    caller.upload_level(ctx, 0, &rgba_bytes(&second)).unwrap();
    let stale = frame_of(&mut pass, f + 2, None);
    let moved = worst_relative(&new, &old);
    assert!(moved > 0.05, "the two maps light the scene alike ({moved})");
    let stale_vs_old = worst_relative(&stale, &old);
    assert!(
        stale_vs_old <= 1e-4,
        "rebuilt without being told ({stale_vs_old})"
    );
    pass.environment_changed();
    let fresh = frame_of(&mut pass, f + 3, None);
    let fresh_vs_new = worst_relative(&fresh, &new);
    eprintln!("after environment_changed: vs the new map {fresh_vs_new:e}; before: vs the old {stale_vs_old:e}, old vs new {moved:e}");
    assert!(
        fresh_vs_new <= 1e-4,
        "did not follow the rewrite ({fresh_vs_new})"
    );

    // Bad images and strategies are errors before anything is recorded (the command
    // buffer is not recording: anything recorded would be a validation message).
    let cmd = rig.cmds[0];
    let mut wrong_format = image;
    wrong_format.format = vk::Format::R8G8B8A8_UNORM;
    let mut no_sampled = image;
    no_sampled.usage = vk::ImageUsageFlags::STORAGE;
    let mut wrong_size = image;
    wrong_size.extent.width = 32;
    let mut undefined = image;
    undefined.layout = vk::ImageLayout::UNDEFINED;
    for (what, bad, word) in [
        ("format", wrong_format, "R8G8B8A8_UNORM"),
        ("usage", no_sampled, "SAMPLED"),
        ("extent", wrong_size, "32x32"),
        ("layout", undefined, "UNDEFINED"),
    ] {
        match pass.record_with_environment_image(ctx, cmd, f, &targets, &bad) {
            Err(Error::InvalidArgument(m)) => {
                assert!(
                    m.contains("caller.environment") && m.contains(word),
                    "{what}: {m}"
                )
            }
            other => panic!("{what}: {other:?}"),
        }
    }
    // An RGBA16F image: the map of its (f16-exact) texels, the same frame.
    let halves: Vec<[f32; 3]> = second.texels().iter().map(|t| t.map(f16_exact)).collect();
    let (half_map, _) = EnvMap::from_texels(ew, eh, halves).unwrap();
    let half_file = GpuEnvironment::upload(ctx, &half_map).unwrap();
    let half_bits: Vec<u16> = half_map
        .texels()
        .iter()
        .flat_map(|t| [f16_bits(t[0]), f16_bits(t[1]), f16_bits(t[2]), 0x3c00])
        .collect();
    let half =
        burnish::vk::Image::new_2d(ctx, ew, eh, vk::Format::R16G16B16A16_SFLOAT, "test.env16")
            .unwrap();
    half.upload_level(ctx, 0, bytemuck::cast_slice(&half_bits))
        .unwrap();
    let half_image = EnvImage {
        image: half.raw(),
        view: half.view(),
        format: half.format(),
        ..image
    };
    let want = frame_of(&mut pass, f + 4, Some(&half_file));
    pass.environment_changed();
    ctx.one_shot("test.half", |cmd| {
        pass.record_with_environment_image(ctx, cmd, f + 5, &targets, &half_image)
    })
    .unwrap();
    let got = download(&output);
    let worst = worst_relative(&got, &want);
    eprintln!("RGBA16F caller image vs the loaded map of its texels: {worst:e}");
    assert!(worst <= 1e-4, "RGBA16F image: differs by {worst}");
    assert!(
        worst_relative(&want, &new) < 0.05,
        "the f16 map is the second map"
    );

    pass.set_environment(ctx, Some(EnvSettings::new(Strategy::Prefiltered, 16)))
        .unwrap();
    match pass.record_with_environment_image(ctx, cmd, f, &targets, &image) {
        Err(Error::InvalidArgument(m)) => assert!(m.contains("prefiltered"), "{m}"),
        other => panic!("prefiltered: {other:?}"),
    }

    pass.destroy(ctx);
    output.destroy(ctx);
    gbuffer.destroy(ctx);
    half.destroy(ctx);
    half_file.destroy(ctx);
    caller.destroy(ctx);
    for e in files {
        e.destroy(ctx);
    }
    rig.finish();
}
