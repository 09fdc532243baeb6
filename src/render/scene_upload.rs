//! A scene's GPU buffers: geometry in BVH order, materials, punctual lights and
//! the power-sampled list of emissive triangles.

use super::bindings::Binding;
use crate::accel::{BvhStats, GpuGeometry};
use crate::error::{Error, Result};
use crate::gpu_types::*;
use crate::scene::{Camera, LightKind, Procedural, Scene, ShapeKind, Wrap, MATERIAL_TEXTURE_SLOTS};
use crate::vk::{Buffer, CommandContext, DeviceInfo};
use glam::Vec3;
use std::time::Duration;

pub struct GpuScene {
    pub name: String,
    pub camera: Camera,
    pub background: Vec3,
    /// The scene's fog (RenderOptions::fog overrides it).
    pub fog: Option<crate::scene::Fog>,
    pub bvh: BvhStats,
    /// The acceleration structure the geometry was uploaded in, and its build.
    pub accel: crate::accel::AccelStats,
    /// The two-level BVH's report (an instanced scene), None otherwise.
    pub two_level: Option<crate::accel::TwoLevelStats>,
    pub triangle_count: usize,
    pub sphere_count: usize,
    pub light_count: u32,
    pub emitter_count: u32,
    /// Sum of the emitters' luminance x area x sides.
    pub emitter_power: f32,
    /// The lights' photon power W (photon_power), and the scene's bounding
    /// sphere (centre, radius; infinite planes not counted).
    pub photon_power: f32,
    pub bounding_sphere: [f32; 4],
    /// Bytes uploaded for this scene.
    pub bytes: u64,
    pub upload_time: Duration,
    nodes: Buffer,
    leaf_prims: Buffer,
    triangles: Buffer,
    normals: Buffer,
    spheres: Buffer,
    materials: Buffer,
    lights: Buffer,
    emitters: Buffer,
    shapes: Buffer,
    planes: Buffer,
    polygon_verts: Buffer,
    tri_extra: Buffer,
    textures: Buffer,
    has_textures: bool,
    has_masks: bool,
    /// The traversal reads the node and leaf rows as storage buffers: they
    /// are more texels than the device's texel buffers hold (or
    /// VKWAVE_TRAVERSAL_ROWS=storage asks for it; SceneFeatures::storage_rows).
    storage_rows: bool,
    /// The megakernel traces a hit's shadow rays from its main loop
    /// (SceneFeatures::shadow_slots) instead of where they are made: see
    /// [`deferred_shadows`].
    deferred_shadows: bool,
    /// The BSDF parts its materials use (the MATERIAL_FEATURES constant).
    material_features: super::MaterialFeatures,
    /// An emitter is an ellipsoid, cylinder or cone
    /// (SceneFeatures::curved_emitters).
    curved_emitters: bool,
    pub plane_count: u32,
    pub shape_count: usize,
    lens: crate::scene::Lens,
    /// What the radiosity integrator shows (Renderer::attach_radiosity).
    pub(super) radiosity: Option<super::radiosity::RadiosityDisplay>,
    /// The BVH and its build tree (for GpuScene::refit), and what the scene
    /// must keep for a refit: everything but where its primitives are.
    refit_bvh: Option<crate::accel::Bvh>,
    fixed: Fixed,
}

/// What an animation frame must share with the uploaded scene to be
/// refitted rather than uploaded anew: the primitives (counts, shape kinds,
/// materials per triangle), the planes, materials, images and the number
/// and kinds of lights.
#[derive(Clone, Debug, Default, PartialEq)]
struct Fixed {
    /// A two-level BVH is rebuilt, never refitted.
    instanced: bool,
    triangle_materials: Vec<u32>,
    spheres: usize,
    shapes: Vec<crate::scene::ShapeKind>,
    planes: Vec<crate::scene::Plane>,
    materials: Vec<crate::scene::Material>,
    images: Vec<(u32, u32, u64)>,
    lights: Vec<String>,
}

impl Fixed {
    fn of(scene: &Scene) -> Fixed {
        Fixed {
            instanced: scene.is_instanced(),
            triangle_materials: scene.triangles.iter().map(|t| t.material).collect(),
            spheres: scene.spheres.len(),
            shapes: scene.shapes.iter().map(|s| s.kind.clone()).collect(),
            planes: scene.planes.clone(),
            materials: scene.materials.clone(),
            images: scene
                .images
                .iter()
                .map(|i| {
                    let mut h = crate::farm::Fnv::new();
                    h.bytes(&i.rgba8);
                    (i.width, i.height, h.0)
                })
                .collect(),
            lights: scene
                .lights
                .iter()
                .map(|l| format!("{:?}", l.kind))
                .collect(),
        }
    }
}

