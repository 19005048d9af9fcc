//! The `prefiltered` strategy (split-sum) on lavapipe: its tables against f64
//! integrations, white furnaces, and robustness on a sun map. The strategy is biased
//! on purpose; the furnace prints how far each BRDF's equivalent GGX lobe lands from
//! the f64 directional albedo.

mod common;

use burnish::brdf::frame::Frame;
use burnish::brdf::{BrdfKind, Material};
use burnish::env::prefilter::{self, Irradiance, Prefiltered};
use burnish::env::{EnvMap, GpuEnvMap, GpuEnvironment};
use burnish::gbuffer::{CpuGBuffer, GBuffer};
use burnish::pass::environment::{EnvSettings, EnvironmentPass, Strategy};
use burnish::pass::tiles::TileBins;
use burnish::pass::{Coverage, SceneTables};
use burnish::vk::{raw, Context, Image};
use common::Gpu;
use glam::{DVec2, DVec3, DVec4};

/// Directional albedo ∫ f cos θi dωi in f64: importance sampling on a 256×256
/// stratified grid of u (cell centres).
fn albedo(m: &Material, wo: DVec3) -> DVec3 {
    albedo_k(m, wo, 256)
}

/// [`albedo`] on a k×k grid.
fn albedo_k(m: &Material, wo: DVec3, k: usize) -> DVec3 {
    let mut sum = DVec3::ZERO;
    for i in 0..k {
        for j in 0..k {
            let u = DVec2::new((i as f64 + 0.5) / k as f64, (j as f64 + 0.5) / k as f64);
            if let Some(s) = m.sample(wo, u) {
                sum += s.weight;
            }
        }
    }
    sum / (k * k) as f64
}

/// A G-buffer of `count` pixels in one row, orthographic view from +Z (eye = (0, 0, 1,
/// 0)), pixel i with a normal tilted by θi from +Z, θ spanning [0°, 85°] at varied
/// azimuths, and a tangent ⟂ n. Returns the G-buffer and each pixel's local wo.
fn tilted_gbuffer(count: u32, material: u32) -> (CpuGBuffer, Vec<DVec3>) {
    let mut g = CpuGBuffer::background(count, 1);
    let mut wos = Vec::new();
    for i in 0..count as usize {
        let theta = 85f64.to_radians() * i as f64 / (count - 1) as f64;
        let phi = 2.399963 * i as f64;
        let n = DVec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        );
        let t = n.any_orthonormal_vector();
        g.position[i] = [0.0, 0.0, 0.0, 1.0];
        g.normal[i] = [n.x as f32, n.y as f32, n.z as f32, 0.0];
        g.tangent[i] = [t.x as f32, t.y as f32, t.z as f32, 1.0];
        g.material[i] = material;
        let f = Frame::new(
            DVec3::new(n.x as f32 as f64, n.y as f32 as f64, n.z as f32 as f64),
            DVec4::new(t.x as f32 as f64, t.y as f32 as f64, t.z as f32 as f64, 1.0),
        )
        .unwrap();
        wos.push(f.to_local(DVec3::Z));
    }
    (g, wos)
}

/// Runs the pass (its uber variant, over the whole image) on `cpu` with `materials`;
/// returns the output texels.
fn shade(
    ctx: &Context,
    pass: &EnvironmentPass,
    env: &GpuEnvironment,
    materials: &[Material],
    cpu: &CpuGBuffer,
) -> Vec<[f32; 4]> {
    let gbuffer = GBuffer::new(ctx, cpu.width, cpu.height).unwrap();
    gbuffer.upload(ctx, cpu).unwrap();
    let tables = SceneTables::new(ctx, materials, &[]).unwrap();
    let tiles = TileBins::new(ctx, cpu.width, cpu.height).unwrap();
    let out = Image::new_2d(
        ctx,
        cpu.width,
        cpu.height,
        raw::Format::R32G32B32A32_SFLOAT,
        "prefiltered out",
    )
    .unwrap();
    pass.prepare(ctx, None, false).unwrap();
    ctx.one_shot("prefiltered test", |cmd| {
        pass.record(
            ctx,
            cmd,
            &gbuffer,
            &tables,
            &tiles,
            materials.len() as u32,
            [0.0, 0.0, 1.0, 0.0],
            env,
            &EnvSettings::new(Strategy::Prefiltered, 1),
            &out,
            Coverage::Image(None),
        )
    })
    .unwrap();
    let px: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&out.download(ctx).unwrap());
    out.destroy(ctx);
    tiles.destroy(ctx);
    tables.destroy(ctx);
    gbuffer.destroy(ctx);
    px
}

