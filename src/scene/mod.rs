//! Scenes: materials, lights, a camera and (for the analytic G-buffer) primitives.
//!
//! # Built-in scenes
//! Every built-in scene is exact geometry that another renderer can reproduce:
//!
//! | scene | geometry | camera | default size |
//! |---|---|---|---|
//! | `sphere` | unit sphere at the origin; tangent along latitude circles around +Y, t ∝ (z, 0, −x) | orthographic from +Z looking at −Z, framing x, y ∈ [−1.1, 1.1] | 512×512 |
//! | `plane` | square y = 0, \|x\|, \|z\| ≤ 2, normal +Y, tangent +X | pinhole at (0, 2, 3) looking at the origin, 45° vertical field of view | 512×512 |
//! | `disc` | disc y = 0, radius 1.5, normal +Y, tangent cross(n, p) (circles: brushed look) | as `plane` | 512×512 |
//! | `default` | eight spheres of radius 0.45, one per BRDF, centres x ∈ {−1.5, −0.5, 0.5, 1.5}, y ∈ {0.5, −0.5}, z = 0 | orthographic from +Z, framing x ∈ [−2, 2], y ∈ [−1, 1] | 1024×512 |
//!
//! The default scene's spheres are laid out in [`BrdfKind::ALL`] order, left to right,
//! top row first: lambert, phong, blinn_phong, banks / ward, ward_gmd,
//! ashikhmin_shirley, ggx_aniso.
//!
//! All built-in scenes are lit by [`default_lights`] unless told otherwise.
//! Tangent handedness is +1 everywhere (bitangent = cross(n, t)).

pub mod gltf;

use glam::{DVec3, Vec3};

use crate::brdf::{BrdfKind, Material};
use crate::gpu::{GpuCamera, GpuLight, GpuPrimitive, GpuView};
use crate::{Error, Result};

/// A light source.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Light {
    /// A point light with radiant intensity in W/sr per channel.
    Point {
        /// World position.
        position: DVec3,
        /// Radiant intensity, W/sr.
        intensity: DVec3,
    },
    /// A spot light (KHR_lights_punctual): a point light whose intensity falls off with
    /// the angle θ from its axis by a² with a = clamp((cos θ − cos outer) /
    /// max(0.001, cos inner − cos outer), 0, 1), the extension's specification.
    Spot {
        /// World position.
        position: DVec3,
        /// Unit direction the light shines along (the cone's axis).
        direction: DVec3,
        /// Radiant intensity on the axis, W/sr.
        intensity: DVec3,
        /// Angle from the axis (radians) up to which the intensity is full.
        inner_cone: f64,
        /// Angle from the axis (radians) beyond which the light is dark.
        outer_cone: f64,
    },
    /// A directional light.
    Directional {
        /// Unit direction towards the light.
        direction: DVec3,
        /// Irradiance on a surface facing the light, W/m².
        irradiance: DVec3,
    },
}

impl Light {
    /// The GPU light-list entry.
    pub fn to_gpu(&self) -> GpuLight {
        let v4 = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32, 0.0];
        match *self {
            Light::Point {
                position,
                intensity,
            } => GpuLight {
                position: v4(position),
                color: v4(intensity),
                kind: 0,
                ..Default::default()
            },
            Light::Directional {
                direction,
                irradiance,
            } => GpuLight {
                position: v4(direction.normalize()),
                color: v4(irradiance),
                kind: 1,
                ..Default::default()
            },
            Light::Spot {
                position,
                direction,
                intensity,
                inner_cone,
                outer_cone,
            } => {
                let scale = 1.0 / (inner_cone.cos() - outer_cone.cos()).max(0.001);
                let axis = direction.normalize();
                GpuLight {
                    position: v4(position),
                    color: v4(intensity),
                    spot: [axis.x as f32, axis.y as f32, axis.z as f32, scale as f32],
                    kind: 2,
                    spot_offset: (-outer_cone.cos() * scale) as f32,
                    ..Default::default()
                }
            }
        }
    }
}

/// A camera. Both kinds shoot one ray through each pixel centre; row 0 is the top.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Camera {
    /// Parallel rays along `forward`, from a plane through `center` spanning
    /// `half_width` × `half_height` world units.
    Orthographic {
        /// Centre of the image plane.
        center: Vec3,
        /// Viewing direction.
        forward: Vec3,
        /// World up (projected onto the image plane).
        up: Vec3,
        /// Half of the framed width.
        half_width: f32,
        /// Half of the framed height.
        half_height: f32,
    },
    /// A pinhole camera at `eye` looking at `target`.
    Pinhole {
        /// Camera position.
        eye: Vec3,
        /// Point looked at.
        target: Vec3,
        /// World up.
        up: Vec3,
        /// Vertical field of view in degrees.
        fov_y_deg: f32,
    },
}