/// Whether the traversal must read `node_bytes` and `leaf_bytes` of rows as
/// storage buffers: either is more RGBA32UI texels than `info`'s
/// maxTexelBufferElements, or VKWAVE_TRAVERSAL_ROWS=storage (to measure
/// the two ways on one device). Texel fetches are the default: on
/// lavapipe a storage-buffer load at a per-lane index is a bounds-checked
/// branch per lane and per dword, a texel fetch one 16-byte load per lane
/// without branches (docs/benchmark.md).
///
/// lavapipe at other than 8 lanes (LP_NATIVE_VECTOR_WIDTH=128 or 512)
/// reads storage rows too: Mesa 25.0.7's texel fetch there, inside the
/// persistent-lane megakernel's loop, returned empty rows at 16 lanes on an
/// AVX-512 host (every ray missed) and crashed at 4 on an AVX one (an
/// aligned 32-byte store to a 16-byte-aligned frame); the storage loads
/// render the same image as at 8 lanes (tests/portability.rs, docs/devices.md).
fn storage_rows(info: &crate::vk::DeviceInfo, node_bytes: usize, leaf_bytes: usize) -> bool {
    if std::env::var("VKWAVE_TRAVERSAL_ROWS").is_ok_and(|v| v == "storage") {
        return true;
    }
    if info.is_lavapipe() && info.subgroup_size != 8 {
        return true;
    }
    !info.texel_rows_fit(node_bytes as u64) || !info.texel_rows_fit(leaf_bytes as u64)
}

/// Whether the megakernel keeps a hit's shadow rays for its main loop's
/// trace (SHADOW_SLOTS) on `info`: on every device but lavapipe, or as
/// VKWAVE_MEGAKERNEL_SHADOWS=main-loop / inline says (to measure both on
/// one device). SwiftShader needs it (its Subzero JIT took 64 s on the
/// Whitted Cornell megakernel with the traversal inside the shading's light
/// loop, 2 s without); lavapipe's LLVM compiles the main-loop form 10-30 %
/// slower (docs/cold-start.md) at the same frame times, so it keeps the
/// inline one. GPUs take the main-loop form, untested on one.
fn deferred_shadows(info: &crate::vk::DeviceInfo) -> bool {
    match std::env::var("VKWAVE_MEGAKERNEL_SHADOWS").as_deref() {
        Ok("main-loop") => true,
        Ok("inline") => false,
        _ => !info.is_lavapipe(),
    }
}

fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// Emissive triangles, spheres and shapes but polygons (lights.glsl:
/// emitter_point samples those by area; emissive polygons are found by
/// BSDF sampling only), picked with probability proportional to their
/// power (for curved shapes under an uneven scale, nearly), and the
/// total power (luminance x area x sides) the GPU needs to find a hit
/// emitter's pick probability (integrator.glsl: emitter_hit_pdf).
pub fn emitters(scene: &Scene) -> (Vec<GpuEmitter>, f32) {
    let emitter = |prim: u32, material: u32, area: f32| {
        let m = &scene.materials[material as usize];
        let sides = if m.double_sided { 2.0 } else { 1.0 };
        let power = luminance(m.emission) * area * sides;
        (power > 0.0 && area > 0.0).then_some(GpuEmitter {
            prim,
            cdf: 0.0,
            area,
            pdf: power,
        })
    };
    let mut list: Vec<GpuEmitter> = scene
        .triangles
        .iter()
        .enumerate()
        .filter_map(|(i, t)| emitter(prim_ref(PRIM_TRIANGLE, i as u32), t.material, t.area()))
        .collect();
    list.extend(scene.spheres.iter().enumerate().filter_map(|(i, s)| {
        let area = 4.0 * std::f32::consts::PI * s.radius * s.radius;
        emitter(prim_ref(PRIM_SPHERE, i as u32), s.material, area)
    }));
    list.extend(scene.shapes.iter().enumerate().filter_map(|(i, s)| {
        // The canonical shape's area, times what the transform does to
        // areas in each of its planes.
        let m = s.object_to_world;
        let [ex, ey, ez] = [Vec3::X, Vec3::Y, Vec3::Z].map(|a| m.transform_vector3(a));
        let area = match s.kind {
            ShapeKind::Disk { inner } => {
                std::f32::consts::PI * (1.0 - inner * inner) * ex.cross(ez).length()
            }
            // Two 2 x 2 faces across each axis.
            ShapeKind::Box => {
                8.0 * (ey.cross(ez).length() + ez.cross(ex).length() + ex.cross(ey).length())
            }
            // Sampled uniformly on the canonical surface (lights.glsl:
            // emitter_point), whose areas the transform stretches unevenly:
            // picked as if it stretched them by |det|^(2/3) everywhere (exact
            // for a uniform scale), which the density at each point
            // corrects (integrator.glsl: emitter_hit_pdf).
            ShapeKind::Ellipsoid | ShapeKind::Cylinder | ShapeKind::Cone => {
                let canonical = match s.kind {
                    ShapeKind::Ellipsoid => 4.0 * std::f32::consts::PI,
                    ShapeKind::Cylinder => 6.0 * std::f32::consts::PI,
                    _ => std::f32::consts::PI * (1.0 + 5f32.sqrt()),
                };
                canonical * glam::Mat3::from_mat4(m).determinant().abs().powf(2.0 / 3.0)
            }
            ShapeKind::Polygon { .. } => return None,
        };
        emitter(prim_ref(PRIM_SHAPE, i as u32), s.material, area)
    }));
    let total: f32 = list.iter().map(|e| e.pdf).sum();
    let mut acc = 0.0;
    for e in &mut list {
        e.pdf /= total;
        acc += e.pdf;
        e.cdf = acc;
    }
    if let Some(last) = list.last_mut() {
        last.cdf = 1.0;
    }
    (list, total)
}