#[test]
fn sh9_irradiance_of_a_constant_map_is_pi_l() {
    let l = [0.7f32, 0.5, 0.3];
    for (w, h) in [(64, 32), (37, 19), (256, 128)] {
        let map = EnvMap::constant(l, w, h).unwrap();
        let sh = Irradiance::from_map(&map);
        for n in [
            DVec3::Y,
            -DVec3::Y,
            DVec3::X,
            DVec3::new(0.3, -0.5, 0.8).normalize(),
            DVec3::new(-0.9, 0.1, -0.2).normalize(),
        ] {
            let e = sh.eval(n);
            for c in 0..3 {
                let want = std::f64::consts::PI * l[c] as f64;
                assert!(
                    (e[c] - want).abs() <= 1e-5 * want,
                    "{w}x{h} n={n}: E = {} want {want}",
                    e[c]
                );
            }
        }
    }
}

#[test]
fn sh9_irradiance_of_a_half_lit_sky_matches_the_exact_integral() {
    // Upper hemisphere radiance 1, lower 0: E(n) = π (1 + n.y) / 2 exactly, which is
    // band-limited to l ≤ 1 (SH9 holds it exactly, up to the projection of the map).
    let (w, h) = (128u32, 64u32);
    let texels = (0..w * h)
        .map(|i| if i / w < h / 2 { [1.0; 3] } else { [0.0; 3] })
        .collect();
    let (map, _) = EnvMap::from_texels(w, h, texels).unwrap();
    let sh = Irradiance::from_map(&map);
    for n in [DVec3::Y, DVec3::X, DVec3::new(0.3, -0.5, 0.8).normalize()] {
        let want = std::f64::consts::PI * 0.5 * (1.0 + n.y);
        let got = sh.eval(n).x;
        assert!((got - want).abs() < 1e-9, "n={n}: {got} vs {want}");
    }
}

#[test]
fn dfg_table_matches_f64_albedo_integration() {
    let gpu = Gpu::new();
    let map = EnvMap::constant([1.0; 3], 32, 16).unwrap();
    let env = GpuEnvMap::upload(&gpu, &map).unwrap();
    let pre = Prefiltered::build(&gpu, &env, &map).unwrap();
    let table = pre.download_dfg(&gpu).unwrap();
    assert_eq!(table, prefilter::dfg_table(), "uploaded table");
    let k = prefilter::DFG_SIZE as usize;
    let mut worst = 0.0f64;
    // (n·v texel, roughness texel): grazing to normal view, smooth to rough.
    for (i, j) in [
        (2, 40),
        (10, 20),
        (32, 32),
        (63, 63),
        (50, 12),
        (20, 55),
        (5, 63),
    ] {
        let nv = (i as f64 + 0.5) / k as f64;
        let r = (j as f64 + 0.5) / k as f64;
        let wo = DVec3::new((1.0 - nv * nv).sqrt(), 0.0, nv);
        let mut m = Material::new(BrdfKind::GgxAniso);
        m.params.kd = DVec3::ZERO;
        (m.params.alpha_x, m.params.alpha_y) = (r * r, r * r);
        m.params.f0 = DVec3::ONE;
        let a_plus_b = albedo_k(&m, wo, 1024).x;
        m.params.f0 = DVec3::ZERO;
        let b = albedo_k(&m, wo, 1024).x;
        let t = table[j * k + i];
        let err = (t[0] as f64 - (a_plus_b - b))
            .abs()
            .max((t[1] as f64 - b).abs());
        println!(
            "n.v {nv:.3} r {r:.3}: A {:.5} B {:.5} vs f64 {:.5} {:.5}",
            t[0],
            t[1],
            a_plus_b - b,
            b
        );
        worst = worst.max(err);
    }
    println!("DFG worst absolute error {worst:.2e}");
    assert!(worst <= 1e-3, "DFG error {worst:e}");
    pre.destroy(&gpu);
    env.destroy(&gpu);
}

