//! Radiosity (src/radiosity, src/render/radiosity.rs, shaders/radiosity):
//! the mesh's invariants on the CPU; on the device, form factors against
//! closed forms, a closed box against the geometric series, an
//! infinite-plane-like pair against its closed form, the power ledger at
//! every iteration, and the Cornell box against the path tracer; save and
//! reload; both architectures showing the same image. Under validation.

mod common;

use common::with_gpu;
use glam::Vec3;
use std::f64::consts::PI;
use vkwave::radiosity::{RadiosityMesh, RadiosityOptions, RadiositySolution};
use vkwave::render::{Arch, Integrator, RenderOptions};
use vkwave::scene::builtin::push_quad;
use vkwave::scene::{Material, Scene, Triangle};

fn lum(c: Vec3) -> f64 {
    (0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z) as f64
}

/// Solves `scene` (already prepared: triangles only) at `patch_size`.
fn solve(
    scene: &Scene,
    patch_size: f32,
    opts: RadiosityOptions,
) -> (RadiosityMesh, RadiositySolution) {
    let mesh = RadiosityMesh::build(scene, patch_size).unwrap();
    let solution = with_gpu(|gpu| {
        let gs = gpu.upload(scene).unwrap();
        gpu.solve_radiosity(&gs, &mesh, &opts, &mut |_| {}).unwrap()
    });
    (mesh, solution)
}

/// Luminance power received by the elements `pick` selects (by centroid).
fn received_power(mesh: &RadiosityMesh, s: &RadiositySolution, pick: impl Fn(Vec3) -> bool) -> f64 {
    mesh.elements
        .iter()
        .zip(&s.received)
        .filter(|(e, _)| {
            let v0 = Vec3::from(e.v0);
            pick(v0 + (Vec3::from(e.e1) + Vec3::from(e.e2)) / 3.0)
        })
        .map(|(e, h)| lum(*h) * e.area as f64)
        .sum()
}

/// A scene of triangles only (radiosity's test rooms).
fn of_triangles(name: &str, triangles: Vec<Triangle>, materials: Vec<Material>) -> Scene {
    Scene {
        name: name.into(),
        triangles,
        materials,
        ..Default::default()
    }
}

fn black(name: &str) -> Material {
    Material::lambert(name, Vec3::ZERO)
}

/// A square of side `side` centred at `centre` in the plane y = centre.y,
/// facing `towards`.
fn square(out: &mut Vec<Triangle>, centre: Vec3, side: f32, material: u32, towards: Vec3) {
    let h = side * 0.5;
    let c = |x: f32, z: f32| centre + Vec3::new(x, 0.0, z);
    push_quad(
        out,
        [c(-h, -h), c(h, -h), c(h, h), c(-h, h)],
        material,
        towards,
    );
}

/// The form factor between parallel, directly opposed squares of side a at
/// distance d (Howell's catalogue, C-11).
fn parallel_squares(a: f64, d: f64) -> f64 {
    let x = a / d;
    let (x2, y2) = (x * x, x * x);
    let y = x;
    let term = ((1.0 + x2) * (1.0 + y2) / (1.0 + x2 + y2)).sqrt().ln()
        + x * (1.0 + y2).sqrt() * (x / (1.0 + y2).sqrt()).atan()
        + y * (1.0 + x2).sqrt() * (y / (1.0 + x2).sqrt()).atan()
        - x * x.atan()
        - y * y.atan();
    2.0 / (PI * x * y) * term
}

/// A unit emitting square and a black unit square facing it at distance d:
/// the power the second receives over what the first emits is F_12, within
/// 1 % of the closed form (point-to-polygon form factors are exact per
/// receiver point; the receiver's elements integrate over it).
#[test]
fn parallel_squares_form_factor_matches_the_closed_form() {
    for d in [1.0f32, 0.5] {
        let mut t = Vec::new();
        square(&mut t, Vec3::ZERO, 1.0, 0, Vec3::Y);
        square(&mut t, Vec3::new(0.0, d, 0.0), 1.0, 1, Vec3::ZERO);
        let scene = of_triangles(
            "two squares",
            t,
            vec![
                Material::emissive("light", Vec3::ZERO, Vec3::ONE),
                black("receiver"),
            ],
        );
        let (mesh, s) = solve(&scene, 0.05, RadiosityOptions::default());
        let emitted = lum(s.emitted_power);
        assert!((emitted - PI).abs() < 1e-4, "emitted {emitted}");
        let f = received_power(&mesh, &s, |c| c.y > 0.5 * d) / emitted;
        let want = parallel_squares(1.0, d as f64);
        assert!(
            (f / want - 1.0).abs() < 0.01,
            "d {d}: F {f:.5}, closed form {want:.5}"
        );
    }
}

