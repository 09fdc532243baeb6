//! The radiosity mesh: every scene triangle is subdivided uniformly into
//! n x n elements (the receivers, no larger than the patch size), and the
//! elements are grouped G x G into shooting patches (Cohen et al. 1986's
//! patches and elements: a patch shoots as one, its elements receive
//! apart). Uniform subdivisions nest, so each shooting patch is itself a
//! triangle of a coarser n/G subdivision, and its elements are stored
//! contiguously. Grid vertices are welded across triangles (same position
//! and material, normals within 30 degrees), so radiosity can be averaged and
//! interpolated per vertex (Gouraud).

use crate::error::{Error, Result};
use crate::gpu_types::{GpuRadiosityElement, GpuRadiosityShooter};
use crate::scene::Scene;
use glam::Vec3;
use std::collections::HashMap;

/// Elements per shooting-patch edge (a patch is G x G elements).
pub const SHOOTER_SPLIT: u32 = 4;

/// The most elements a mesh may have (the state buffer holds 48 bytes per
/// element and each iteration traces rays from all of them).
pub const MAX_ELEMENTS: usize = 4 << 20;

/// A grid vertex's quantized position and material: corners with the same
/// key are candidates to weld.
type WeldKey = (i64, i64, i64, u32);

/// Two corners weld into one vertex when their facets' normals are within
/// this (cosine of 30 degrees).
const WELD_COS: f32 = 0.866;

/// Where a point of a triangle subdivided n x n falls: the element's local
/// index and the weights of the element's three corners, given as local grid
/// vertices (i, j). `a`, `b` are the barycentric weights of corners 1 and 2
/// (the GPU's hit u, v). The same as integrator.glsl: radiosity_locate.
pub fn locate(n: u32, a: f32, b: f32) -> (u32, [(u32, u32); 3], [f32; 3]) {
    let x = a * n as f32;
    let y = b * n as f32;
    let j = (y.floor().max(0.0) as u32).min(n - 1);
    let i = (x.floor().max(0.0) as u32).min(n - 1 - j);
    let fx = x - i as f32;
    let fy = y - j as f32;
    let row = 2 * n * j - j * j;
    if fx + fy > 1.0 && i + j < n - 1 {
        (
            row + 2 * i + 1,
            [(i + 1, j), (i + 1, j + 1), (i, j + 1)],
            [1.0 - fy, fx + fy - 1.0, 1.0 - fx],
        )
    } else {
        (
            row + 2 * i,
            [(i, j), (i + 1, j), (i, j + 1)],
            [1.0 - fx - fy, fx, fy],
        )
    }
}

/// Local index of grid vertex (i, j) of an n x n subdivision (rows of
/// constant j, n + 1 - j vertices each).
pub fn vertex_index(n: u32, i: u32, j: u32) -> u32 {
    j * (n + 1) - j * j.saturating_sub(1) / 2 + i
}

/// The elements of an n x n subdivision in local order: corners as grid
/// vertices, counter-clockwise as the triangle's own (v0, v1, v2).
fn local_elements(n: u32) -> Vec<[(u32, u32); 3]> {
    let mut out = Vec::with_capacity((n * n) as usize);
    for j in 0..n {
        for i in 0..n - j {
            out.push([(i, j), (i + 1, j), (i, j + 1)]);
            if i + j < n - 1 {
                out.push([(i + 1, j), (i + 1, j + 1), (i, j + 1)]);
            }
        }
    }
    out
}

/// What the solver and the display need of a scene, subdivided.
#[derive(Clone, Debug, Default)]
pub struct RadiosityMesh {
    /// The element size the mesh was made for (scene units).
    pub patch_size: f32,
    /// Receivers, each shooting patch's elements contiguous.
    pub elements: Vec<GpuRadiosityElement>,
    pub shooters: Vec<GpuRadiosityShooter>,
    /// Exitance each element emits (pi x its material's emitted radiance).
    pub emission: Vec<Vec3>,
    /// Welded vertex of each element's corners.
    pub element_vertices: Vec<[u32; 3]>,
    pub vertex_count: u32,
    /// Per scene triangle: subdivision n (0: degenerate, not meshed), first
    /// vertex slot, first element slot (indices into the slot tables).
    pub triangles: Vec<[u32; 3]>,
    /// Local grid vertex -> welded vertex, per triangle from its first slot.
    pub vertex_slots: Vec<u32>,
    /// Local element -> element, per triangle from its first slot.
    pub element_slots: Vec<u32>,
    pub warnings: Vec<String>,
}