pub fn gpu_lights(scene: &Scene) -> Vec<GpuLight> {
    scene
        .lights
        .iter()
        .map(|l| {
            let (kind, cos_outer, cos_inner) = match l.kind {
                LightKind::Point => (LIGHT_POINT, -1.0, -1.0),
                LightKind::Spot { inner, outer } => (LIGHT_SPOT, outer.cos(), inner.cos()),
                LightKind::Directional => (LIGHT_DIRECTIONAL, -1.0, -1.0),
            };
            let d = l.direction.normalize_or_zero();
            GpuLight {
                position: [
                    l.position.x,
                    l.position.y,
                    l.position.z,
                    l.range.unwrap_or(0.0),
                ],
                direction: [d.x, d.y, d.z, cos_outer],
                intensity: [l.intensity.x, l.intensity.y, l.intensity.z, cos_inner],
                kind: [kind, 0, 0, 0],
            }
        })
        .collect()
}

/// The scene's textures as the GPU reads them: per-triangle uv and tangents
/// (only when some material has a texture), one view per texture use, and
/// every image's RGBA8 texels in one array.
pub struct GpuTextures {
    pub extra: Vec<GpuTriExtra>,
    pub views: Vec<GpuTextureView>,
    pub texels: Vec<u32>,
    /// View index per material and slot (Material::texture_slots).
    pub material_views: Vec<[u32; MATERIAL_TEXTURE_SLOTS]>,
}

impl GpuTextures {
    /// The texture buffer: views (12 uints each), then texels.
    pub fn data(&self) -> Vec<u32> {
        let mut d: Vec<u32> = bytemuck::cast_slice(&self.views).to_vec();
        d.extend_from_slice(&self.texels);
        d
    }
}

pub fn gpu_textures(scene: &Scene) -> GpuTextures {
    // Texels follow the views in one buffer (12 uints per view).
    let view_count: usize = scene
        .materials
        .iter()
        .map(|m| {
            m.texture_slots()
                .iter()
                .filter(|(t, _)| t.is_some())
                .count()
        })
        .sum();
    let mut offsets = Vec::with_capacity(scene.images.len());
    let mut texels = Vec::new();
    for img in &scene.images {
        offsets.push((12 * view_count + texels.len()) as u32);
        texels.extend(
            img.rgba8
                .chunks_exact(4)
                .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])),
        );
    }
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => 0u32,
        Wrap::Clamp => 1,
        Wrap::Mirror => 2,
    };
    let mut views = Vec::new();
    let mut material_views = Vec::with_capacity(scene.materials.len());
    for m in &scene.materials {
        material_views.push(m.texture_slots().map(|(t, srgb)| match t {
            None => NO_TEXTURE,
            Some(t) => {
                let img = &scene.images[t.image as usize];
                let flags = wrap(t.wrap[0])
                    | wrap(t.wrap[1]) << 2
                    | if t.nearest { VIEW_NEAREST } else { 0 }
                    | if srgb { VIEW_SRGB } else { 0 }
                    | if t.tex_coord == 1 { VIEW_UV1 } else { 0 };
                views.push(GpuTextureView {
                    info: [offsets[t.image as usize], img.width, img.height, flags],
                    row0: [t.transform[0][0], t.transform[0][1], t.transform[0][2], 0.0],
                    row1: [t.transform[1][0], t.transform[1][1], t.transform[1][2], 0.0],
                });
                (views.len() - 1) as u32
            }
        }));
    }
    // Per-vertex data (uvs, tangents, colours) for scenes that use it.
    let colored = scene
        .triangles
        .iter()
        .any(|t| t.color.iter().any(|c| *c != glam::Vec4::ONE));
    let pack = |c: glam::Vec4| {
        let q = |x: f32| (x.clamp(0.0, 1.0) * 65535.0 + 0.5) as u32;
        [q(c.x) | q(c.y) << 16, q(c.z) | q(c.w) << 16]
    };
    // Anisotropy's direction follows the tangents, textured or not.
    let anisotropic = scene.materials.iter().any(|m| m.anisotropy.strength > 0.0);
    let extra = if views.is_empty() && !colored && !anisotropic {
        Vec::new()
    } else {
        scene
            .triangles
            .iter()
            .map(|t| GpuTriExtra {
                uv01: [t.uv[0].x, t.uv[0].y, t.uv[1].x, t.uv[1].y],
                uv2: [t.uv[2].x, t.uv[2].y, t.uv1[2].x, t.uv1[2].y],
                uv1_01: [t.uv1[0].x, t.uv1[0].y, t.uv1[1].x, t.uv1[1].y],
                t0: t.tangent[0].to_array(),
                t1: t.tangent[1].to_array(),
                t2: t.tangent[2].to_array(),
                c01: {
                    let (a, b) = (pack(t.color[0]), pack(t.color[1]));
                    [a[0], a[1], b[0], b[1]]
                },
                c2: {
                    let c = pack(t.color[2]);
                    [c[0], c[1], 0, 0]
                },
            })
            .collect()
    };
    GpuTextures {
        extra,
        views,
        texels,
        material_views,
    }
}

