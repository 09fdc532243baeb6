//! Radiosity: diffuse inter-reflection solved once per surface element, in
//! object space, by progressive refinement (Cohen et al. 1988) on the device
//! (`render::Renderer::solve_radiosity`, shaders/radiosity), then shown from
//! any view by camera rays that interpolate the per-vertex solution with
//! barycentrics (Gouraud shading; integrator.glsl: shade_radiosity).
//!
//! This module owns the host side: the mesh of elements and shooting
//! patches (`mesh.rs`), the tessellation of analytic shapes into triangles
//! (`tessellate.rs`), the solution, its display values (vertex averages,
//! the ambient term) and its file format.

pub mod mesh;
pub mod tessellate;

pub use mesh::{default_patch_size, RadiosityMesh, SHOOTER_SPLIT};
pub use tessellate::prepare;

use crate::error::{Error, Result};
use glam::Vec3;
use std::path::Path;

/// Solver settings (`--patch-size`, `--radiosity-epsilon`, ...).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadiosityOptions {
    /// Largest element edge, scene units (None: mesh::default_patch_size).
    pub patch_size: Option<f32>,
    /// Stop when the unshot power is below this fraction of the emitted.
    pub epsilon: f32,
    /// Stop after this many shots.
    pub max_iterations: u32,
    /// Visibility rays per receiver and shooter: m x m strata of the shooter.
    pub rays: u32,
    /// Shots recorded into one submission (lavapipe's per-dispatch cost
    /// stays small against the work; progress is reported between them).
    pub shots_per_submit: u32,
    /// Seed of the visibility samples' jitter.
    pub seed: u32,
}

pub const DEFAULT_EPSILON: f32 = 0.01;
pub const DEFAULT_MAX_ITERATIONS: u32 = 20_000;
pub const DEFAULT_RAYS: u32 = 4;

impl Default for RadiosityOptions {
    fn default() -> Self {
        RadiosityOptions {
            patch_size: None,
            epsilon: DEFAULT_EPSILON,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            rays: DEFAULT_RAYS,
            shots_per_submit: 64,
            seed: 0,
        }
    }
}

impl RadiosityOptions {
    pub fn check(&self) -> Result<()> {
        if !(self.epsilon.is_finite() && self.epsilon >= 0.0 && self.epsilon < 1.0) {
            return Err(Error::Invalid(format!(
                "--radiosity-epsilon {} (must be in [0, 1))",
                self.epsilon
            )));
        }
        let m = (self.rays as f32).sqrt().round() as u32;
        if self.rays == 0 || m * m != self.rays || m > 16 {
            return Err(Error::Invalid(format!(
                "--radiosity-rays {} (must be a square: 1, 4, 9, ... 256)",
                self.rays
            )));
        }
        if self.max_iterations == 0 || self.shots_per_submit == 0 {
            return Err(Error::Invalid(
                "--radiosity-iterations must be at least 1".into(),
            ));
        }
        Ok(())
    }
}

/// What the solver reports between submissions.
#[derive(Clone, Copy, Debug)]
pub struct RadiosityProgress {
    pub iterations: u32,
    pub max_iterations: u32,
    /// Unshot power over emitted power (luminance).
    pub unshot_fraction: f64,
    pub epsilon: f32,
}

/// A solved (or partly solved) scene: per element, rgb.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RadiositySolution {
    /// Radiosity B (exitance, W/m^2): emitted plus reflected.
    pub radiosity: Vec<Vec3>,
    /// What each element has received and not yet shot on (W/m^2).
    pub unshot: Vec<Vec3>,
    /// Irradiance received over all shots (W/m^2).
    pub received: Vec<Vec3>,
    /// Shots taken.
    pub iterations: u32,
    /// Power that left the shooters, summed over shots (rgb, W).
    pub shot_power: Vec3,
    /// Power put in: the emitters' plus what the punctual lights delivered
    /// to the elements (rgb, W).
    pub emitted_power: Vec3,
    /// GPU time of the solve and the rays it traced.
    pub gpu_ns: f64,
    pub rays: u64,
    pub wall: std::time::Duration,
}

/// Rec. 709 luminance in f64 (power sums over many elements).
pub(crate) fn lum(c: Vec3) -> f64 {
    (0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z) as f64
}