/// A default patch size for a scene: 1/24 of its bounding box's diagonal
/// (the Cornell box: 0.32 units, about 9,000 elements in 600 shooting patches).
pub fn default_patch_size(scene: &Scene) -> f32 {
    let b = scene.bounds();
    let d = if b.is_empty() {
        1.0
    } else {
        (b.max - b.min).length()
    };
    (d / 24.0).max(1e-6)
}

/// The diffuse reflectance radiosity gives each material: the base colour
/// under what the metal, transmissive and translucent parts take away, below 1 so that
/// every shot loses power. Names what it had to simplify.
fn reflectances(scene: &Scene, warnings: &mut Vec<String>) -> Vec<Vec3> {
    let mut glossy = Vec::new();
    let mut textured = Vec::new();
    let rho = scene
        .materials
        .iter()
        .map(|m| {
            if m.metallic > 0.0
                || m.transmission > 0.0
                || m.specular > 0.0
                || m.clearcoat.weight > 0.0
                || m.sheen.color.max_element() > 0.0
                || m.diffuse_transmission.factor > 0.0
            {
                glossy.push(m.name.clone());
            }
            if m.base_color_texture.is_some() || m.emissive_texture.is_some() {
                textured.push(m.name.clone());
            }
            // (A translucent material's transmitted share is light the
            // solver does not carry through the surface.)
            let base = m.base_color.truncate()
                * (1.0 - m.metallic)
                * (1.0 - m.transmission)
                * (1.0 - m.diffuse_transmission.factor.clamp(0.0, 1.0));
            base.clamp(Vec3::ZERO, Vec3::splat(0.999))
        })
        .collect();
    let list = |v: &[String]| {
        let mut names: Vec<&str> = v.iter().map(|s| s.as_str()).take(6).collect();
        if v.len() > 6 {
            names.push("...");
        }
        names.join(", ")
    };
    if !glossy.is_empty() {
        warnings.push(format!(
            "radiosity treats {} non-diffuse material(s) by their diffuse albedo: {}",
            glossy.len(),
            list(&glossy)
        ));
    }
    if !textured.is_empty() {
        warnings.push(format!(
            "radiosity uses the base colour and emission factors, not the textures, of: {}",
            list(&textured)
        ));
    }
    rho
}

