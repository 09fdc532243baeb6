//! The path tracer's BSDF (shaders/common/principled.glsl), run on the GPU by
//! shaders/probe/bsdf.comp: sampling matches the evaluated pdf (chi-square),
//! sample weights equal f cos / pdf, reciprocity, and energy bounds.

mod common;

use common::with_gpu;
use glam::Vec3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use statrs::distribution::{ChiSquared, ContinuousCDF};
use std::f32::consts::PI;
use vkwave::gpu_types::GpuBsdfProbe;
use vkwave::scene::{
    Anisotropy, Clearcoat, DiffuseTransmission, Iridescence, Material, Scene, Sheen, Triangle,
};

fn scene_with(materials: Vec<Material>) -> Scene {
    Scene {
        name: "bsdf probe".into(),
        triangles: vec![Triangle::flat([Vec3::ZERO, Vec3::X, Vec3::Y], 0)],
        materials,
        ..Default::default()
    }
}

/// Runs the probe on `queries` for each material of `materials` in turn.
fn probe(materials: &[Material], which: usize, queries: &[GpuBsdfProbe]) -> Vec<GpuBsdfProbe> {
    with_gpu(|gpu| {
        let gs = gpu.upload(&scene_with(materials.to_vec())).unwrap();
        gpu.probe_bsdf(&gs, which as u32, queries).unwrap()
    })
}

fn query(wo: Vec3, wi: Vec3, u: [f32; 3], front: bool) -> GpuBsdfProbe {
    query_tilted(wo, wi, u, front, 0.0)
}

/// A query whose clearcoat normal is tilted by `tilt` radians towards +x
/// (a coat normal map).
fn query_tilted(wo: Vec3, wi: Vec3, u: [f32; 3], front: bool, tilt: f32) -> GpuBsdfProbe {
    GpuBsdfProbe {
        wo_u0: wo.extend(u[0]).to_array(),
        wi_u1: wi.extend(u[1]).to_array(),
        u2_front: [u[2], front as u32 as f32, tilt, 0.0],
        ..Default::default()
    }
}