/// A small one-sided emitter at the centre of a closed sphere of black
/// patches (facing in): everything it shoots lands on the sphere, so the
/// received power is the emitted within 1 % (clipping at the emitter's
/// plane included: half of the sphere is behind it).
#[test]
fn a_patch_inside_a_sphere_of_patches_sends_it_all() {
    let shell = vkwave::radiosity::prepare(&Scene {
        spheres: vec![vkwave::scene::Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            material: 1,
        }],
        materials: vec![black("unused"), black("shell")],
        ..Default::default()
    });
    // Inward: flip each facet's winding and normals.
    let mut t: Vec<Triangle> = shell
        .triangles
        .iter()
        .map(|tri| {
            let mut f = *tri;
            f.p.swap(1, 2);
            f.n = [-tri.n[0], -tri.n[2], -tri.n[1]];
            f
        })
        .collect();
    square(&mut t, Vec3::ZERO, 0.1, 0, Vec3::new(0.3, 1.0, 0.2));
    let scene = of_triangles(
        "patch in a sphere",
        t,
        vec![
            Material::emissive("light", Vec3::ZERO, Vec3::ONE),
            black("shell"),
        ],
    );
    let (mesh, s) = solve(&scene, 0.1, RadiosityOptions::default());
    let f = received_power(&mesh, &s, |c| c.length() > 0.5) / lum(s.emitted_power);
    assert!((f - 1.0).abs() < 0.01, "sum of form factors {f:.5}");
}

/// A closed unit cube of one white material (rho 0.5) whose ceiling's middle
/// ninth emits. All power stays inside, so at convergence the total
/// radiosity power is the geometric series Phi (1 + rho + rho^2 + ..) =
/// Phi / (1 - rho), and at every step the ledger closes (emitted is
/// absorbed plus unshot plus escaped), with escaped (the form factors'
/// discretisation loss) small.
#[test]
fn closed_box_converges_to_the_geometric_series() {
    let rho = 0.5f32;
    let mut t = Vec::new();
    let inside = Vec3::splat(0.5);
    let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    let quads = [
        [v(0., 0., 0.), v(1., 0., 0.), v(1., 0., 1.), v(0., 0., 1.)],
        [v(0., 0., 0.), v(0., 1., 0.), v(0., 1., 1.), v(0., 0., 1.)],
        [v(1., 0., 0.), v(1., 1., 0.), v(1., 1., 1.), v(1., 0., 1.)],
        [v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.), v(0., 1., 0.)],
        [v(0., 0., 1.), v(1., 0., 1.), v(1., 1., 1.), v(0., 1., 1.)],
    ];
    for q in quads {
        push_quad(&mut t, q, 0, inside);
    }
    // The ceiling in thirds; the middle one emits.
    for i in 0..3 {
        for j in 0..3 {
            let (x0, z0) = (i as f32 / 3.0, j as f32 / 3.0);
            let (x1, z1) = (x0 + 1.0 / 3.0, z0 + 1.0 / 3.0);
            let m = if i == 1 && j == 1 { 1 } else { 0 };
            push_quad(
                &mut t,
                [v(x0, 1., z0), v(x1, 1., z0), v(x1, 1., z1), v(x0, 1., z1)],
                m,
                inside,
            );
        }
    }
    let scene = of_triangles(
        "closed box",
        t,
        vec![
            Material::lambert("white", Vec3::splat(rho)),
            Material::emissive("light", Vec3::splat(rho), Vec3::ONE),
        ],
    );
    let mesh = RadiosityMesh::build(&scene, 0.1).unwrap();
    let phi = PI / 9.0;
    with_gpu(|gpu| {
        let gs = gpu.upload(&scene).unwrap();
        let mut last = None;
        for iterations in [1u32, 7, 40, 20_000] {
            let opts = RadiosityOptions {
                epsilon: 1e-3,
                max_iterations: iterations,
                ..Default::default()
            };
            let s = gpu.solve_radiosity(&gs, &mesh, &opts, &mut |_| {}).unwrap();
            let l = s.ledger(&mesh);
            assert!(
                (l.emitted - phi).abs() < 1e-4 * phi,
                "emitted {}",
                l.emitted
            );
            let sum = l.absorbed + l.unshot + l.escaped;
            assert!(
                (sum - l.emitted).abs() < 1e-3 * l.emitted,
                "after {} shots: absorbed {} + unshot {} + escaped {} = {sum}, emitted {}",
                s.iterations,
                l.absorbed,
                l.unshot,
                l.escaped,
                l.emitted
            );
            assert!(
                l.escaped.abs() < 0.02 * l.emitted,
                "escaped {} of {}",
                l.escaped,
                l.emitted
            );
            last = Some(s);
        }
        let s = last.unwrap();
        assert!(s.unshot_fraction(&mesh) <= 1e-3);
        let total = s.power(&mesh, &s.radiosity);
        let series = phi / (1.0 - rho as f64);
        assert!(
            (total / series - 1.0).abs() < 0.02,
            "total radiosity power {total:.5}, series {series:.5} after {} shots",
            s.iterations
        );
        // The ambient term makes up for what is unshot: an early solution
        // shown with it has about the final total.
        let early = gpu
            .solve_radiosity(
                &gs,
                &mesh,
                &RadiosityOptions {
                    max_iterations: 30,
                    ..Default::default()
                },
                &mut |_| {},
            )
            .unwrap();
        let shown = |s: &RadiositySolution, ambient: bool| -> f64 {
            let values = s.display_values(&mesh, ambient);
            let rows = &values[mesh.vertex_count as usize..];
            rows.iter()
                .zip(&mesh.elements)
                .map(|(v, e)| lum(Vec3::from_slice(&v[..3])) * e.area as f64)
                .sum()
        };
        let (bare, with) = (shown(&early, false), shown(&early, true));
        assert!(
            (with / total - 1.0).abs() < (bare / total - 1.0).abs() / 3.0,
            "30 shots: {bare:.4} bare, {with:.4} with the ambient term, converged {total:.4}"
        );
    });
}