pub fn gpu_materials(scene: &Scene, views: &[[u32; MATERIAL_TEXTURE_SLOTS]]) -> Vec<GpuMaterial> {
    scene
        .materials
        .iter()
        .enumerate()
        .map(|(i, m)| {
            // Beer-Lambert: exp(-sigma d) = colour after the attenuation distance.
            let sigma = m.extinction();
            let v = views
                .get(i)
                .copied()
                .unwrap_or([NO_TEXTURE; MATERIAL_TEXTURE_SLOTS]);
            let (pattern, octaves) = match m.procedural {
                Procedural::None => (0, 0),
                Procedural::Marble { octaves } => (1, octaves.min(64)),
            };
            GpuMaterial {
                base_color: m.base_color.to_array(),
                emission: m.emission.extend(m.normal_scale).to_array(),
                params: [m.metallic, m.roughness, m.ior, m.transmission],
                flags: [
                    m.double_sided as u32,
                    pattern,
                    // The marble's octaves (64 at most) and, above them,
                    // the dispersion as a half (spectral.glsl) of a solid
                    // dielectric (a thin sheet's parallel faces do not
                    // split the colours).
                    octaves
                        | if m.thin || m.transmission <= 0.0 {
                            0
                        } else {
                            half2(0.0, m.dispersion.max(0.0)) & 0xFFFF_0000
                        },
                    (if m.thin { MATERIAL_THIN } else { 0 })
                        | if m.unlit { MATERIAL_UNLIT } else { 0 }
                        | if m.alpha_blend { MATERIAL_BLEND } else { 0 }
                        | if m.anisotropy.strength > 0.0 {
                            MATERIAL_ANISOTROPIC
                        } else {
                            0
                        }
                        | if m.iridescence.factor > 0.0 {
                            MATERIAL_IRIDESCENT
                        } else {
                            0
                        },
                ],
                specular: m.specular_color.extend(m.specular).to_array(),
                // The alpha test's cutoff; BLEND tests against a random
                // number instead (any cutoff >= 0 turns the test on).
                volume: sigma
                    .extend(match (m.alpha_blend, m.alpha_cutoff) {
                        (true, _) => 0.0,
                        (false, c) => c.unwrap_or(-1.0),
                    })
                    .to_array(),
                textures: [v[0], v[1], v[2], v[3]],
                coat: [
                    m.clearcoat.weight.to_bits(),
                    m.clearcoat.roughness.to_bits(),
                    v[4],
                    v[5],
                ],
                sheen: {
                    let c = m.sheen.color.clamp(Vec3::ZERO, Vec3::ONE);
                    [
                        half2(c.x, c.y),
                        half2(c.z, m.sheen.roughness.clamp(0.0, 1.0)),
                        v[6],
                        v[7],
                    ]
                },
                ext_textures: [v[8], v[9], v[10], v[11]],
                aniso: {
                    let (sin, cos) = m.anisotropy.rotation.sin_cos();
                    [
                        m.anisotropy.strength.clamp(0.0, 1.0).to_bits(),
                        half2(cos, sin),
                        v[12],
                        m.clearcoat.normal_scale.to_bits(),
                    ]
                },
                irid: {
                    let ir = &m.iridescence;
                    [
                        half2(ir.factor.clamp(0.0, 1.0), ir.ior.max(1.0)),
                        half2(ir.thickness_min.max(0.0), ir.thickness_max.max(0.0)),
                        v[13],
                        v[14],
                    ]
                },
                medium: if m.scatters_inside() {
                    let a = m.scatter_albedo.clamp(Vec3::ZERO, Vec3::ONE);
                    [
                        half2(a.x, a.y),
                        half2(a.z, m.scatter_anisotropy.clamp(-0.99, 0.99)),
                        0,
                        0,
                    ]
                } else {
                    [0; 4]
                },
                dtrans: {
                    let dt = &m.diffuse_transmission;
                    let c = dt.color.clamp(Vec3::ZERO, Vec3::ONE);
                    [
                        half2(dt.factor.clamp(0.0, 1.0), c.x),
                        half2(c.y, c.z),
                        v[15],
                        v[16],
                    ]
                },
            }
        })
        .collect()
}

