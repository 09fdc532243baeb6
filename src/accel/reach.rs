//! Whether a scene's emitters light anything: the share of the power
//! leaving its emissive triangles and spheres that reaches a surface that
//! does not emit. A glTF file's emissive material is often a glow (signs,
//! screens, stripes on a panel) that lights nothing else; a file with such
//! emitters and no punctual light renders black everywhere else, where the
//! viewers that file was made in show it lit by their environment.

use super::traverse::trace;
use super::GpuGeometry;
use crate::gpu_types::*;
use crate::scene::Scene;
use glam::Vec3;

/// What [`emitter_reach`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmitterReach {
    /// Rays traced from the emitters.
    pub rays: u32,
    /// Of them, those whose first hit is a surface that does not emit.
    pub reached: u32,
}

impl EmitterReach {
    /// The share of the emitted power that reaches a non-emitting surface.
    pub fn fraction(&self) -> f32 {
        self.reached as f32 / self.rays.max(1) as f32
    }
}

/// The radical inverse of `i` in `base` (Halton's sequence).
fn radical_inverse(mut i: u32, base: u32) -> f32 {
    let (mut inv, mut f) = (0.0f64, 1.0f64 / base as f64);
    while i > 0 {
        inv += f * (i % base) as f64;
        i /= base;
        f /= base as f64;
    }
    inv as f32
}

/// One emitter as a point sampler: a triangle (corner, two edges) or a
/// sphere, with its power weight (area x the largest emission channel) and
/// whether it emits from both sides.
enum Emitter {
    Triangle([Vec3; 3], bool),
    Sphere(Vec3, f32),
}

impl Emitter {
    /// A point on the emitter and the normal of its emitting side there,
    /// for uniform `u`.
    fn point(&self, u: [f32; 3]) -> (Vec3, Vec3) {
        match *self {
            Emitter::Triangle([a, e1, e2], two_sided) => {
                let (s, t) = if u[0] + u[1] > 1.0 {
                    (1.0 - u[0], 1.0 - u[1])
                } else {
                    (u[0], u[1])
                };
                let n = e1.cross(e2).normalize_or_zero();
                let back = two_sided && u[2] < 0.5;
                (a + s * e1 + t * e2, if back { -n } else { n })
            }
            Emitter::Sphere(c, r) => {
                let z = 1.0 - 2.0 * u[0];
                let phi = std::f32::consts::TAU * u[1];
                let s = (1.0 - z * z).max(0.0).sqrt();
                let n = Vec3::new(s * phi.cos(), s * phi.sin(), z);
                (c + r * n, n)
            }
        }
    }
}

/// Traces `rays` rays leaving the scene's emissive triangles and spheres
/// (picked by power, cosine-distributed about the emitting side, from a
/// Halton sequence: the same answer every run) through `geometry` (the
/// scene's, built by [`GpuGeometry::build`]) and counts those whose first
/// hit does not emit. None when no triangle or sphere emits.
pub fn emitter_reach(scene: &Scene, geometry: &GpuGeometry, rays: u32) -> Option<EmitterReach> {
    let emits = |m: u32| {
        scene
            .materials
            .get(m as usize)
            .filter(|m| m.is_emissive())
            .map(|m| (m.emission.max_element(), m.double_sided))
    };
    let mut emitters = Vec::new();
    let mut cdf = Vec::new();
    let mut total = 0.0f64;
    let mut push = |e: Emitter, weight: f32| {
        if weight > 0.0 && weight.is_finite() {
            total += weight as f64;
            cdf.push(total);
            emitters.push(e);
        }
    };
    for t in &scene.triangles {
        if let Some((radiance, two_sided)) = emits(t.material) {
            let (e1, e2) = (t.p[1] - t.p[0], t.p[2] - t.p[0]);
            let area = 0.5 * e1.cross(e2).length();
            push(
                Emitter::Triangle([t.p[0], e1, e2], two_sided),
                area * radiance,
            );
        }
    }
    for s in &scene.spheres {
        if let Some((radiance, _)) = emits(s.material) {
            let area = 4.0 * std::f32::consts::PI * s.radius * s.radius;
            push(Emitter::Sphere(s.center, s.radius), area * radiance);
        }
    }
    if emitters.is_empty() {
        return None;
    }
    let emitting_hit = |prim: u32| {
        let index = (prim & PRIM_INDEX_MASK) as usize;
        let material = match prim >> PRIM_KIND_SHIFT {
            PRIM_TRIANGLE => geometry.triangles[index].material,
            PRIM_SPHERE => geometry.spheres[index].material,
            PRIM_SHAPE => geometry.shapes[index].info[1],
            _ => geometry.planes[index].info[0],
        };
        emits(material).is_some()
    };
    let mut reached = 0;
    for i in 0..rays {
        let pick = radical_inverse(i + 1, 2) as f64 * total;
        let k = cdf.partition_point(|&c| c <= pick).min(emitters.len() - 1);
        let u = [
            radical_inverse(i + 1, 3),
            radical_inverse(i + 1, 5),
            radical_inverse(i + 1, 7),
        ];
        let (p, n) = emitters[k].point(u);
        // Cosine-distributed about n (Malley: a disk point lifted).
        let (v0, v1) = (radical_inverse(i + 1, 11), radical_inverse(i + 1, 13));
        let (r, phi) = (v0.sqrt(), std::f32::consts::TAU * v1);
        let (t, b) = n.any_orthonormal_pair();
        let d = t * (r * phi.cos()) + b * (r * phi.sin()) + n * (1.0 - v0).max(0.0).sqrt();
        let scale = p.abs().max_element().max(1.0);
        let (hit, _) = trace(geometry, p, d, 1e-4 * scale, f32::INFINITY, false);
        if hit.is_hit() && !emitting_hit(hit.prim) {
            reached += 1;
        }
    }
    Some(EmitterReach { rays, reached })
}