/// The power ledger of a solution: where what was emitted has gone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ledger {
    pub emitted: f64,
    /// Absorbed by the elements: (1 - rho) x received x area.
    pub absorbed: f64,
    /// Received, not yet shot.
    pub unshot: f64,
    /// Shot and received by no element (left the scene, or lost to the
    /// form factors' discretisation): shot - received.
    pub escaped: f64,
}

impl RadiositySolution {
    /// Unshot power over emitted power (luminance).
    pub fn unshot_fraction(&self, mesh: &RadiosityMesh) -> f64 {
        let e = lum(self.emitted_power);
        if e <= 0.0 {
            return 0.0;
        }
        self.power(mesh, &self.unshot) / e
    }

    /// Luminance power of a per-element exitance (x area).
    pub fn power(&self, mesh: &RadiosityMesh, values: &[Vec3]) -> f64 {
        values
            .iter()
            .zip(&mesh.elements)
            .map(|(v, e)| lum(*v) * e.area as f64)
            .sum()
    }

    /// Luminance power balance, each term from the per-element buffers the
    /// device wrote (and the shot total its select pass summed).
    pub fn ledger(&self, mesh: &RadiosityMesh) -> Ledger {
        let mut absorbed = 0.0;
        let mut received = 0.0;
        for (e, h) in mesh.elements.iter().zip(&self.received) {
            let rho = Vec3::from_slice(&e.rho[..3]);
            absorbed += lum(*h * (Vec3::ONE - rho)) * e.area as f64;
            received += lum(*h) * e.area as f64;
        }
        let light_received =
            lum(self.emitted_power) - lum(Vec3::from(mesh.emitted_power().map(|x| x as f32)));
        Ledger {
            emitted: lum(self.emitted_power),
            absorbed,
            unshot: self.power(mesh, &self.unshot),
            escaped: lum(self.shot_power) - (received - light_received),
        }
    }

    /// The ambient term of progressive refinement (Cohen et al. 1988): the
    /// unshot power spread over the scene's area, times the inter-reflection
    /// factor; added as rho x ambient, it stands in for the light not yet
    /// shot, so an early image has about the final brightness. Cohen's
    /// factor, 1 / (1 - mean reflectance), assumes a closed scene, whose
    /// form factors sum to 1; in an open one (the Cornell box's open front)
    /// a shot only lands its fraction kappa on surfaces, so the factor here
    /// is kappa / (1 - rho kappa), kappa measured from the shots so far
    /// (received over shot power; 1 before the first shot). The Cornell
    /// box's mean after 8 shots: 1.30 of the converged with Cohen's factor.
    pub fn ambient(&self, mesh: &RadiosityMesh) -> Vec3 {
        let mut unshot = Vec3::ZERO;
        let mut rho = Vec3::ZERO;
        let mut area = 0.0f32;
        for (e, u) in mesh.elements.iter().zip(&self.unshot) {
            unshot += *u * e.area;
            rho += Vec3::from_slice(&e.rho[..3]) * e.area;
            area += e.area;
        }
        if area <= 0.0 {
            return Vec3::ZERO;
        }
        let shot = lum(self.shot_power);
        let kappa = if shot > 0.0 {
            (1.0 - self.ledger(mesh).escaped / shot).clamp(0.0, 1.0) as f32
        } else {
            1.0
        };
        let rho = rho / area;
        unshot / area * kappa / (Vec3::ONE - rho * kappa).max(Vec3::splat(1e-3))
    }

    /// Rows of the display's value buffer (bindings.glsl: radiosity_values):
    /// each welded vertex's radiosity (the area-weighted mean of the
    /// elements around it), then each element's own; with `ambient`, each
    /// element's rho x ambient added first.
    pub fn display_values(&self, mesh: &RadiosityMesh, ambient: bool) -> Vec<[f32; 4]> {
        let amb = if ambient {
            self.ambient(mesh)
        } else {
            Vec3::ZERO
        };
        let shown: Vec<Vec3> = mesh
            .elements
            .iter()
            .zip(&self.radiosity)
            .map(|(e, b)| *b + Vec3::from_slice(&e.rho[..3]) * amb)
            .collect();
        let mut sum = vec![Vec3::ZERO; mesh.vertex_count as usize];
        let mut weight = vec![0.0f32; mesh.vertex_count as usize];
        for ((e, verts), b) in mesh.elements.iter().zip(&mesh.element_vertices).zip(&shown) {
            for &v in verts {
                sum[v as usize] += *b * e.area;
                weight[v as usize] += e.area;
            }
        }
        sum.iter()
            .zip(&weight)
            .map(|(s, &w)| if w > 0.0 { *s / w } else { Vec3::ZERO })
            .chain(shown.iter().copied())
            .map(|v| v.extend(0.0).to_array())
            .collect()
    }