/// Two f32 as the half2 word GLSL's unpackHalf2x16 reads (a in the low half).
fn half2(a: f32, b: f32) -> u32 {
    half::f16::from_f32(a).to_bits() as u32 | (half::f16::from_f32(b).to_bits() as u32) << 16
}

/// Refuses a scene that cannot fit the device: more primitives than a primitive
/// reference can name, or a triangle array over the per-buffer limit.
pub fn check_limits(scene: &Scene, info: &DeviceInfo) -> Result<()> {
    let prims = scene.triangles.len() + scene.spheres.len() + scene.shapes.len();
    let limit = PRIM_INDEX_MASK.min(LEAF_FIRST_MASK + 1);
    if prims as u64 > limit as u64 {
        return Err(Error::OverLimits(format!(
            "{prims} primitives, more than the {limit} a BVH leaf entry can name"
        )));
    }
    // A top-level leaf names its record's node index: the top-level nodes
    // (fewer than the instances) and two slots per record must fit.
    let instances = scene.instancing.instances.len() as u64 + 1;
    if 3 * instances > LEAF_FIRST_MASK as u64 + 1 {
        return Err(Error::OverLimits(format!(
            "{} instances, more than the {} a two-level BVH's leaf entries can name",
            instances - 1,
            (LEAF_FIRST_MASK as u64 + 1) / 3 - 1
        )));
    }
    let max = info.max_buffer_bytes();
    let per_tri = std::mem::size_of::<GpuTriangle>() as u64;
    let tri_bytes = scene.triangles.len() as u64 * per_tri;
    if tri_bytes > max {
        return Err(Error::OverLimits(format!(
            "{} triangles need {tri_bytes} bytes of triangle data, but {} binds at most {max} bytes per storage buffer (at most {} triangles)",
            scene.triangles.len(),
            info.name,
            max / per_tri
        )));
    }
    let per_slot = std::mem::size_of::<GpuLeafPrim>() as u64;
    if prims as u64 * per_slot > max {
        return Err(Error::OverLimits(format!(
            "{prims} primitives need {} bytes of BVH leaf data, but {} binds at most {max} bytes per storage buffer (at most {} primitives)",
            prims as u64 * per_slot,
            info.name,
            max / per_slot
        )));
    }
    Ok(())
}

impl GpuScene {
    /// Builds the BVH and uploads everything. Over-limit scenes (too many
    /// primitives, a buffer over maxStorageBufferRange, more than the device's
    /// memory) are refused before anything is allocated.
    pub fn new(ctx: &mut CommandContext, scene: &Scene) -> Result<GpuScene> {
        GpuScene::with_accel(ctx, scene, crate::accel::AccelKind::Bvh)
    }