#[test]
fn prefiltered_chain_of_a_constant_map_is_constant() {
    let gpu = Gpu::new();
    let l = [0.7f32, 0.5, 0.3];
    let map = EnvMap::constant(l, 64, 32).unwrap();
    let env = GpuEnvMap::upload(&gpu, &map).unwrap();
    let pre = Prefiltered::build(&gpu, &env, &map).unwrap();
    assert_eq!(pre.levels, prefilter::LEVELS);
    for level in 0..pre.levels {
        let texels = pre.download_level(&gpu, level).unwrap();
        let worst = texels
            .iter()
            .flat_map(|t| (0..3).map(move |c| ((t[c] - l[c]) / l[c]).abs()))
            .fold(0.0f32, f32::max);
        println!("level {level}: worst relative deviation {worst:.2e}");
        assert!(worst <= 1e-5, "level {level}: {worst:e}");
    }
    pre.destroy(&gpu);
    env.destroy(&gpu);
}

/// Every BRDF kind once, energy-conserving, as in tests/environment.rs.
fn furnace_materials() -> Vec<Material> {
    let mut out = Vec::new();
    let mut m = Material::new(BrdfKind::Lambert);
    m.params.kd = DVec3::splat(0.8);
    out.push(m);
    let mut m = Material::new(BrdfKind::GgxAniso);
    (m.params.kd, m.params.f0) = (DVec3::ZERO, DVec3::new(0.9, 0.6, 0.3));
    (m.params.alpha_x, m.params.alpha_y) = (0.3, 0.3);
    out.push(m);
    let mut m = Material::new(BrdfKind::GgxAniso);
    (m.params.kd, m.params.f0) = (DVec3::splat(0.1), DVec3::splat(0.8));
    (m.params.alpha_x, m.params.alpha_y) = (0.05, 0.05);
    out.push(m);
    let mut m = Material::new(BrdfKind::GgxAniso);
    (m.params.kd, m.params.f0) = (DVec3::splat(0.1), DVec3::splat(0.8));
    (m.params.alpha_x, m.params.alpha_y) = (0.3, 0.5);
    out.push(m);
    let mut m = Material::new(BrdfKind::Phong);
    (m.params.kd, m.params.ks, m.params.n) = (DVec3::splat(0.3), DVec3::splat(0.6), 20.0);
    out.push(m);
    let mut m = Material::new(BrdfKind::BlinnPhong);
    (m.params.kd, m.params.ks, m.params.n) = (DVec3::splat(0.3), DVec3::splat(0.6), 50.0);
    out.push(m);
    let mut m = Material::new(BrdfKind::Banks);
    (m.params.kd, m.params.ks, m.params.n) = (DVec3::splat(0.3), DVec3::splat(0.6), 20.0);
    out.push(m);
    let mut m = Material::new(BrdfKind::Ward);
    (m.params.kd, m.params.ks) = (DVec3::splat(0.2), DVec3::splat(0.7));
    (m.params.alpha_x, m.params.alpha_y) = (0.25, 0.45);
    out.push(m);
    let mut m = Material::new(BrdfKind::WardGmd);
    (m.params.kd, m.params.ks) = (DVec3::splat(0.2), DVec3::splat(0.7));
    (m.params.alpha_x, m.params.alpha_y) = (0.25, 0.45);
    out.push(m);
    let mut m = Material::new(BrdfKind::AshikhminShirley);
    (m.params.rd, m.params.rs, m.params.nu, m.params.nv) =
        (DVec3::splat(0.3), DVec3::splat(0.4), 10.0, 40.0);
    out.push(m);
    out
}