impl RadiosityMesh {
    /// Subdivides the scene's triangles into elements of at most
    /// `patch_size` (longest edge). Spheres, analytic shapes and planes are
    /// not meshed (radiosity::prepare tessellates them first).
    pub fn build(scene: &Scene, patch_size: f32) -> Result<RadiosityMesh> {
        if !(patch_size.is_finite() && patch_size > 0.0) {
            return Err(Error::Invalid(format!(
                "--patch-size {patch_size} (must be a positive length in scene units)"
            )));
        }
        let mut mesh = RadiosityMesh {
            patch_size,
            ..Default::default()
        };
        let rho = reflectances(scene, &mut mesh.warnings);
        // Count first, to refuse an over-budget mesh before allocating it.
        let mut total = 0usize;
        let mut subdivisions = Vec::with_capacity(scene.triangles.len());
        for t in &scene.triangles {
            let (n, g) = subdivision(t.p, patch_size);
            total += (n * n) as usize;
            if total > MAX_ELEMENTS {
                return Err(Error::OverLimits(format!(
                    "--patch-size {patch_size} makes more than {MAX_ELEMENTS} radiosity elements \
                     for scene '{}' (its default is {:.4}); use a larger patch size",
                    scene.name,
                    default_patch_size(scene)
                )));
            }
            subdivisions.push((n, g));
        }
        let mut welds: HashMap<WeldKey, Vec<(Vec3, u32)>> = HashMap::new();
        let q = patch_size * 1e-3;
        for (t, &(n, g)) in scene.triangles.iter().zip(&subdivisions) {
            let vertex_base = mesh.vertex_slots.len() as u32;
            let element_base = mesh.element_slots.len() as u32;
            if n == 0 {
                mesh.triangles.push([0, vertex_base, element_base]);
                continue;
            }
            mesh.triangles.push([n, vertex_base, element_base]);
            let (e1, e2) = (t.p[1] - t.p[0], t.p[2] - t.p[0]);
            let ng = e1.cross(e2).normalize();
            // One-sided patches face where the shading normals do.
            let flip = ng.dot(t.n[0] + t.n[1] + t.n[2]) < 0.0;
            let normal = if flip { -ng } else { ng };
            let at =
                |i: u32, j: u32| t.p[0] + e1 * (i as f32 / n as f32) + e2 * (j as f32 / n as f32);
            // Welded vertices of the local grid.
            for j in 0..=n {
                for i in 0..=n - j {
                    let p = at(i, j);
                    let key = (
                        (p.x / q).round() as i64,
                        (p.y / q).round() as i64,
                        (p.z / q).round() as i64,
                        t.material,
                    );
                    let bucket = welds.entry(key).or_default();
                    let id = match bucket.iter().find(|(nb, _)| nb.dot(normal) > WELD_COS) {
                        Some(&(_, id)) => id,
                        None => {
                            let id = mesh.vertex_count;
                            mesh.vertex_count += 1;
                            bucket.push((normal, id));
                            id
                        }
                    };
                    mesh.vertex_slots.push(id);
                }
            }
            let m = t.material as usize;
            let emission = scene.materials[m].emission * std::f32::consts::PI;
            let rho_m = rho[m];
            // Elements in local order, then bucketed by their shooting patch
            // (the triangle of the n / g subdivision their centroid is in).
            let locals = local_elements(n);
            let nc = n / g;
            let mut by_shooter: Vec<Vec<u32>> = vec![Vec::new(); (nc * nc) as usize];
            for (k, c) in locals.iter().enumerate() {
                let a = (c[0].0 + c[1].0 + c[2].0) as f32 / (3 * n) as f32;
                let b = (c[0].1 + c[1].1 + c[2].1) as f32 / (3 * n) as f32;
                by_shooter[locate(nc, a, b).0 as usize].push(k as u32);
            }
            mesh.element_slots
                .resize(element_base as usize + locals.len(), 0);
            let coarse = local_elements(nc);
            for (s, members) in by_shooter.iter().enumerate() {
                let cc = coarse[s];
                let corners = |c: [(u32, u32); 3], scale: u32| {
                    let p = |(i, j): (u32, u32)| at(i * scale, j * scale);
                    let (a, b, c) = (p(c[0]), p(c[1]), p(c[2]));
                    if flip {
                        (a, c, b)
                    } else {
                        (a, b, c)
                    }
                };
                let (a, b, c) = corners(cc, g);
                let shooter = mesh.shooters.len() as u32;
                mesh.shooters.push(GpuRadiosityShooter {
                    v0: a.to_array(),
                    area: 0.5 * (b - a).cross(c - a).length(),
                    e1: (b - a).to_array(),
                    first_element: mesh.elements.len() as u32,
                    e2: (c - a).to_array(),
                    element_count: members.len() as u32,
                });
                for &k in members {
                    let lc = locals[k as usize];
                    let (a, b, c) = corners(lc, 1);
                    mesh.element_slots[element_base as usize + k as usize] =
                        mesh.elements.len() as u32;
                    let vid = |v: (u32, u32)| {
                        mesh.vertex_slots[(vertex_base + vertex_index(n, v.0, v.1)) as usize]
                    };
                    let mut verts = [vid(lc[0]), vid(lc[1]), vid(lc[2])];
                    if flip {
                        verts.swap(1, 2);
                    }
                    mesh.element_vertices.push(verts);
                    mesh.elements.push(GpuRadiosityElement {
                        v0: a.to_array(),
                        area: 0.5 * (b - a).cross(c - a).length(),
                        e1: (b - a).to_array(),
                        shooter,
                        e2: (c - a).to_array(),
                        pad: 0,
                        rho: rho_m.extend(0.0).to_array(),
                    });
                    mesh.emission.push(emission);
                }
            }
        }
        if mesh.elements.is_empty() {
            return Err(Error::Invalid(format!(
                "scene '{}' has no triangles to solve radiosity on",
                scene.name
            )));
        }
        Ok(mesh)
    }