    /// Writes the solution for `mesh` (its fingerprint and patch size go in
    /// the header, so a load can rebuild and check the mesh).
    pub fn save(&self, mesh: &RadiosityMesh, path: &Path) -> Result<()> {
        let mut bytes = Vec::new();
        bytes.extend(MAGIC);
        bytes.extend(mesh.fingerprint().to_le_bytes());
        bytes.extend(mesh.patch_size.to_le_bytes());
        bytes.extend((mesh.elements.len() as u32).to_le_bytes());
        bytes.extend(self.iterations.to_le_bytes());
        for v in [self.shot_power, self.emitted_power] {
            bytes.extend(bytemuck::bytes_of(&v.to_array()));
        }
        for list in [&self.radiosity, &self.unshot, &self.received] {
            for v in list.iter() {
                bytes.extend(bytemuck::bytes_of(&v.to_array()));
            }
        }
        // Written beside and renamed, so a failed write leaves no half file.
        let tmp = path.with_extension("part");
        let io = |source| Error::Io {
            path: path.to_path_buf(),
            source,
        };
        std::fs::write(&tmp, &bytes).map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// The patch size a saved solution was made with (to rebuild its mesh).
    pub fn saved_patch_size(path: &Path) -> Result<f32> {
        let bytes = read(path)?;
        Ok(f32::from_le_bytes(bytes[16..20].try_into().unwrap()))
    }

    /// Reads a solution saved for `mesh`; refuses one made for another
    /// scene or patch size.
    pub fn load(mesh: &RadiosityMesh, path: &Path) -> Result<RadiositySolution> {
        let bytes = read(path)?;
        let bad = |detail: String| {
            Error::Invalid(format!("radiosity solution {}: {detail}", path.display()))
        };
        let fingerprint = u64::from_le_bytes(bytes[8..16].try_into().unwrap());
        let n = u32::from_le_bytes(bytes[20..24].try_into().unwrap()) as usize;
        if n != mesh.elements.len() || fingerprint != mesh.fingerprint() {
            return Err(bad(format!(
                "it was solved for another scene or patch size ({n} elements, this scene has {} at patch size {})",
                mesh.elements.len(),
                mesh.patch_size
            )));
        }
        let want = HEADER + 3 * n * 12;
        if bytes.len() != want {
            return Err(bad(format!(
                "{} bytes, expected {want} for {n} elements",
                bytes.len()
            )));
        }
        let v3 = |at: usize| -> Vec3 {
            let f: &[f32] = bytemuck::cast_slice(&bytes[at..at + 12]);
            Vec3::from_slice(f)
        };
        let list =
            |k: usize| -> Vec<Vec3> { (0..n).map(|i| v3(HEADER + (k * n + i) * 12)).collect() };
        let s = RadiositySolution {
            iterations: u32::from_le_bytes(bytes[24..28].try_into().unwrap()),
            shot_power: v3(28),
            emitted_power: v3(40),
            radiosity: list(0),
            unshot: list(1),
            received: list(2),
            ..Default::default()
        };
        if [&s.radiosity, &s.unshot, &s.received]
            .iter()
            .any(|l| l.iter().any(|v| !v.is_finite()))
        {
            return Err(bad("it holds non-finite values".into()));
        }
        Ok(s)
    }
}

const MAGIC: &[u8; 8] = b"VKWRAD01";
/// Magic, fingerprint, patch size, element count, iterations, shot and
/// emitted power.
const HEADER: usize = 8 + 8 + 4 + 4 + 4 + 12 + 12;

fn read(path: &Path) -> Result<Vec<u8>> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return Err(Error::Invalid(format!(
            "{} is not a vkwave radiosity solution (no VKWRAD01 header)",
            path.display()
        )));
    }
    Ok(bytes)
}