#[test]
fn white_furnace_lambert_is_kd_and_ggx_is_its_albedo() {
    let gpu = Gpu::new();
    let map = EnvMap::constant([1.0; 3], 64, 32).unwrap();
    let env = GpuEnvironment::upload_with_prefiltered(&gpu, &map).unwrap();
    let pass = EnvironmentPass::new(&gpu, Strategy::Prefiltered).unwrap();
    let materials = furnace_materials();
    let count = 24;
    for (id, m) in materials.iter().enumerate() {
        let (g, wos) = tilted_gbuffer(count, id as u32);
        let px = shade(&gpu, &pass, &env, &materials, &g);
        let mut worst_rel = 0.0f64;
        let mut worst_abs = 0.0f64;
        let mut worst_nv = 1.0f64;
        for (p, wo) in px.iter().zip(&wos) {
            let want = albedo(m, *wo);
            for c in 0..3 {
                assert!(p[c].is_finite() && p[c] >= 0.0, "{}: {p:?}", m.kind.name());
                let d = (p[c] as f64 - want[c]).abs();
                worst_abs = worst_abs.max(d);
                if d / want[c] > worst_rel {
                    (worst_rel, worst_nv) = (d / want[c], wo.z);
                }
            }
            if m.kind == BrdfKind::Lambert {
                for c in 0..3 {
                    assert!((p[c] - 0.8).abs() <= 1e-3, "lambert: {p:?}");
                }
            }
        }
        println!(
            "{:>18} α=({:.2},{:.2}): furnace vs f64 albedo: worst relative {worst_rel:.2e} (at n·v {worst_nv:.3}), absolute {worst_abs:.2e}",
            m.kind.name(),
            m.params.alpha_x,
            m.params.alpha_y
        );
        let bound = mapping_bound(m);
        assert!(
            worst_rel <= bound,
            "{}: the equivalent GGX lobe is {worst_rel:.3} off the albedo (bound {bound})",
            m.kind.name()
        );
        // Isotropic GGX: only the table's bilinear interpolation and f32 differ from the
        // exact albedo (the prefiltered chain of a constant map is the constant).
        if m.kind == BrdfKind::GgxAniso && m.params.alpha_x == m.params.alpha_y {
            assert!(worst_abs <= GGX_FURNACE_TOLERANCE, "ggx: {worst_abs:e}");
        }
    }
    pass.destroy(&gpu);
    env.destroy(&gpu);
}

/// Bound of the furnace's worst relative error per BRDF: the mapping to an equivalent
/// GGX lobe (src/pass/prefiltered.rs) matches a lobe's width, not its directional
/// albedo, which the constant map measures alone. Measured (24 views, n·v down to
/// 0.09), each bound about 1.25× it:
fn mapping_bound(m: &Material) -> f64 {
    match m.kind {
        BrdfKind::Lambert => 1e-6,
        // Isotropic: the DFG table only (GGX_FURNACE_TOLERANCE bounds it absolutely).
        // Anisotropic (0.3, 0.5), 3.8%: the DFG table is isotropic, at α = (αx+αy)/2.
        BrdfKind::GgxAniso => 0.05,
        // 119% and 160% at grazing view: normalized Phong and Blinn-Phong have no
        // microfacet 1/(4 cos θi cos θo) term, so there their lobes, near the horizon,
        // weigh cos θi → 0 and their albedo falls far below GGX's A + B.
        BrdfKind::Phong => 1.5,
        BrdfKind::BlinnPhong => 2.0,
        // 33%: an unnormalized fibre lobe, scaled by 2/(n+2) as a whole.
        BrdfKind::Banks => 0.42,
        // 146% and 9.5%: Ward's and Ward–GMD's normalizations are not GGX's A + B.
        BrdfKind::Ward => 1.8,
        BrdfKind::WardGmd => 0.12,
        // 41%: its Schlick-weighted lobe and coupled diffuse term are not GGX's.
        BrdfKind::AshikhminShirley => 0.52,
        // The prefiltered strategy refuses factorized materials (src/render.rs).
        BrdfKind::Factorized => unreachable!("not in BrdfKind::ALL"),
    }
}