    /// The display map's words (bindings.glsl: radiosity_map): a uvec4 per
    /// triangle, then the vertex slots, then the element slots (as rows of
    /// the value buffer: vertices first, then elements).
    pub fn map_words(&self) -> Vec<u32> {
        let head = 4 * self.triangles.len() as u32;
        let vslots = head;
        let eslots = head + self.vertex_slots.len() as u32;
        let mut w = Vec::with_capacity(eslots as usize + self.element_slots.len());
        for t in &self.triangles {
            w.extend([t[0], vslots + t[1], eslots + t[2], 0]);
        }
        w.extend(&self.vertex_slots);
        w.extend(self.element_slots.iter().map(|e| self.vertex_count + e));
        w
    }

    /// Total area of the elements.
    pub fn area(&self) -> f64 {
        self.elements.iter().map(|e| e.area as f64).sum()
    }

    /// Power emitted by the elements (exitance x area), rgb.
    pub fn emitted_power(&self) -> [f64; 3] {
        let mut p = [0.0f64; 3];
        for (e, m) in self.elements.iter().zip(&self.emission) {
            for c in 0..3 {
                p[c] += (m[c] * e.area) as f64;
            }
        }
        p
    }

    /// A hash of the mesh (element geometry, reflectance, emission), which a
    /// saved solution must match to be loaded for a scene.
    pub fn fingerprint(&self) -> u64 {
        let mut h = crate::farm::Fnv::new();
        h.bytes(bytemuck::cast_slice(&self.elements));
        h.bytes(bytemuck::cast_slice(&self.shooters));
        for e in &self.emission {
            h.floats(&e.to_array());
        }
        h.0
    }
}

/// (n, g): a triangle's subdivision into n x n elements of at most
/// `patch_size`, grouped g x g into shooting patches (n a multiple of g).
/// (0, 1) for a degenerate triangle.
fn subdivision(p: [Vec3; 3], patch_size: f32) -> (u32, u32) {
    let area2 = (p[1] - p[0]).cross(p[2] - p[0]).length();
    if area2.is_nan() || area2 <= 0.0 {
        return (0, 1);
    }
    let longest = (p[1] - p[0])
        .length()
        .max((p[2] - p[1]).length())
        .max((p[0] - p[2]).length());
    let ne = ((longest / patch_size).ceil() as u32).clamp(1, 4096);
    let g = ne.min(SHOOTER_SPLIT);
    (ne.div_ceil(g) * g, g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locate_agrees_with_the_local_element_order() {
        for n in [1u32, 2, 3, 5, 8] {
            let elements = local_elements(n);
            assert_eq!(elements.len() as u32, n * n);
            for (k, c) in elements.iter().enumerate() {
                let a = (c[0].0 + c[1].0 + c[2].0) as f32 / (3 * n) as f32;
                let b = (c[0].1 + c[1].1 + c[2].1) as f32 / (3 * n) as f32;
                let (idx, corners, w) = locate(n, a, b);
                assert_eq!(idx as usize, k, "n {n} element {k}");
                assert_eq!(corners, *c);
                assert!(w.iter().all(|&x| (x - 1.0 / 3.0).abs() < 1e-4), "{w:?}");
            }
            // Every vertex index is used once.
            let mut seen = vec![false; ((n + 1) * (n + 2) / 2) as usize];
            for j in 0..=n {
                for i in 0..=n - j {
                    let v = vertex_index(n, i, j) as usize;
                    assert!(!seen[v]);
                    seen[v] = true;
                }
            }
        }
    }
}