impl Camera {
    /// Generator-side camera for an image of `width` × `height`.
    pub fn to_gpu(&self, width: u32, height: u32, primitive_count: u32) -> GpuCamera {
        let v4 = |v: Vec3| [v.x, v.y, v.z, 0.0];
        let (kind, origin, forward, right, up) = match *self {
            Camera::Orthographic {
                center,
                forward,
                up,
                half_width,
                half_height,
            } => {
                let f = forward.normalize();
                let r = f.cross(up).normalize();
                let u = r.cross(f);
                (0, center, f, r * half_width, u * half_height)
            }
            Camera::Pinhole {
                eye,
                target,
                up,
                fov_y_deg,
            } => {
                let f = (target - eye).normalize();
                let r = f.cross(up).normalize();
                let u = r.cross(f);
                let h = (fov_y_deg.to_radians() * 0.5).tan();
                let aspect = width as f32 / height as f32;
                (1, eye, f, r * (h * aspect), u * h)
            }
        };
        GpuCamera {
            origin: v4(origin),
            forward: v4(forward),
            right: v4(right),
            up: v4(up),
            kind,
            primitive_count,
            width,
            height,
        }
    }

    /// What a shading pass needs to know about the viewer (see [`GpuView`]).
    pub fn eye(&self) -> [f32; 4] {
        match *self {
            Camera::Orthographic { forward, .. } => {
                let d = -forward.normalize();
                [d.x, d.y, d.z, 0.0]
            }
            Camera::Pinhole { eye, .. } => [eye.x, eye.y, eye.z, 1.0],
        }
    }
}

/// An analytic primitive (what the analytic G-buffer generator ray-casts).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Primitive {
    /// A sphere; tangent along latitude circles around +Y.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
        /// Index into the scene's materials.
        material: u32,
    },
    /// A one-sided square with a constant tangent.
    Square {
        /// Centre.
        center: Vec3,
        /// Unit normal (the visible side).
        normal: Vec3,
        /// Unit tangent, perpendicular to the normal.
        tangent: Vec3,
        /// Half of the side length.
        half_size: f32,
        /// Index into the scene's materials.
        material: u32,
    },
    /// A one-sided disc whose tangents run in circles around its centre.
    Disc {
        /// Centre.
        center: Vec3,
        /// Unit normal (the visible side).
        normal: Vec3,
        /// Radius.
        radius: f32,
        /// Index into the scene's materials.
        material: u32,
    },
}

impl Primitive {
    /// The generator's primitive record.
    pub fn to_gpu(&self) -> GpuPrimitive {
        let v4 = |v: Vec3, w: f32| [v.x, v.y, v.z, w];
        match *self {
            Primitive::Sphere {
                center,
                radius,
                material,
            } => GpuPrimitive {
                center: v4(center, radius),
                kind: 0,
                material,
                ..Default::default()
            },
            Primitive::Square {
                center,
                normal,
                tangent,
                half_size,
                material,
            } => GpuPrimitive {
                center: v4(center, half_size),
                normal: v4(normal, 0.0),
                tangent: v4(tangent, 0.0),
                kind: 1,
                material,
                ..Default::default()
            },
            Primitive::Disc {
                center,
                normal,
                radius,
                material,
            } => {
                // Fallback tangent at the exact centre, where cross(n, p) vanishes.
                let t = normal.any_orthonormal_vector();
                GpuPrimitive {
                    center: v4(center, radius),
                    normal: v4(normal, 0.0),
                    tangent: v4(t, 0.0),
                    kind: 2,
                    material,
                    ..Default::default()
                }
            }
        }
    }
}

/// A scene: geometry, camera, materials and lights.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Analytic primitives.
    pub primitives: Vec<Primitive>,
    /// The camera.
    pub camera: Camera,
    /// The material table, indexed by the G-buffer's material id.
    pub materials: Vec<Material>,
    /// The lights.
    pub lights: Vec<Light>,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

/// Names of the built-in scenes.
pub const BUILTIN_SCENES: &[&str] = &["default", "sphere", "plane", "disc"];

/// Three coloured point lights: warm key upper left, cool fill right, dim rim behind-left.
pub fn default_lights() -> Vec<Light> {
    vec![
        Light::Point {
            position: DVec3::new(-3.0, 3.0, 4.0),
            intensity: DVec3::new(30.0, 26.0, 20.0),
        },
        Light::Point {
            position: DVec3::new(4.0, 0.5, 3.0),
            intensity: DVec3::new(8.0, 12.0, 20.0),
        },
        Light::Point {
            position: DVec3::new(-1.0, -3.0, 2.0),
            intensity: DVec3::new(4.0, 6.0, 5.0),
        },
    ]
}

fn front_ortho(half_width: f32, half_height: f32) -> Camera {
    Camera::Orthographic {
        center: Vec3::new(0.0, 0.0, 10.0),
        forward: Vec3::NEG_Z,
        up: Vec3::Y,
        half_width,
        half_height,
    }
}