/// Absolute tolerance of the isotropic-GGX furnace (albedo ≤ 1): the split-sum
/// factorization is exact for a constant map, leaving the bilinear interpolation of
/// the 64² DFG table in n·v and roughness (largest at grazing view and low
/// roughness, where A changes fastest). Measured: 7.2e-4 at α = 0.3, 1.8e-3 at α = 0.05.
const GGX_FURNACE_TOLERANCE: f64 = 5e-3;

#[test]
fn sun_map_output_is_finite_and_non_negative() {
    let gpu = Gpu::new();
    let sun = common::sun_map();
    let env = GpuEnvironment::upload_with_prefiltered(&gpu, &sun).unwrap();
    let pre = env.prefiltered.as_ref().unwrap();
    for level in 0..pre.levels {
        let texels = pre.download_level(&gpu, level).unwrap();
        assert!(
            texels
                .iter()
                .flat_map(|t| t[..3].iter())
                .all(|v| v.is_finite() && *v >= 0.0),
            "level {level}"
        );
    }
    let pass = EnvironmentPass::new(&gpu, Strategy::Prefiltered).unwrap();
    let mut materials = furnace_materials();
    let mut g = Material::new(BrdfKind::GgxAniso);
    (g.params.alpha_x, g.params.alpha_y) = (0.01, 0.05);
    materials.push(g);
    for (id, m) in materials.iter().enumerate() {
        let (gb, _) = tilted_gbuffer(32, id as u32);
        let px = shade(&gpu, &pass, &env, &materials, &gb);
        for p in &px {
            for &v in &p[..3] {
                assert!(v.is_finite() && v >= 0.0, "{}: {v}", m.kind.name());
            }
        }
    }
    pass.destroy(&gpu);
    env.destroy(&gpu);
}

/// A map of a few soft coloured patches on a dim sky gradient: direction matters
/// (unlike the constant furnace map), and it is smooth enough for the 256×128
/// prefiltered chain and a 96² stratified f64 integration.
fn patchy_map() -> EnvMap {
    let (w, h) = (128u32, 64u32);
    let patches = [
        (DVec3::new(0.0, 0.2, 1.0), DVec3::new(6.0, 1.0, 0.3), 0.05),
        (DVec3::new(0.7, 0.4, 0.5), DVec3::new(0.4, 4.0, 0.8), 0.03),
        (DVec3::new(-0.6, 0.5, 0.4), DVec3::new(0.5, 0.8, 5.0), 0.04),
        (DVec3::new(0.3, -0.6, 0.7), DVec3::new(3.0, 3.0, 0.5), 0.03),
        (DVec3::new(-0.2, 0.9, -0.3), DVec3::new(2.0, 2.0, 2.0), 0.06),
    ];
    let mut texels = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let uv = DVec2::new((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
            let d = burnish::env::uv_to_direction(uv);
            let mut l = DVec3::new(0.1, 0.15, 0.25) * (0.5 + 0.5 * d.y.max(0.0));
            for (c, rgb, width) in patches {
                l += rgb * (-(1.0 - d.dot(c.normalize())) / width).exp();
            }
            texels.push([l.x as f32, l.y as f32, l.z as f32]);
        }
    }
    EnvMap::from_texels(w, h, texels).unwrap().0
}