    /// [`GpuScene::new`] with the geometry in the acceleration structure `accel`.
    pub fn with_accel(
        ctx: &mut CommandContext,
        scene: &Scene,
        accel: crate::accel::AccelKind,
    ) -> Result<GpuScene> {
        scene.validate()?;
        // The grid, the octree and the kd-tree are single-level: they take
        // the instances' copies (refused, with a hint, when too many).
        let flat;
        let scene = if scene.is_instanced() && accel != crate::accel::AccelKind::Bvh {
            flat = scene.flattened().map_err(|e| match e {
                Error::OverLimits(m) => Error::OverLimits(format!("--accel {}: {m}", accel.name())),
                e => e,
            })?;
            &flat
        } else {
            scene
        };
        let info = &ctx.device.info;
        check_limits(scene, info)?;
        let start = std::time::Instant::now();
        let mut geometry = GpuGeometry::build_with(scene, accel);
        if geometry.stats.stack_need > crate::accel::BVH_STACK_SIZE {
            return Err(Error::OverLimits(format!(
                "the two-level BVH of '{}' may need {} traversal stack entries (top level and deepest mesh together), more than the shaders' {}",
                scene.name,
                geometry.stats.stack_need,
                crate::accel::BVH_STACK_SIZE
            )));
        }
        if geometry.node_bytes().len() as u64 > info.max_buffer_bytes() {
            return Err(Error::OverLimits(format!(
                "the {} over {} primitives needs {} MiB, over the {} MiB one buffer may hold on {}",
                accel.name(),
                geometry.accel_stats.prims,
                geometry.node_bytes().len() >> 20,
                info.max_buffer_bytes() >> 20,
                info.name
            )));
        }
        let tex = gpu_textures(scene);
        for (what, bytes) in [
            (
                "textures",
                (tex.texels.len() + 12 * tex.views.len()) as u64 * 4,
            ),
            (
                "triangle uvs, tangents and colours",
                std::mem::size_of_val(&tex.extra[..]) as u64,
            ),
        ] {
            if bytes > info.max_buffer_bytes() {
                return Err(Error::OverLimits(format!(
                    "the scene's {what} need {} MiB, over the {} MiB one buffer may hold on {}",
                    bytes >> 20,
                    info.max_buffer_bytes() >> 20,
                    info.name
                )));
            }
        }
        let materials = gpu_materials(scene, &tex.material_views);
        let lights = gpu_lights(scene);
        let (emitters, emitter_power) = emitters(scene);
        let bytes = geometry.bytes()
            + std::mem::size_of_val(&tex.texels[..]) as u64
            + std::mem::size_of_val(&tex.extra[..]) as u64
            + std::mem::size_of_val(&materials[..]) as u64
            + std::mem::size_of_val(&lights[..]) as u64
            + std::mem::size_of_val(&emitters[..]) as u64;
        if info.device_local_bytes > 0 && bytes > info.device_local_bytes {
            return Err(Error::OverLimits(format!(
                "the scene needs {bytes} bytes of buffers, more than the {} bytes of device memory",
                info.device_local_bytes
            )));
        }
        let deferred_shadows = deferred_shadows(info);
        let storage_rows = storage_rows(
            info,
            geometry.node_bytes().len(),
            std::mem::size_of_val(&geometry.leaf_prims[..]),
        );
        let up = |ctx: &mut CommandContext, name: &str, b: &[u8]| ctx.upload(name, b);
        let scene_gpu = GpuScene {
            name: scene.name.clone(),
            camera: scene.camera_or_default(),
            background: scene.background,
            fog: scene.fog.clone(),
            bvh: geometry.stats.clone(),
            accel: geometry.accel_stats.clone(),
            two_level: geometry.two_level.clone(),
            triangle_count: scene.triangles.len(),
            sphere_count: scene.spheres.len(),
            light_count: lights.len() as u32,
            emitter_count: emitters.len() as u32,
            emitter_power,
            bounding_sphere: bounding_sphere(scene),
            photon_power: photon_power(&lights, emitter_power, bounding_sphere(scene)[3]),
            bytes,
            nodes: up(ctx, "acceleration structure", geometry.node_bytes())?,
            leaf_prims: up(
                ctx,
                "bvh leaf primitives",
                bytemuck::cast_slice(&geometry.leaf_prims),
            )?,
            triangles: up(ctx, "triangles", bytemuck::cast_slice(&geometry.triangles))?,
            normals: up(
                ctx,
                "triangle normals",
                bytemuck::cast_slice(&geometry.normals),
            )?,
            spheres: up(ctx, "spheres", bytemuck::cast_slice(&geometry.spheres))?,
            materials: up(ctx, "materials", bytemuck::cast_slice(&materials))?,
            lights: up(ctx, "lights", bytemuck::cast_slice(&lights))?,
            emitters: up(ctx, "emitters", bytemuck::cast_slice(&emitters))?,
            shapes: up(ctx, "shapes", bytemuck::cast_slice(&geometry.shapes))?,
            planes: up(ctx, "planes", bytemuck::cast_slice(&geometry.planes))?,
            polygon_verts: up(
                ctx,
                "polygon vertices",
                bytemuck::cast_slice(&geometry.polygon_verts),
            )?,
            tri_extra: up(ctx, "triangle uvs", bytemuck::cast_slice(&tex.extra))?,
            textures: up(ctx, "textures", bytemuck::cast_slice(&tex.data()))?,
            has_textures: !tex.views.is_empty() || !tex.extra.is_empty(),
            has_masks: scene
                .materials
                .iter()
                .any(|m| m.alpha_cutoff.is_some() || m.alpha_blend),
            storage_rows,
            deferred_shadows,
            material_features: super::MaterialFeatures::of(&materials),
            curved_emitters: emitters.iter().any(|e| {
                e.prim >> PRIM_KIND_SHIFT == PRIM_SHAPE
                    && matches!(
                        scene.shapes[(e.prim & PRIM_INDEX_MASK) as usize].kind,
                        ShapeKind::Ellipsoid | ShapeKind::Cylinder | ShapeKind::Cone
                    )
            }),
            plane_count: geometry.planes.len() as u32,
            shape_count: geometry.shapes.len(),
            refit_bvh: geometry.bvh.take(),
            lens: scene.lens,
            radiosity: None,
            fixed: Fixed::of(scene),
            upload_time: start.elapsed(),
        };
        Ok(scene_gpu)
    }