fn above_pinhole() -> Camera {
    Camera::Pinhole {
        eye: Vec3::new(0.0, 2.0, 3.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_deg: 45.0,
    }
}

impl Scene {
    /// A built-in scene (see the module docs). `material` replaces the material of
    /// the single-object scenes; the default scene has one material per BRDF.
    pub fn builtin(name: &str, material: Option<Material>) -> Result<Scene> {
        let single = material.unwrap_or_else(|| Material::new(BrdfKind::GgxAniso));
        let scene = match name {
            "sphere" => Scene {
                primitives: vec![Primitive::Sphere {
                    center: Vec3::ZERO,
                    radius: 1.0,
                    material: 0,
                }],
                camera: front_ortho(1.1, 1.1),
                materials: vec![single],
                lights: default_lights(),
                width: 512,
                height: 512,
            },
            "plane" => Scene {
                primitives: vec![Primitive::Square {
                    center: Vec3::ZERO,
                    normal: Vec3::Y,
                    tangent: Vec3::X,
                    half_size: 2.0,
                    material: 0,
                }],
                camera: above_pinhole(),
                materials: vec![single],
                lights: default_lights(),
                width: 512,
                height: 512,
            },
            "disc" => Scene {
                primitives: vec![Primitive::Disc {
                    center: Vec3::ZERO,
                    normal: Vec3::Y,
                    radius: 1.5,
                    material: 0,
                }],
                camera: above_pinhole(),
                materials: vec![single],
                lights: default_lights(),
                width: 512,
                height: 512,
            },
            "default" => {
                if material.is_some() {
                    return Err(Error::InvalidArgument(
                        "the default scene has one sphere per BRDF; --brdf/--param apply to sphere, plane and disc".into(),
                    ));
                }
                let primitives = (0..8)
                    .map(|i| Primitive::Sphere {
                        center: Vec3::new(
                            -1.5 + (i % 4) as f32,
                            if i < 4 { 0.5 } else { -0.5 },
                            0.0,
                        ),
                        radius: 0.45,
                        material: i,
                    })
                    .collect();
                Scene {
                    primitives,
                    camera: front_ortho(2.0, 1.0),
                    materials: BrdfKind::ALL
                        .iter()
                        .map(|&k| showcase_material(k))
                        .collect(),
                    lights: default_lights(),
                    width: 1024,
                    height: 512,
                }
            }
            other => {
                return Err(Error::InvalidArgument(format!(
                    "unknown scene '{other}'; built-in scenes: {}",
                    BUILTIN_SCENES.join(", ")
                )))
            }
        };
        Ok(scene)
    }

    /// Checks that the scene can be rendered: a non-empty image, material ids in range.
    pub fn validate(&self) -> Result<()> {
        if self.width == 0 || self.height == 0 || self.width > 16384 || self.height > 16384 {
            return Err(Error::InvalidArgument(format!(
                "image size {}x{} must be between 1x1 and 16384x16384",
                self.width, self.height
            )));
        }
        for (i, p) in self.primitives.iter().enumerate() {
            let m = match *p {
                Primitive::Sphere { material, .. }
                | Primitive::Square { material, .. }
                | Primitive::Disc { material, .. } => material,
            };
            if m as usize >= self.materials.len() {
                return Err(Error::InvalidArgument(format!(
                    "primitive {i} uses material {m}, but the scene has {} materials",
                    self.materials.len()
                )));
            }
        }
        Ok(())
    }

    /// The view record the shading passes read.
    pub fn view(&self) -> GpuView {
        GpuView {
            eye: self.camera.eye(),
            width: self.width,
            height: self.height,
            light_count: self.lights.len() as u32,
            material_count: self.materials.len() as u32,
            ..Default::default()
        }
    }
}

/// Parameters that show each BRDF's character in the default scene.
pub fn showcase_material(kind: BrdfKind) -> Material {
    let mut m = Material::new(kind);
    let p = &mut m.params;
    match kind {
        BrdfKind::Lambert => p.kd = DVec3::new(0.7, 0.5, 0.3),
        BrdfKind::Phong | BrdfKind::BlinnPhong => {
            p.kd = DVec3::new(0.3, 0.05, 0.05);
            p.ks = DVec3::splat(0.6);
            p.n = 80.0;
        }
        BrdfKind::Banks => {
            p.kd = DVec3::new(0.15, 0.1, 0.3);
            p.ks = DVec3::splat(0.5);
            p.n = 40.0;
        }
        BrdfKind::Ward | BrdfKind::WardGmd => {
            p.kd = DVec3::new(0.05, 0.1, 0.2);
            p.ks = DVec3::splat(0.4);
            p.alpha_x = 0.05;
            p.alpha_y = 0.3;
        }
        BrdfKind::AshikhminShirley => {
            p.rd = DVec3::new(0.2, 0.3, 0.1);
            p.rs = DVec3::splat(0.3);
            p.nu = 1000.0;
            p.nv = 20.0;
        }
        BrdfKind::GgxAniso => {
            p.kd = DVec3::new(0.02, 0.02, 0.02);
            p.f0 = DVec3::new(0.95, 0.64, 0.54);
            p.alpha_x = 0.05;
            p.alpha_y = 0.3;
        }
        // Its maps are its parameters (src/brdf/factorized.rs).
        BrdfKind::Factorized => {}
    }
    m
}