/// The visible half of a sphere seen along −Z (eye (0, 0, 1, 0)): pixels of a 20×20
/// grid inside the disc, normal n = (x, y, √(1 − x² − y²)), tangent along the
/// latitude (Y × n). Returns the G-buffer and each pixel's frame.
fn sphere_gbuffer(material: u32) -> (CpuGBuffer, Vec<Frame>) {
    let k = 20usize;
    let mut pts = Vec::new();
    for j in 0..k {
        for i in 0..k {
            let x = (i as f64 + 0.5) / k as f64 * 2.0 - 1.0;
            let y = (j as f64 + 0.5) / k as f64 * 2.0 - 1.0;
            if x * x + y * y < 0.97 {
                pts.push((x, y));
            }
        }
    }
    let mut g = CpuGBuffer::background(pts.len() as u32, 1);
    let mut frames = Vec::new();
    for (i, (x, y)) in pts.into_iter().enumerate() {
        let n = DVec3::new(x, y, (1.0 - x * x - y * y).sqrt());
        let t = DVec3::Y.cross(n).normalize();
        let n32 = [n.x as f32, n.y as f32, n.z as f32];
        let t32 = [t.x as f32, t.y as f32, t.z as f32];
        g.position[i] = [0.0, 0.0, 0.0, 1.0];
        g.normal[i] = [n32[0], n32[1], n32[2], 0.0];
        g.tangent[i] = [t32[0], t32[1], t32[2], 1.0];
        g.material[i] = material;
        let f64v = |a: [f32; 3]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
        let tt = f64v(t32);
        frames.push(Frame::new(f64v(n32), DVec4::new(tt.x, tt.y, tt.z, 1.0)).unwrap());
    }
    (g, frames)
}

/// ∫ f cos θi L(ωi) dωi in f64: the BRDF's own importance sampling on a 96² grid of
/// stratum centres, with the CPU twin of the GPU's bilinear lookup.
fn convolve_f64(m: &Material, frame: &Frame, wo: DVec3, map: &EnvMap) -> DVec3 {
    let k = 96usize;
    let mut sum = DVec3::ZERO;
    for i in 0..k {
        for j in 0..k {
            let u = DVec2::new((i as f64 + 0.5) / k as f64, (j as f64 + 0.5) / k as f64);
            if let Some(s) = m.sample(wo, u) {
                sum += s.weight * map.radiance(frame.to_world(s.wi));
            }
        }
    }
    sum / (k * k) as f64
}

fn rel_rmse(x: &[[f32; 4]], truth: &[DVec3]) -> f64 {
    let (mut se, mut sr) = (0.0, 0.0);
    for (p, t) in x.iter().zip(truth) {
        for c in 0..3 {
            se += (p[c] as f64 - t[c]).powi(2);
            sr += t[c] * t[c];
        }
    }
    (se / sr).sqrt()
}

/// The anisotropic lookup (bent normal, tests the code of
/// `shaders/pass/env_prefiltered.comp` that a constant map cannot) against an f64
/// convolution of a map with structure, for anisotropic GGX of geometric-mean α 0.15
/// at αx/αy = 1.05, 1.2, 2 and 4, both axes: it must beat the plain isotropic lookup
/// of α = √(αx·αy) on the same truth at every ratio. With Filament's full bend it
/// did not (0.103, 0.370, 0.598 at ratios 1.2, 2, 4 against 0.090, 0.171, 0.321).
#[test]
fn anisotropic_lookup_beats_the_isotropic_floor_on_a_patchy_map() {
    let gpu = Gpu::new();
    let map = patchy_map();
    let env = GpuEnvironment::upload_with_prefiltered(&gpu, &map).unwrap();
    let ggx = |ax: f64, ay: f64| {
        let mut m = Material::new(BrdfKind::GgxAniso);
        (m.params.kd, m.params.f0) = (DVec3::ZERO, DVec3::ONE);
        (m.params.alpha_x, m.params.alpha_y) = (ax, ay);
        m
    };
    let g = 0.15f64;
    let ratios = [1.05f64, 1.2, 2.0, 4.0];
    let mut materials = vec![ggx(g, g)];
    for ratio in ratios {
        let (a, b) = (g * ratio.sqrt(), g / ratio.sqrt());
        materials.push(ggx(a, b));
        materials.push(ggx(b, a));
    }
    let pass = EnvironmentPass::new(&gpu, Strategy::Prefiltered).unwrap();
    let iso = shade(&gpu, &pass, &env, &materials, &sphere_gbuffer(0).0);
    for (id, m) in materials.iter().enumerate().skip(1) {
        let (gb, frames) = sphere_gbuffer(id as u32);
        let mp = Material {
            kind: m.kind,
            params: m.params.rounded_to_f32(),
        };
        let truth: Vec<DVec3> = frames
            .iter()
            .map(|f| convolve_f64(&mp, f, f.to_local(DVec3::Z), &map))
            .collect();
        let px = shade(&gpu, &pass, &env, &materials, &gb);
        assert!(px.iter().flatten().all(|v| v.is_finite() && *v >= 0.0));
        let (aniso, floor) = (rel_rmse(&px, &truth), rel_rmse(&iso, &truth));
        println!(
            "αx/αy = {:.2} (αx {:.4}, αy {:.4}): relative RMSE against f64 {aniso:.4}, isotropic lookup {floor:.4}",
            m.params.alpha_x / m.params.alpha_y,
            m.params.alpha_x,
            m.params.alpha_y
        );
        assert!(
            aniso < floor,
            "αx {} αy {}: the anisotropic lookup ({aniso:.4}) is worse than ignoring the anisotropy ({floor:.4})",
            m.params.alpha_x,
            m.params.alpha_y
        );
    }
    pass.destroy(&gpu);
    env.destroy(&gpu);
}