    /// The scene's buffers by binding.
    pub(super) fn bindings(&self) -> Vec<(u32, &Buffer)> {
        let mut b = vec![
            (Binding::Nodes as u32, &self.nodes),
            (Binding::LeafPrims as u32, &self.leaf_prims),
            (Binding::Spheres as u32, &self.spheres),
            (Binding::Lights as u32, &self.lights),
            (Binding::Emitters as u32, &self.emitters),
            (Binding::Shapes as u32, &self.shapes),
            (Binding::Planes as u32, &self.planes),
            (Binding::PolygonVerts as u32, &self.polygon_verts),
        ];
        // The other set binds the dummy there (Renderer::descriptor_set).
        if !self.storage_rows {
            b.push((Binding::NodeTexels as u32, &self.nodes));
            b.push((Binding::LeafTexels as u32, &self.leaf_prims));
        }
        b
    }

    /// Moves the uploaded scene to `scene`, an animation frame of it: when
    /// its primitives, materials, images, planes and lights are the same but
    /// for where they are, the BVH is refitted (not rebuilt) and only what
    /// moved is uploaded again (the BVH, leaf records, triangles, normals,
    /// spheres, shapes, uvs and tangents, lights, emitters), and the camera
    /// follows; true. False, with nothing changed, when the scene is not such
    /// a frame (upload it instead).
    pub fn refit(&mut self, ctx: &mut CommandContext, scene: &Scene) -> Result<bool> {
        let Some(bvh) = self.refit_bvh.take() else {
            return Ok(false);
        };
        if Fixed::of(scene) != self.fixed {
            self.refit_bvh = Some(bvh);
            return Ok(false);
        }
        scene.validate()?;
        let start = std::time::Instant::now();
        let mut geometry = GpuGeometry::refit(scene, bvh);
        let tex = gpu_textures(scene);
        let lights = gpu_lights(scene);
        let (emitters, emitter_power) = emitters(scene);
        let up = |ctx: &mut CommandContext, name: &str, b: &[u8]| ctx.upload(name, b);
        self.nodes = up(ctx, "acceleration structure", geometry.node_bytes())?;
        self.leaf_prims = up(
            ctx,
            "bvh leaf primitives",
            bytemuck::cast_slice(&geometry.leaf_prims),
        )?;
        self.triangles = up(ctx, "triangles", bytemuck::cast_slice(&geometry.triangles))?;
        self.normals = up(
            ctx,
            "triangle normals",
            bytemuck::cast_slice(&geometry.normals),
        )?;
        self.spheres = up(ctx, "spheres", bytemuck::cast_slice(&geometry.spheres))?;
        self.shapes = up(ctx, "shapes", bytemuck::cast_slice(&geometry.shapes))?;
        if self.has_textures {
            self.tri_extra = up(ctx, "triangle uvs", bytemuck::cast_slice(&tex.extra))?;
        }
        self.lights = up(ctx, "lights", bytemuck::cast_slice(&lights))?;
        self.emitters = up(ctx, "emitters", bytemuck::cast_slice(&emitters))?;
        self.emitter_power = emitter_power;
        self.bounding_sphere = bounding_sphere(scene);
        self.photon_power = photon_power(&lights, emitter_power, self.bounding_sphere[3]);
        self.camera = scene.camera_or_default();
        self.background = scene.background;
        self.fog = scene.fog.clone();
        self.lens = scene.lens;
        self.accel = geometry.accel_stats.clone();
        self.bvh = geometry.stats.clone();
        self.refit_bvh = geometry.bvh.take();
        self.upload_time = start.elapsed();
        Ok(true)
    }

    /// Whether a radiosity solution is attached (the radiosity integrator
    /// needs one).
    pub fn has_radiosity(&self) -> bool {
        self.radiosity.is_some()
    }

    /// Whether the megakernel traces this scene's shadow rays from its main
    /// loop (see `deferred_shadows`; RenderOptions::features picks the slots).
    pub fn deferred_shadows(&self) -> bool {
        self.deferred_shadows
    }