/// Two large parallel planes (40 x 40 at distance 1, like infinite ones at
/// their middle): the lower emits E, both reflect rho. The closed form for
/// infinite planes is B1 = E / (1 - rho1 rho2), B2 = rho2 B1; the middle
/// elements match it within 2 %.
#[test]
fn parallel_planes_match_the_infinite_closed_form() {
    let (rho1, rho2, le) = (0.5f32, 0.6f32, 1.0f32);
    let mut t = Vec::new();
    square(&mut t, Vec3::ZERO, 40.0, 0, Vec3::Y);
    square(&mut t, Vec3::Y, 40.0, 1, Vec3::ZERO);
    let scene = of_triangles(
        "parallel planes",
        t,
        vec![
            Material::emissive("lower", Vec3::splat(rho1), Vec3::splat(le)),
            Material::lambert("upper", Vec3::splat(rho2)),
        ],
    );
    let opts = RadiosityOptions {
        epsilon: 1e-3,
        rays: 1,
        ..Default::default()
    };
    let (mesh, s) = solve(&scene, 2.0, opts);
    let e = std::f32::consts::PI * le;
    let b1 = e / (1.0 - rho1 * rho2);
    let b2 = rho2 * b1;
    let mut checked = 0;
    for (el, b) in mesh.elements.iter().zip(&s.radiosity) {
        let c = Vec3::from(el.v0) + (Vec3::from(el.e1) + Vec3::from(el.e2)) / 3.0;
        if c.x.abs() > 2.5 || c.z.abs() > 2.5 {
            continue;
        }
        let want = if c.y > 0.5 { b2 } else { b1 };
        assert!(
            (b.x / want - 1.0).abs() < 0.02,
            "element at {c}: B {}, closed form {want}",
            b.x
        );
        checked += 1;
    }
    assert!(checked >= 8, "{checked} middle elements");
}

fn film_mean_at(film: &vkwave::film::Film, pixels: &[usize]) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for &i in pixels {
        let p = film.pixels[i];
        sum += Vec3::new(p[0], p[1], p[2]);
    }
    sum / pixels.len() as f32
}