/// A factored BRDF's prefiltered lobe (fitted to q's median slopes, with its tabulated
/// albedo; src/brdf/factorized.rs) against the f64 convolution of the same factored
/// BRDF on the patchy map, beside the analytic GGX it was factored from with its
/// hand mapping (src/pass/prefiltered.rs) against its own convolution: the fitted lobe
/// must be about as good an approximation (within 1.25× the analytic error; measured
/// 0.97×), and the lobe fitted to the factored q must be GGX's own (αx, αy) within 10 %
/// (measured 2.2 % and 0.4 %).
#[test]
fn factored_lobe_approximates_as_well_as_the_analytic_mapping() {
    use burnish::brdf::factorized;
    use burnish::factor::{self, Options};
    let gpu = Gpu::new();
    let map = patchy_map();
    let env = GpuEnvironment::upload_with_prefiltered(&gpu, &map).unwrap();
    let mut ggx = Material::new(BrdfKind::GgxAniso);
    (ggx.params.kd, ggx.params.f0) = (DVec3::ZERO, DVec3::ONE);
    (ggx.params.alpha_x, ggx.params.alpha_y) = (0.3, 0.15);
    let ggx = Material {
        kind: ggx.kind,
        params: ggx.params.rounded_to_f32(),
    };
    let (f, _) = factor::factor_cached(&ggx, &Options::new(32)).unwrap();
    let table = std::sync::Arc::new(f.table().unwrap());
    let lobe = table.lobe;
    let factored = factorized::material(table);
    let materials = vec![ggx, factored];
    let pass = EnvironmentPass::new(&gpu, Strategy::Prefiltered).unwrap();
    let mut errors = Vec::new();
    for (id, m) in materials.iter().enumerate() {
        let (gb, frames) = sphere_gbuffer(id as u32);
        let truth: Vec<DVec3> = frames
            .iter()
            .map(|f| convolve_f64(m, f, f.to_local(DVec3::Z), &map))
            .collect();
        let px = shade(&gpu, &pass, &env, &materials, &gb);
        assert!(px.iter().flatten().all(|v| v.is_finite() && *v >= 0.0));
        errors.push(rel_rmse(&px, &truth));
    }
    pass.destroy(&gpu);
    env.destroy(&gpu);
    println!(
        "GGX (0.3, 0.15): analytic mapping {:.4}, factored 32² (fitted lobe {:.4}, {:.4}) {:.4} relative RMSE against their f64 convolutions",
        errors[0], lobe[0], lobe[1], errors[1]
    );
    assert!(
        (lobe[0] as f64 / 0.3 - 1.0).abs() < 0.1 && (lobe[1] as f64 / 0.15 - 1.0).abs() < 0.1,
        "fitted lobe {lobe:?} for GGX (0.3, 0.15)"
    );
    assert!(
        errors[1] < 1.25 * errors[0],
        "the factored lobe ({:.4}) is much worse than the analytic mapping ({:.4})",
        errors[1],
        errors[0]
    );
}