    /// Makes the megakernel trace shadow rays from its main loop or where
    /// they are made, whatever the device's default (tests of both ways).
    pub fn set_deferred_shadows(&mut self, on: bool) {
        self.deferred_shadows = on;
    }

    /// The optional geometry present, for pipeline specialization.
    /// Whether a material of the scene scatters inside its solid
    /// (Material::scatters_inside).
    pub fn has_scattering_solids(&self) -> bool {
        self.material_features.0 & super::MaterialFeatures::SCATTERING != 0
    }

    pub fn features(&self) -> super::SceneFeatures {
        super::SceneFeatures {
            shapes: self.shape_count > 0,
            planes: self.plane_count > 0,
            path: false,
            textures: self.has_textures,
            masks: self.has_masks,
            accel: self.accel.kind,
            radiosity: false,
            instances: self.two_level.is_some(),
            materials: self.material_features,
            env_map: false,
            spheres: self.sphere_count > 0,
            storage_rows: self.storage_rows,
            aov: false,
            fog: false,
            caustics: false,
            shadow_slots: 0,
            curved_emitters: self.curved_emitters,
            fog_grid: false,
        }
    }

    /// Per-frame constants for a `width` x `height` image.
    pub fn frame(&self, width: u32, height: u32, spp: u32, seed: u32) -> GpuFrame {
        let aspect = width as f32 / height as f32;
        let f = self.camera.frame(aspect);
        let v4 = |v: Vec3, w: f32| [v.x, v.y, v.z, w];
        GpuFrame {
            eye: v4(f.eye, 0.0),
            towards: v4(f.towards, f.tan_half_fov),
            right: v4(f.right, f.aspect),
            up: v4(f.up, f.ortho),
            film: [width, height, spp, seed],
            counts: [self.light_count, self.emitter_count, self.plane_count, 0],
            background: v4(self.background, 0.0),
            lens: [
                self.lens.radius,
                self.lens.focus_distance,
                self.emitter_power,
                0.0,
            ],
            env: [0; 4],
            geom_addr: address_pair(&self.triangles, &self.normals),
            shade_addr: address_pair(&self.materials, &self.tri_extra),
            // The GGX tables' address is the renderer's (frame_buffer).
            texture_addr: address_pair(&self.textures, &self.textures),
            env_addr: [0; 4],
            radiosity_addr: match &self.radiosity {
                Some(r) => address_pair(&r.map, &r.values),
                None => [0; 4],
            },
            // RenderOptions::fog_for's (frame.rs).
            fog: [0.0; 4],
            fog_albedo: [0.0; 4],
            fog_min: [0.0; 4],
            fog_max: [0.0; 4],
            fog_grid_addr: [0; 4],
            fog_grid_size: [0; 4],
            // Renderer::common's, with --caustics.
            photon_addr: [0; 4],
            photon_counts: [0; 4],
            photon: [0.0, self.photon_power, 0.0, 0.0],
            scene_sphere: self.bounding_sphere,
        }
    }
}

/// The sphere about the scene's bounding box (its planes not counted; a
/// unit sphere about the origin for a scene of planes only).
fn bounding_sphere(scene: &Scene) -> [f32; 4] {
    let b = scene.bounds();
    if !(b.min.is_finite() && b.max.is_finite() && b.min.cmple(b.max).all()) {
        return [0.0, 0.0, 0.0, 1.0];
    }
    let c = 0.5 * (b.min + b.max);
    [c.x, c.y, c.z, (0.5 * (b.max - b.min).length()).max(1e-6)]
}

/// The lights' photon power W, as shaders/photon.comp weighs them when it
/// picks one: pi x the emitters' luminance x area x sides, and each
/// punctual light's emitted luminance (a spot's up to its outer cone, a
/// directional light's through the disc of the bounding sphere, radius r).
fn photon_power(lights: &[GpuLight], emitter_power: f32, r: f32) -> f32 {
    use std::f32::consts::PI;
    let lum = |c: [f32; 4]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    let punctual: f32 = lights
        .iter()
        .map(|l| match l.kind[0] {
            LIGHT_DIRECTIONAL => lum(l.intensity) * PI * r * r,
            LIGHT_SPOT => lum(l.intensity) * 2.0 * PI * (1.0 - l.direction[3]),
            _ => lum(l.intensity) * 4.0 * PI,
        })
        .sum();
    PI * emitter_power + punctual
}

/// The device addresses of `a` and `b` as (low, high) word pairs: a frame's
/// uvec4 of two buffer references.
pub(super) fn address_pair(a: &Buffer, b: &Buffer) -> [u32; 4] {
    let (a, b) = (a.device_address(), b.device_address());
    [a as u32, (a >> 32) as u32, b as u32, (b >> 32) as u32]
}