/// The Cornell box (Lambertian): the radiosity image's mean radiance off the
/// light is within 3 % of the path tracer's (converged: 1024 spp at
/// 48 x 48) per channel; the RMSE is printed. (The light's pixels are left
/// out: at radiance 17 they are most of the image's mean, and their edges
/// are all pixel coverage, not light transport.) Colour bleeding: the white floor and
/// ceiling next to the red wall are redder than next to the green wall.
/// Both architectures show the same image; a saved and reloaded solution
/// gives it back bit for bit.
#[test]
fn cornell_radiosity_matches_the_path_tracer() {
    cornell_against_the_path_tracer(&vkwave::scene::builtin::cornell(), true);
}

/// The same Cornell box as an external glTF file (tests/scenes/cornell.gltf,
/// made by tests/scenes/make_cornell_gltf.py): the loader's materials and
/// normals solve to the same agreement.
#[test]
fn cornell_gltf_radiosity_matches_the_path_tracer() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/cornell.gltf");
    cornell_against_the_path_tracer(&Scene::load(path).unwrap(), false);
}

/// `extras`: also both architectures, save and reload, flat shading.
fn cornell_against_the_path_tracer(scene: &Scene, extras: bool) {
    let prepared = vkwave::radiosity::prepare(scene);
    let mesh =
        RadiosityMesh::build(&prepared, vkwave::radiosity::default_patch_size(&prepared)).unwrap();
    let (w, h) = (48u32, 48u32);
    let base = RenderOptions {
        width: w,
        height: h,
        seed: 5,
        ..Default::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let saved = dir.path().join("cornell.rad");
    with_gpu(|gpu| {
        let mut gs = gpu.upload(&prepared).unwrap();
        let reference = gpu
            .render(
                &gs,
                &RenderOptions {
                    spp: 1024,
                    integrator: Integrator::Path,
                    arch: Arch::Wavefront,
                    ..base.clone()
                },
                &mut |_| {},
            )
            .unwrap()
            .film;
        let s = gpu
            .solve_radiosity(&gs, &mesh, &RadiosityOptions::default(), &mut |_| {})
            .unwrap();
        assert!(s.unshot_fraction(&mesh) <= 0.01);
        s.save(&mesh, &saved).unwrap();
        gpu.attach_radiosity(&mut gs, &mesh, &s, true, false)
            .unwrap();
        let opts = RenderOptions {
            spp: 4,
            integrator: Integrator::Radiosity,
            ..base.clone()
        };
        let (mega, wave) = common::render_both_archs(gpu, &gs, &opts);
        let (mega, wave) = (mega.film, wave.film);
        for (a, b) in mega.pixels.iter().zip(&wave.pixels) {
            for c in 0..3 {
                assert!(
                    (a[c] - b[c]).abs() <= 1e-5 * a[c].abs().max(1.0),
                    "{a:?} vs {b:?}"
                );
            }
        }
        let off_light: Vec<usize> = (0..reference.pixels.len())
            .filter(|&i| reference.pixels[i][..3].iter().all(|&c| c < 1.0))
            .collect();
        assert!(off_light.len() > reference.pixels.len() * 9 / 10);
        let (m, r) = (
            film_mean_at(&mega, &off_light),
            film_mean_at(&reference, &off_light),
        );
        let rmse = (off_light
            .iter()
            .map(|&i| {
                let (a, b) = (mega.pixels[i], reference.pixels[i]);
                (0..3).map(|c| ((a[c] - b[c]) as f64).powi(2)).sum::<f64>() / 3.0
            })
            .sum::<f64>()
            / off_light.len() as f64)
            .sqrt();
        println!("cornell: radiosity mean {m}, path tracer {r}, RMSE {rmse:.4}");
        for c in 0..3 {
            assert!(
                (m[c] / r[c] - 1.0).abs() < 0.03,
                "channel {c}: radiosity {} vs path tracer {}",
                m[c],
                r[c]
            );
        }
        // Colour bleeding on the floor: by the red wall (left of the image)
        // against by the green wall (right).
        let px = |x: u32, y: u32| mega.pixels[(y * w + x) as usize];
        let (left, right) = (px(6, h - 4), px(w - 7, h - 4));
        assert!(
            left[0] / left[1] > 1.2 * right[0] / right[1],
            "floor by the red wall {left:?}, by the green {right:?}"
        );
        if !extras {
            return;
        }
        // Reloaded: the same image, bit for bit.
        let loaded = RadiositySolution::load(&mesh, &saved).unwrap();
        assert_eq!(loaded.radiosity, s.radiosity);
        gpu.attach_radiosity(&mut gs, &mesh, &loaded, true, false)
            .unwrap();
        let again = gpu.render(&gs, &opts, &mut |_| {}).unwrap().film;
        assert_eq!(again.pixels, mega.pixels);
        // Flat shading shows the elements: a different image, the same light.
        gpu.attach_radiosity(&mut gs, &mesh, &loaded, true, true)
            .unwrap();
        let flat = gpu.render(&gs, &opts, &mut |_| {}).unwrap().film;
        assert_ne!(flat.pixels, mega.pixels);
        let fm = film_mean_at(&flat, &off_light);
        assert!((fm.y / m.y - 1.0).abs() < 0.03, "flat {fm} vs Gouraud {m}");
        // The open box's ambient term (kappa-corrected): 8 shots in, the
        // image's mean is within 5 % of the converged one, much closer than
        // without it.
        let early = gpu
            .solve_radiosity(
                &gs,
                &mesh,
                &RadiosityOptions {
                    max_iterations: 8,
                    ..Default::default()
                },
                &mut |_| {},
            )
            .unwrap();
        let mut shown = |ambient: bool| {
            gpu.attach_radiosity(&mut gs, &mesh, &early, ambient, false)
                .unwrap();
            film_mean_at(
                &gpu.render(&gs, &opts, &mut |_| {}).unwrap().film,
                &off_light,
            )
            .y / m.y
        };
        let (with, without) = (shown(true), shown(false));
        assert!(
            (with - 1.0).abs() < 0.05 && (with - 1.0).abs() < 0.5 * (without - 1.0).abs(),
            "8 shots: mean {with:.3} of the converged with the ambient term, {without:.3} without"
        );
    });
}

/// A solution for another mesh, a truncated file and a file that is not a
/// solution are refused with what is wrong; radiosity without a solution
/// attached is refused too.
#[test]
fn bad_solutions_are_refused() {
    let scene = vkwave::scene::builtin::cornell();
    let mesh = RadiosityMesh::build(&scene, 0.5).unwrap();
    let other = RadiosityMesh::build(&scene, 0.7).unwrap();
    let s = RadiositySolution {
        radiosity: vec![Vec3::ONE; mesh.elements.len()],
        unshot: vec![Vec3::ZERO; mesh.elements.len()],
        received: vec![Vec3::ZERO; mesh.elements.len()],
        ..Default::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.rad");
    s.save(&mesh, &path).unwrap();
    assert_eq!(RadiositySolution::load(&mesh, &path).unwrap(), s);
    let e = RadiositySolution::load(&other, &path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("another scene or patch size"), "{e}");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 5]).unwrap();
    let e = RadiositySolution::load(&mesh, &path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("bytes, expected"), "{e}");
    std::fs::write(&path, b"not a solution at all, just text").unwrap();
    let e = RadiositySolution::load(&mesh, &path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a vkwave radiosity solution"), "{e}");
    let e = RadiositySolution::load(&mesh, &dir.path().join("missing.rad"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.rad"), "{e}");
    let e = RadiosityMesh::build(&scene, -1.0).unwrap_err().to_string();
    assert!(e.contains("--patch-size"), "{e}");
    let e = RadiosityMesh::build(&scene, 1e-4).unwrap_err().to_string();
    assert!(e.contains("larger patch size"), "{e}");
    with_gpu(|gpu| {
        let gs = gpu.upload(&scene).unwrap();
        let opts = RenderOptions {
            width: 8,
            height: 8,
            spp: 1,
            integrator: Integrator::Radiosity,
            ..Default::default()
        };
        let e = gpu
            .render(&gs, &opts, &mut |_| {})
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("solve one"), "{e}");
    });
}

/// The mesh (CPU): elements cover each triangle's area exactly; each
/// shooting patch is the union of its elements; a square's two triangles
/// share the diagonal's vertices ((n + 1)^2 vertices in all), while the
/// Cornell box's walls keep their own vertices along the creases.
#[test]
fn mesh_elements_tile_triangles_and_weld_across_flat_edges() {
    let mut t = Vec::new();
    square(&mut t, Vec3::ZERO, 2.0, 0, Vec3::Y);
    let scene = Scene {
        triangles: t,
        materials: vec![Material::lambert("grey", Vec3::splat(0.5))],
        ..Default::default()
    };
    let mesh = RadiosityMesh::build(&scene, 0.3).unwrap();
    let n = mesh.triangles[0][0];
    assert_eq!(mesh.triangles[1][0], n);
    assert_eq!(n % vkwave::radiosity::SHOOTER_SPLIT, 0);
    assert_eq!(mesh.elements.len() as u32, 2 * n * n);
    assert_eq!(mesh.vertex_count, (n + 1) * (n + 1));
    assert!((mesh.area() - 4.0).abs() < 1e-4, "area {}", mesh.area());
    for (i, sh) in mesh.shooters.iter().enumerate() {
        let members = &mesh.elements
            [sh.first_element as usize..(sh.first_element + sh.element_count) as usize];
        assert!(members.iter().all(|e| e.shooter == i as u32));
        let sum: f32 = members.iter().map(|e| e.area).sum();
        assert!(
            (sum - sh.area).abs() < 1e-5 * sh.area.max(1.0),
            "{sum} vs {}",
            sh.area
        );
        // Each element's centroid lies inside its shooter (same plane).
        let (a, e1, e2) = (Vec3::from(sh.v0), Vec3::from(sh.e1), Vec3::from(sh.e2));
        for e in members {
            let c = Vec3::from(e.v0) + (Vec3::from(e.e1) + Vec3::from(e.e2)) / 3.0 - a;
            let nrm = e1.cross(e2);
            let u = c.cross(e2).dot(nrm) / nrm.length_squared();
            let v = e1.cross(c).dot(nrm) / nrm.length_squared();
            assert!(u > 0.0 && v > 0.0 && u + v < 1.0, "({u}, {v})");
        }
        // Elements face the way the triangle's normals do (+y).
        for e in members {
            assert!(Vec3::from(e.e1).cross(Vec3::from(e.e2)).y > 0.0);
        }
    }
    // The Cornell box: floor and walls meet at creases without welding.
    let cornell = vkwave::scene::builtin::cornell();
    let m = RadiosityMesh::build(&cornell, 0.5).unwrap();
    let welded_max: u32 = m
        .triangles
        .iter()
        .map(|t| (t[0] + 1) * (t[0] + 2) / 2)
        .sum();
    assert!(m.vertex_count < welded_max);
    let mut normals: Vec<Vec<Vec3>> = vec![Vec::new(); m.vertex_count as usize];
    for (e, verts) in m.elements.iter().zip(&m.element_vertices) {
        let n = Vec3::from(e.e1).cross(Vec3::from(e.e2)).normalize();
        for &v in verts {
            normals[v as usize].push(n);
        }
    }
    for ns in &normals {
        assert!(
            ns.iter().all(|n| n.dot(ns[0]) > 0.86),
            "a vertex welded across a crease"
        );
    }
}

/// Analytic shapes become meshes of about their area (32 segments around),
/// facing outwards; an infinite plane and a holed polygon are left as they
/// are, with warnings.
#[test]
fn shapes_are_tessellated_to_their_area_facing_out() {
    use glam::{Mat4, Vec2};
    use vkwave::scene::{Plane, Shape, ShapeKind, Sphere};
    let shape = |kind: ShapeKind, m: Mat4| Shape {
        name: format!("{kind:?}"),
        kind,
        object_to_world: m,
        material: 0,
    };
    let at = Mat4::from_translation(Vec3::new(5.0, 0.0, 0.0));
    let square = vec![
        Vec2::new(-1.0, -1.0),
        Vec2::new(1.0, -1.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(-1.0, 1.0),
    ];
    let pi = std::f32::consts::PI;
    let cases: Vec<(Option<Shape>, f32, &str)> = vec![
        (None, 4.0 * pi * 4.0, "sphere r 2"),
        (
            Some(shape(
                ShapeKind::Box,
                at * Mat4::from_scale(Vec3::new(1.0, 2.0, 3.0)),
            )),
            8.0 * (2.0 + 6.0 + 3.0),
            "box",
        ),
        (
            Some(shape(ShapeKind::Cylinder, at)),
            2.0 * pi * 2.0 + 2.0 * pi,
            "cylinder",
        ),
        (
            Some(shape(ShapeKind::Cone, at)),
            pi * 5f32.sqrt() + pi,
            "cone",
        ),
        (
            Some(shape(ShapeKind::Disk { inner: 0.5 }, at)),
            pi * 0.75,
            "disk with a hole",
        ),
        (
            Some(shape(
                ShapeKind::Polygon {
                    rings: vec![square.clone()],
                    convex: true,
                },
                at,
            )),
            4.0,
            "convex polygon",
        ),
    ];
    for (s, want, what) in cases {
        let scene = Scene {
            spheres: if s.is_none() {
                vec![Sphere {
                    center: Vec3::new(1.0, 2.0, 3.0),
                    radius: 2.0,
                    material: 0,
                }]
            } else {
                Vec::new()
            },
            shapes: s.into_iter().collect(),
            materials: vec![Material::lambert("grey", Vec3::splat(0.5))],
            ..Default::default()
        };
        let p = vkwave::radiosity::prepare(&scene);
        assert!(p.spheres.is_empty() && p.shapes.is_empty(), "{what}");
        let area: f32 = p.triangles.iter().map(|t| t.area()).sum();
        assert!(
            (area / want - 1.0).abs() < 0.02,
            "{what}: area {area}, analytic {want}"
        );
        let centre = p.bounds().center();
        if what != "disk with a hole" && what != "convex polygon" {
            for t in &p.triangles {
                let c = (t.p[0] + t.p[1] + t.p[2]) / 3.0;
                let ng = (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]);
                assert!(ng.dot(c - centre) > 0.0, "{what}: a facet faces in");
                assert!(
                    ng.dot(t.n[0] + t.n[1] + t.n[2]) > 0.0,
                    "{what}: normals disagree"
                );
            }
        }
    }
    let holed = Scene {
        shapes: vec![shape(
            ShapeKind::Polygon {
                rings: vec![
                    square,
                    vec![
                        Vec2::new(-0.5, -0.5),
                        Vec2::new(0.5, -0.5),
                        Vec2::new(0.0, 0.5),
                    ],
                ],
                convex: false,
            },
            Mat4::IDENTITY,
        )],
        planes: vec![Plane {
            normal: Vec3::Y,
            offset: 0.0,
            material: 0,
        }],
        materials: vec![Material::lambert("grey", Vec3::splat(0.5))],
        ..Default::default()
    };
    let p = vkwave::radiosity::prepare(&holed);
    assert_eq!(p.shapes.len(), 1);
    assert_eq!(p.planes.len(), 1);
    assert!(
        p.warnings.iter().any(|w| w.contains("holed polygon")),
        "{:?}",
        p.warnings
    );
    assert!(
        p.warnings.iter().any(|w| w.contains("infinite planes")),
        "{:?}",
        p.warnings
    );
}

/// Two-pass display: mirrors and glass, which the solve treats by their
/// diffuse albedo (black for a mirror), show what they reflect and refract
/// by ray tracing in both architectures, the same image; with the ray
/// depth at 1 they are black.
#[test]
fn mirrors_and_glass_show_the_radiosity_they_reflect() {
    let scene = vkwave::radiosity::prepare(&vkwave::scene::builtin::spheres());
    let mesh = RadiosityMesh::build(&scene, 1.5).unwrap();
    with_gpu(|gpu| {
        let mut gs = gpu.upload(&scene).unwrap();
        let s = gpu
            .solve_radiosity(&gs, &mesh, &RadiosityOptions::default(), &mut |_| {})
            .unwrap();
        gpu.attach_radiosity(&mut gs, &mesh, &s, true, false)
            .unwrap();
        let opts = RenderOptions {
            width: 48,
            height: 36,
            spp: 2,
            integrator: Integrator::Radiosity,
            ..Default::default()
        };
        let (deep, wave) = common::render_both_archs(gpu, &gs, &opts);
        assert!(deep.reflect_rays > 0 && deep.refract_rays > 0);
        for (a, b) in deep.film.pixels.iter().zip(&wave.film.pixels) {
            for c in 0..3 {
                assert!(
                    (a[c] - b[c]).abs() <= 1e-4 * a[c].abs().max(1.0),
                    "{a:?} vs {b:?}"
                );
            }
        }
        let flat = gpu
            .render(
                &gs,
                &RenderOptions {
                    max_depth: 1,
                    ..opts.clone()
                },
                &mut |_| {},
            )
            .unwrap();
        assert_eq!(flat.reflect_rays, 0);
        let all: Vec<usize> = (0..deep.film.pixels.len()).collect();
        let (d, f) = (
            film_mean_at(&deep.film, &all),
            film_mean_at(&flat.film, &all),
        );
        assert!(d.y > 1.05 * f.y, "with reflections {d}, without {f}");
    });
}