fn v3(a: [f32; 4]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

fn dir(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

fn wo_at(deg: f32) -> Vec3 {
    dir(deg.to_radians(), 0.3)
}

fn named(name: &str, base: Vec3, edit: impl FnOnce(&mut Material)) -> Material {
    let mut m = Material::diffuse(name, base);
    edit(&mut m);
    m
}

fn rough_plastic() -> Material {
    named("rough plastic", Vec3::new(0.8, 0.5, 0.3), |m| {
        m.roughness = 0.5
    })
}
fn rough_metal() -> Material {
    named("rough metal", Vec3::new(0.9, 0.6, 0.3), |m| {
        m.metallic = 1.0;
        m.roughness = 0.4;
    })
}
fn rough_glass() -> Material {
    named("rough glass", Vec3::new(0.9, 0.95, 1.0), |m| {
        m.transmission = 1.0;
        m.roughness = 0.4;
    })
}
fn thin_glass() -> Material {
    named("thin rough glass", Vec3::ONE, |m| {
        m.transmission = 1.0;
        m.roughness = 0.45;
        m.thin = true;
    })
}
fn mixed() -> Material {
    named("metal + glass + plastic", Vec3::new(0.7, 0.7, 0.5), |m| {
        m.metallic = 0.3;
        m.transmission = 0.5;
        m.roughness = 0.6;
    })
}
/// KHR_materials_clearcoat over rough plastic and over rough metal.
fn coated_plastic() -> Material {
    Material {
        name: "coated plastic".into(),
        clearcoat: Clearcoat {
            weight: 1.0,
            roughness: 0.3,
            ..Default::default()
        },
        ..rough_plastic()
    }
}
fn coated_metal() -> Material {
    Material {
        name: "coated metal".into(),
        clearcoat: Clearcoat {
            weight: 0.7,
            roughness: 0.2,
            ..Default::default()
        },
        ..rough_metal()
    }
}
/// KHR_materials_sheen over rough plastic, and with a clearcoat too.
fn sheen_plastic() -> Material {
    Material {
        name: "sheen plastic".into(),
        sheen: Sheen {
            color: Vec3::new(0.8, 0.6, 0.9),
            roughness: 0.5,
            ..Default::default()
        },
        ..rough_plastic()
    }
}
fn sheen_coated() -> Material {
    Material {
        name: "sheen under a coat".into(),
        sheen: Sheen {
            color: Vec3::splat(0.5),
            roughness: 0.3,
            ..Default::default()
        },
        ..coated_plastic()
    }
}
/// KHR_materials_anisotropy: `base` stretched along the frame's tangent (x).
fn anisotropic(base: Material, strength: f32) -> Material {
    Material {
        name: format!("anisotropic {}", base.name),
        anisotropy: Anisotropy {
            strength,
            ..Default::default()
        },
        ..base
    }
}
fn brushed_metal() -> Material {
    anisotropic(rough_metal(), 0.8)
}
fn brushed_glass() -> Material {
    anisotropic(rough_glass(), 0.6)
}
/// KHR_materials_iridescence over plastic and metal.
fn iridescent(base: Material) -> Material {
    Material {
        name: format!("iridescent {}", base.name),
        iridescence: Iridescence {
            factor: 1.0,
            ior: 1.5,
            thickness_max: 450.0,
            ..Default::default()
        },
        ..base
    }
}
/// KHR_materials_diffuse_transmission: `factor` of the diffuse base's
/// light through to the far side, in `color`.
fn translucent(base: Material, factor: f32, color: Vec3) -> Material {
    Material {
        name: format!("translucent {}", base.name),
        diffuse_transmission: DiffuseTransmission {
            factor,
            color,
            ..Default::default()
        },
        ..base
    }
}
/// A translucent rough plastic (a leaf, a lamp shade) and one under a
/// coat and a sheen (all the layers the transmission passes).
fn translucent_plastic() -> Material {
    translucent(rough_plastic(), 0.6, Vec3::new(0.3, 0.9, 0.4))
}
fn translucent_layered() -> Material {
    translucent(sheen_coated(), 0.4, Vec3::new(0.9, 0.8, 0.2))
}
/// The rough (non-delta) materials the per-sample tests run over.
fn rough_materials() -> [Material; 15] {
    [
        rough_plastic(),
        rough_metal(),
        rough_glass(),
        thin_glass(),
        mixed(),
        coated_plastic(),
        coated_metal(),
        sheen_plastic(),
        sheen_coated(),
        brushed_metal(),
        brushed_glass(),
        iridescent(rough_plastic()),
        iridescent(rough_metal()),
        translucent_plastic(),
        translucent_layered(),
    ]
}
fn lambert() -> Material {
    named("lambert", Vec3::ONE, |m| m.specular = 0.0)
}

const THETA_BINS: usize = 16;
const PHI_BINS: usize = 32;
const SUB: usize = 12;

fn bin_of(wi: Vec3) -> usize {
    let theta = wi.z.clamp(-1.0, 1.0).acos();
    let phi = wi.y.atan2(wi.x) + PI;
    let t = ((theta / PI * THETA_BINS as f32) as usize).min(THETA_BINS - 1);
    let p = ((phi / (2.0 * PI) * PHI_BINS as f32) as usize).min(PHI_BINS - 1);
    t * PHI_BINS + p
}

/// Pearson's chi-square test of the sampled directions against the pdf
/// integrated over (theta, phi) bins; failed draws are one more bin, whose
/// expected share is the pdf's missing mass. Returns the p-value.
fn chi_square(m: &Material, wo: Vec3, front: bool) -> f64 {
    chi_square_tilted(m, wo, front, 0.0)
}

/// [`chi_square`] with the clearcoat's normal tilted (query_tilted).
fn chi_square_tilted(m: &Material, wo: Vec3, front: bool, tilt: f32) -> f64 {
    let query = |wo, wi, u, front| query_tilted(wo, wi, u, front, tilt);
    let mut rng = StdRng::seed_from_u64(0x5eed ^ (wo.z.to_bits() as u64));
    let n = 200_000usize;
    let samples: Vec<GpuBsdfProbe> = (0..n)
        .map(|_| query(wo, Vec3::Z, rng.random(), front))
        .collect();
    // Integration points: SUB x SUB midpoints per bin.
    let dt = PI / (THETA_BINS * SUB) as f32;
    let dp = 2.0 * PI / (PHI_BINS * SUB) as f32;
    let mut evals = Vec::with_capacity(THETA_BINS * PHI_BINS * SUB * SUB);
    let mut solid = Vec::with_capacity(evals.capacity());
    for ti in 0..THETA_BINS * SUB {
        for pi in 0..PHI_BINS * SUB {
            let theta = (ti as f32 + 0.5) * dt;
            let phi = (pi as f32 + 0.5) * dp - PI;
            evals.push(query(wo, dir(theta, phi), [0.5; 3], front));
            solid.push(theta.sin() * dt * dp);
        }
    }
    let mats = [m.clone()];
    let out = probe(&mats, 0, &samples);
    let ev = probe(&mats, 0, &evals);

    let bins = THETA_BINS * PHI_BINS;
    let mut observed = vec![0f64; bins + 1];
    for s in &out {
        let pdf = s.sample_wi_pdf[3];
        assert!(
            pdf != 0.0,
            "{}: a rough material drew a delta sample",
            m.name
        );
        if pdf < 0.0 {
            observed[bins] += 1.0;
        } else {
            observed[bin_of(v3(s.sample_wi_pdf))] += 1.0;
        }
    }
    let mut expected = vec![0f64; bins + 1];
    for (q, w) in ev.iter().zip(&solid) {
        let wi = v3(q.wi_u1);
        expected[bin_of(wi)] += (q.f_pdf[3] * w) as f64;
    }
    let mass: f64 = expected[..bins].iter().sum();
    assert!(
        mass < 1.01,
        "{}: the pdf integrates to {mass:.4} over the sphere",
        m.name
    );
    expected[bins] = (1.0 - mass).max(0.0);
    for e in &mut expected {
        *e *= n as f64;
    }
    // Pool the bins expected to hold fewer than 5 samples.
    let (mut chi2, mut k) = (0.0, 0usize);
    let (mut pool_o, mut pool_e) = (0.0, 0.0);
    for (o, e) in observed.iter().zip(&expected) {
        if *e < 5.0 {
            pool_o += o;
            pool_e += e;
        } else {
            chi2 += (o - e) * (o - e) / e;
            k += 1;
        }
    }
    if pool_e > 0.0 {
        chi2 += (pool_o - pool_e) * (pool_o - pool_e) / pool_e.max(5.0);
        k += 1;
    }
    let dof = (k - 1) as f64;
    let p = 1.0 - ChiSquared::new(dof).unwrap().cdf(chi2);
    eprintln!(
        "{} wo.z {:.2} front {front}: chi2 {chi2:.1}, dof {dof}, p {p:.4}, pdf mass {mass:.4}",
        m.name, wo.z
    );
    p
}

#[test]
fn sampling_matches_the_pdf_chi_square() {
    let cases = [
        (rough_plastic(), 30.0, true),
        (rough_plastic(), 75.0, true),
        (rough_metal(), 60.0, true),
        (rough_glass(), 40.0, true),
        (rough_glass(), 20.0, false),
        (rough_glass(), 60.0, false),
        (thin_glass(), 45.0, true),
        (mixed(), 70.0, true),
        (lambert(), 80.0, true),
        (coated_plastic(), 35.0, true),
        (coated_plastic(), 80.0, true),
        (coated_metal(), 50.0, true),
        (sheen_plastic(), 30.0, true),
        (sheen_plastic(), 80.0, true),
        (sheen_coated(), 60.0, true),
        (brushed_metal(), 45.0, true),
        (brushed_metal(), 75.0, true),
        (brushed_glass(), 40.0, true),
        (brushed_glass(), 30.0, false),
        (iridescent(rough_metal()), 50.0, true),
        (translucent_plastic(), 30.0, true),
        (translucent_plastic(), 75.0, false),
        (translucent_layered(), 50.0, true),
    ];
    for (m, deg, front) in cases {
        let p = chi_square(&m, wo_at(deg), front);
        assert!(
            p > 1e-3,
            "{} at {deg} degrees (front {front}): chi-square p-value {p:.2e}",
            m.name
        );
    }
}

#[test]
fn sample_weights_are_f_cos_over_pdf() {
    let mats = rough_materials();
    let mut rng = StdRng::seed_from_u64(7);
    for (i, m) in mats.iter().enumerate() {
        let front = i % 2 == 0;
        let samples: Vec<GpuBsdfProbe> = (0..4000)
            .map(|_| {
                let wo = dir(rng.random_range(0.05..1.5), rng.random_range(-PI..PI));
                query(wo, Vec3::Z, rng.random(), front)
            })
            .collect();
        let out = probe(&mats, i, &samples);
        let again: Vec<GpuBsdfProbe> = out
            .iter()
            .filter(|s| s.sample_wi_pdf[3] > 0.0)
            .map(|s| query(v3(s.wo_u0), v3(s.sample_wi_pdf), [0.5; 3], front))
            .collect();
        assert!(again.len() > 3000, "{}: too few samples", m.name);
        let ev = probe(&mats, i, &again);
        let ok_samples = out.iter().filter(|s| s.sample_wi_pdf[3] > 0.0);
        for (s, e) in ok_samples.zip(&ev) {
            let wi = v3(s.sample_wi_pdf);
            let pdf = e.f_pdf[3];
            let rel = |a: f32, b: f32| (a - b).abs() / b.abs().max(1e-3);
            assert!(
                rel(s.sample_wi_pdf[3], pdf) < 2e-3,
                "{}: sample pdf {} vs evaluated {}",
                m.name,
                s.sample_wi_pdf[3],
                pdf
            );
            let expect = v3(e.f_pdf) * wi.z.abs() / pdf;
            let got = v3(s.sample_weight);
            assert!(
                (got - expect).abs().max_element() <= 2e-3 * expect.max_element().max(1e-2),
                "{}: weight {got} vs f cos / pdf {expect}",
                m.name
            );
            assert_eq!(s.sample_weight[3] == 1.0, wi.z < 0.0);
        }
    }
}

#[test]
fn reflection_is_reciprocal_and_transmission_scales_by_eta_squared() {
    let mats = rough_materials();
    let mut rng = StdRng::seed_from_u64(11);
    for (i, m) in mats.iter().enumerate() {
        let mut fwd = Vec::new();
        let mut back = Vec::new();
        let mut kinds = Vec::new();
        for _ in 0..2000 {
            let wo = dir(rng.random_range(0.05..1.5), rng.random_range(-PI..PI));
            let transmit = (m.transmission > 0.0 || m.diffuse_transmission.factor > 0.0)
                && rng.random_bool(0.5);
            let front = rng.random_bool(0.5);
            let mut wi = dir(rng.random_range(0.05..1.5), rng.random_range(-PI..PI));
            if transmit {
                wi.z = -wi.z;
                // Swapped: the light now arrives from the other medium.
                fwd.push(query(wo, wi, [0.5; 3], front));
                back.push(query(-wi, -wo, [0.5; 3], !front));
            } else {
                fwd.push(query(wo, wi, [0.5; 3], front));
                back.push(query(wi, wo, [0.5; 3], front));
            }
            kinds.push((transmit, front));
        }
        let a = probe(&mats, i, &fwd);
        let b = probe(&mats, i, &back);
        for ((x, y), (transmit, front)) in a.iter().zip(&b).zip(&kinds) {
            let (fx, fy) = (v3(x.f_pdf), v3(y.f_pdf));
            // f_t(wi -> wo) = (eta_wi / eta_wo)^2 f_t(wo -> wi) for solids
            // (the refraction; the diffuse transmission does not bend).
            let scale = if *transmit && !m.thin && m.transmission > 0.0 {
                let eta = if *front { m.ior } else { 1.0 / m.ior };
                eta * eta
            } else {
                1.0
            };
            let expect = fx * scale;
            assert!(
                (fy - expect).abs().max_element() <= 1e-3 * expect.max_element().max(1e-3),
                "{} (transmit {transmit}, front {front}): f(wo, wi) = {fx}, swapped {fy}, expected {expect}",
                m.name
            );
        }
    }
}

/// A clearcoat normal map: the coat's lobe about its own tilted normal is
/// sampled as it is evaluated (chi-square; weights f cos / pdf), and a
/// tilted coat over a white base reflects no more than it receives.
#[test]
fn a_tilted_coat_samples_its_own_lobe() {
    for tilt in [0.25f32, 0.6] {
        for deg in [30.0, 70.0] {
            let p = chi_square_tilted(&coated_plastic(), wo_at(deg), true, tilt);
            assert!(
                p > 1e-3,
                "coat tilted {tilt} at {deg} degrees: p-value {p:.2e}"
            );
        }
    }
    let mats = [coated_metal()];
    let mut rng = StdRng::seed_from_u64(17);
    let tilt = 0.4;
    let samples: Vec<GpuBsdfProbe> = (0..4000)
        .map(|_| {
            let wo = dir(rng.random_range(0.05..1.4), rng.random_range(-PI..PI));
            query_tilted(wo, Vec3::Z, rng.random(), true, tilt)
        })
        .collect();
    let out = probe(&mats, 0, &samples);
    let ok: Vec<&GpuBsdfProbe> = out.iter().filter(|s| s.sample_wi_pdf[3] > 0.0).collect();
    assert!(ok.len() > 3000, "too few samples: {}", ok.len());
    let again: Vec<GpuBsdfProbe> = ok
        .iter()
        .map(|s| query_tilted(v3(s.wo_u0), v3(s.sample_wi_pdf), [0.5; 3], true, tilt))
        .collect();
    let ev = probe(&mats, 0, &again);
    for (s, e) in ok.iter().zip(&ev) {
        let pdf = e.f_pdf[3];
        assert!((s.sample_wi_pdf[3] - pdf).abs() <= 2e-3 * pdf.max(1e-3));
        let expect = v3(e.f_pdf) * s.sample_wi_pdf[2].abs() / pdf;
        let got = v3(s.sample_weight);
        assert!(
            (got - expect).abs().max_element() <= 2e-3 * expect.max_element().max(1e-2),
            "tilted coat: weight {got} vs f cos / pdf {expect}"
        );
    }
    let white = named("coated lambert", Vec3::ONE, |m| {
        m.specular = 0.0;
        m.clearcoat.weight = 1.0;
        m.clearcoat.roughness = 0.3;
    });
    for deg in [10.0, 45.0, 80.0] {
        let n = 20_000;
        let qs: Vec<GpuBsdfProbe> = (0..n)
            .map(|_| query_tilted(wo_at(deg), Vec3::Z, rng.random(), true, tilt))
            .collect();
        let out = probe(std::slice::from_ref(&white), 0, &qs);
        let a = out.iter().map(|s| v3(s.sample_weight)).sum::<Vec3>() / n as f32;
        eprintln!("white lambert under a coat tilted {tilt}: albedo {a} at {deg} degrees");
        assert!(a.max_element() < 1.02, "tilted coat albedo {a} at {deg}");
    }
}

/// Directional albedo: the mean sample weight for one wo (transmitted weights
/// times eta^2 when `importance`, which makes glass conserve energy).
fn albedo(m: &Material, wo: Vec3, front: bool, importance: bool) -> Vec3 {
    let mut rng = StdRng::seed_from_u64(3);
    let n = 100_000;
    let q: Vec<GpuBsdfProbe> = (0..n)
        .map(|_| query(wo, Vec3::Z, rng.random(), front))
        .collect();
    let out = probe(std::slice::from_ref(m), 0, &q);
    let eta = if front { m.ior } else { 1.0 / m.ior };
    let mut sum = Vec3::ZERO;
    for s in &out {
        if s.sample_wi_pdf[3] < 0.0 {
            continue;
        }
        let mut w = v3(s.sample_weight);
        if importance && s.sample_weight[3] == 1.0 && !m.thin {
            w *= eta * eta;
        }
        sum += w;
    }
    sum / n as f32
}

#[test]
fn energy_is_bounded_and_lambert_plastic_metal_and_smooth_glass_conserve_it() {
    let white_metal = named("white rough metal", Vec3::ONE, |m| {
        m.metallic = 1.0;
        m.roughness = 0.5;
    });
    let smooth_glass = named("smooth glass", Vec3::ONE, |m| {
        m.transmission = 1.0;
        m.roughness = 0.0;
    });
    let white_rough_glass = named("white rough glass", Vec3::ONE, |m| {
        m.transmission = 1.0;
        m.roughness = 0.3;
    });
    for deg in [10.0, 45.0, 80.0] {
        let wo = wo_at(deg);
        let a = albedo(&lambert(), wo, true, false);
        assert!(
            (a - Vec3::ONE).abs().max_element() < 0.01,
            "lambert albedo {a} at {deg}"
        );
        for front in [true, false] {
            let a = albedo(&smooth_glass, wo, front, true);
            assert!(
                (a - Vec3::ONE).abs().max_element() < 2e-3,
                "smooth glass (front {front}) albedo {a} at {deg}"
            );
            let a = albedo(&white_rough_glass, wo, front, true);
            assert!(a.max_element() < 1.01, "rough glass albedo {a} at {deg}");
        }
        let a = albedo(&white_metal, wo, true, false);
        eprintln!("white rough metal (roughness 0.5) albedo at {deg} degrees: {a}");
        // Kulla-Conty multiple scattering gives back what single scattering loses.
        assert!(
            (a - Vec3::ONE).abs().max_element() < 0.01,
            "white metal albedo {a} at {deg}"
        );
        // Anisotropy: the multiple-scattering tables are isotropic, read at
        // the mean of the two roughnesses: within -5% / +2.5% of all the
        // light over roughness 0.5, at strength 0.5 and 1.
        for strength in [0.5, 1.0] {
            let a = albedo(&anisotropic(white_metal.clone(), strength), wo, true, false);
            eprintln!("white brushed metal (strength {strength}) albedo at {deg} degrees: {a}");
            assert!(
                a.max_element() < 1.03 && a.min_element() > 0.94,
                "white brushed metal (strength {strength}) albedo {a} at {deg}"
            );
        }
        // A white iridescent metal still reflects no more than all.
        let a = albedo(&iridescent(white_metal.clone()), wo, true, false);
        assert!(
            a.max_element() < 1.01,
            "iridescent white metal albedo {a} at {deg}"
        );
        // A clearcoat over a white Lambert base reflects all the light too
        // (the base renormalised), and over a white metal no more than all.
        for cc_roughness in [0.0, 0.3, 1.0] {
            let m = named("coated lambert", Vec3::ONE, |m| {
                m.specular = 0.0;
                m.clearcoat.weight = 1.0;
                m.clearcoat.roughness = cc_roughness;
            });
            let a = albedo(&m, wo, true, false);
            assert!(
                (a - Vec3::ONE).abs().max_element() < 0.01,
                "coated white lambert (coat roughness {cc_roughness}) albedo {a} at {deg}"
            );
        }
        let m = Material {
            clearcoat: Clearcoat {
                weight: 1.0,
                roughness: 0.1,
                ..Default::default()
            },
            ..white_metal.clone()
        };
        let a = albedo(&m, wo, true, false);
        assert!(
            a.max_element() < 1.01,
            "coated white metal albedo {a} at {deg}"
        );
        // A white sheen over a white Lambert reflects all the light (the
        // base renormalised, as under a coat).
        for sheen_roughness in [0.3, 1.0] {
            let m = named("sheen lambert", Vec3::ONE, |m| {
                m.specular = 0.0;
                m.sheen.color = Vec3::ONE;
                m.sheen.roughness = sheen_roughness;
            });
            let a = albedo(&m, wo, true, false);
            assert!(
                (a - Vec3::ONE).abs().max_element() < 0.01,
                "white sheen (roughness {sheen_roughness}) over white lambert: albedo {a} at {deg}"
            );
        }
        // The coat alone (a black base) reflects its albedo: 0.04 at normal
        // incidence, more at grazing; never nothing.
        let m = named("coated black", Vec3::ZERO, |m| {
            m.specular = 0.0;
            m.clearcoat.weight = 1.0;
            m.clearcoat.roughness = 0.3;
        });
        let a = albedo(&m, wo, true, false);
        assert!(
            a.min_element() > 0.035 && a.max_element() < 0.5,
            "coat over black albedo {a} at {deg}"
        );
        // The dielectric layer over a white base: layer plus base reflect all.
        for roughness in [0.0, 0.3, 1.0] {
            let m = named("white plastic", Vec3::ONE, |m| m.roughness = roughness);
            let a = albedo(&m, wo, true, false);
            assert!(
                (a - Vec3::ONE).abs().max_element() < 0.01,
                "white plastic (roughness {roughness}) albedo {a} at {deg}"
            );
        }
    }
    // Random coloured materials never reflect more than they receive.
    let mut rng = StdRng::seed_from_u64(5);
    for k in 0..12 {
        let m = named("random", Vec3::from(rng.random::<[f32; 3]>()), |m| {
            m.metallic = rng.random();
            m.roughness = rng.random_range(0.05..1.0);
            m.transmission = if k % 3 == 0 { rng.random() } else { 0.0 };
        });
        let wo = dir(rng.random_range(0.0..1.5), 0.0);
        let a = albedo(&m, wo, true, true);
        assert!(a.max_element() < 1.01, "{m:?}: albedo {a}");
    }
}

/// The GGX albedo table behind the metal's multiple scattering: E = 1 for a
/// smooth surface, falls with roughness, and E_avg lies in (0, 1].
#[test]
fn ggx_albedo_table_is_sane() {
    let t = with_gpu(|gpu| gpu.ggx_albedo().unwrap());
    let n = vkwave::render::GGX_TABLE_N;
    eprintln!(
        "E(mu = 1, alpha) = {:?}",
        (0..n).map(|j| t[j * n + n - 1]).collect::<Vec<_>>()
    );
    eprintln!("E_avg(alpha) = {:?}", &t[n * n..]);
    for j in 0..n {
        let e_avg = t[n * n + j];
        assert!(e_avg > 0.3 && e_avg <= 1.0, "E_avg[{j}] = {e_avg}");
        for i in 0..n {
            let e = t[j * n + i];
            assert!(e > 0.0 && e <= 1.0 + 1e-3, "E[{i}, {j}] = {e}");
        }
    }
    assert!((t[n - 1] - 1.0).abs() < 1e-3);
    // The Schlick f90 part: (1 - mu)^5 on the mirror row, never above E, and
    // its cosine average 1/21 there (the device holds halves: 1e-3).
    let s = &t[n * n + n..];
    for j in 0..n {
        for i in 0..n {
            let (e, es) = (t[j * n + i], s[j * n + i]);
            assert!(es >= 0.0 && es <= e + 1e-3, "E_s[{i}, {j}] = {es}, E = {e}");
        }
    }
    for (i, &es) in s[..n].iter().enumerate() {
        let mu = (i as f32 / (n - 1) as f32).max(1e-3);
        assert!((es - (1.0 - mu).powi(5)).abs() < 1e-3, "E_s[{i}, 0] = {es}");
    }
    assert!(
        (s[n * n] - 1.0 / 21.0).abs() < 2e-3,
        "E_s,avg(0) = {}",
        s[n * n]
    );
    // Rougher reflects less at normal incidence.
    assert!(t[(n - 1) * n + n - 1] < t[(n / 2) * n + n - 1]);
}

/// KHR_materials_diffuse_transmission: a white base with a white
/// transmission colour scatters all the light, the share `factor` of it
/// to the far side (all of it with no specular layer; under the layer and
/// under a coat, the share of what the layer lets in), from both sides of
/// the surface; coloured, the far side gets the transmission colour.
#[test]
fn diffuse_transmission_conserves_energy_and_splits_by_its_factor() {
    // (reflected, transmitted) mean sample weights for wo.
    let split = |m: &Material, wo: Vec3, front: bool| -> (Vec3, Vec3) {
        let mut rng = StdRng::seed_from_u64(5);
        let n = 100_000;
        let q: Vec<GpuBsdfProbe> = (0..n)
            .map(|_| query(wo, Vec3::Z, rng.random(), front))
            .collect();
        let out = probe(std::slice::from_ref(m), 0, &q);
        let (mut r, mut t) = (Vec3::ZERO, Vec3::ZERO);
        for s in out.iter().filter(|s| s.sample_wi_pdf[3] >= 0.0) {
            assert_eq!(s.sample_weight[3] == 1.0, s.sample_wi_pdf[2] < 0.0);
            if s.sample_weight[3] == 1.0 {
                t += v3(s.sample_weight);
            } else {
                r += v3(s.sample_weight);
            }
        }
        (r / n as f32, t / n as f32)
    };
    for factor in [0.3f32, 1.0] {
        let bare = translucent(lambert(), factor, Vec3::ONE);
        let layered = translucent(named("white plastic", Vec3::ONE, |_| {}), factor, Vec3::ONE);
        let coated = Material {
            clearcoat: Clearcoat {
                weight: 1.0,
                roughness: 0.2,
                ..Default::default()
            },
            ..layered.clone()
        };
        for deg in [10.0, 45.0, 80.0] {
            for front in [true, false] {
                let (r, t) = split(&bare, wo_at(deg), front);
                eprintln!(
                    "{} at {deg} (front {front}): reflected {r}, transmitted {t}",
                    bare.name
                );
                assert!(
                    (r + t - Vec3::ONE).abs().max_element() < 0.01
                        && (t - Vec3::splat(factor)).abs().max_element() < 0.01,
                    "{} (factor {factor}) at {deg}, front {front}: reflected {r}, transmitted {t}",
                    bare.name
                );
                for m in [&layered, &coated] {
                    let (r, t) = split(m, wo_at(deg), front);
                    eprintln!(
                        "{} at {deg} (front {front}): reflected {r}, transmitted {t}",
                        m.name
                    );
                    // What the layers reflect at wo comes first; the rest
                    // goes into the base and splits by the factor.
                    assert!(
                        (r + t - Vec3::ONE).abs().max_element() < 0.015,
                        "{} at {deg}, front {front}: scatters {}, not all",
                        m.name,
                        r + t
                    );
                    assert!(
                        t.min_element() > 0.4 * factor && t.max_element() <= factor + 0.01,
                        "{} at {deg}: transmitted {t} (factor {factor})",
                        m.name
                    );
                }
            }
        }
    }
    // Coloured: the far side takes the transmission colour, the near side
    // the base colour, in proportion to the factor.
    let m = translucent(
        named("red lambert", Vec3::new(0.8, 0.2, 0.2), |m| {
            m.specular = 0.0
        }),
        0.5,
        Vec3::new(0.1, 0.9, 0.3),
    );
    let (r, t) = split(&m, wo_at(40.0), true);
    assert!(
        (r - Vec3::new(0.4, 0.1, 0.1)).abs().max_element() < 0.01
            && (t - Vec3::new(0.05, 0.45, 0.15)).abs().max_element() < 0.01,
        "coloured translucent lambert: reflected {r}, transmitted {t}"
    );
}
