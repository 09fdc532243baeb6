//! The TOML scene format: every example in tests/scenes/ loads and renders,
//! and every input the format rejects is an error naming the object and line.

mod common;

use std::path::Path;
use vkwave::render::{Arch, Integrator, RenderOptions};
use vkwave::scene::{Scene, ShapeKind};

fn examples() -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> =
        std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
    v.sort();
    v
}

#[test]
fn every_example_scene_loads_and_renders() {
    let files = examples();
    assert!(files.len() >= 6, "examples missing: {files:?}");
    for f in files {
        let scene =
            Scene::load(f.to_str().unwrap()).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let report = common::with_gpu(|gpu| {
            let gs = gpu.upload(&scene).unwrap();
            gpu.render(
                &gs,
                &RenderOptions {
                    width: 24,
                    height: 24,
                    spp: 1,
                    // Loading and rendering is the subject, not an
                    // architecture: the wavefront's kernels for these
                    // scenes compile cold in about half the megakernel's
                    // time (57 s of megakernel variants in all, the fog
                    // scene's 8-13 s), and share most with other tests.
                    arch: Arch::Wavefront,
                    // Fog scatters in the path tracer only.
                    integrator: if scene.fog.is_some() {
                        Integrator::Path
                    } else {
                        RenderOptions::default().integrator
                    },
                    ..Default::default()
                },
                &mut |_| {},
            )
            .unwrap()
        });
        let mean = report.film.mean();
        assert!(
            mean.max_element() > 0.01,
            "{}: renders black ({mean:?})",
            f.display()
        );
        assert_eq!(report.nan_samples, 0, "{}", f.display());
    }
}

#[test]
fn examples_contain_what_they_document() {
    let load =
        |n: &str| Scene::load(&format!("{}/tests/scenes/{n}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let shapes = load("shapes.toml");
    let kinds: Vec<&ShapeKind> = shapes.shapes.iter().map(|s| &s.kind).collect();
    for want in [
        ShapeKind::Ellipsoid,
        ShapeKind::Box,
        ShapeKind::Cylinder,
        ShapeKind::Cone,
    ] {
        assert!(kinds.contains(&&want), "{want:?}");
    }
    assert!(kinds
        .iter()
        .any(|k| matches!(k, ShapeKind::Disk { inner } if *inner > 0.0)));
    assert_eq!(shapes.spheres.len(), 1);
    assert_eq!(shapes.planes.len(), 1);
    let cam = load("camera.toml");
    assert_eq!(cam.lens.radius, 0.15);
    assert_eq!(cam.lens.focus_distance, 6.0);
    let lights = load("lights.toml");
    assert_eq!(lights.lights.len(), 3);
    assert_eq!(lights.spheres.len(), 1, "sphere area light");
    assert_eq!(lights.triangles.len(), 2 + 64, "quad and disk area lights");
    let inc = load("gltf_include.toml");
    assert_eq!(inc.triangles.len(), 8);
    assert!(inc.materials.iter().any(|m| m.name == "orange"));
    let mats = load("materials.toml");
    let by_name = |n: &str| mats.materials.iter().find(|m| m.name == n).unwrap();
    assert!(by_name("sheet").thin && by_name("sheet").transmission == 1.0);
    assert_eq!(by_name("glass").attenuation_distance, 1.0);
    assert_eq!(by_name("floor").specular, 0.0);
    assert_eq!(by_name("floor").alpha_cutoff, Some(0.5));
    let paper = &by_name("paper").diffuse_transmission;
    assert_eq!(paper.factor, 0.7);
    assert_eq!(paper.color, glam::Vec3::new(0.7, 1.0, 0.7));
    let jade = load("jade.toml");
    let stone = jade.materials.iter().find(|m| m.name == "jade").unwrap();
    assert!(stone.scatters_inside() && stone.scatter_anisotropy == 0.3);
    let prism = load("prism.toml");
    let flint = prism.materials.iter().find(|m| m.name == "flint").unwrap();
    assert_eq!((flint.ior, flint.dispersion), (1.62, 0.8));
    assert_eq!(prism.shapes.len(), 5, "the prism's five faces");
    let polys = load("polygons.toml");
    let holes = polys
        .shapes
        .iter()
        .filter(|s| matches!(&s.kind, ShapeKind::Polygon { rings, .. } if rings.len() == 2))
        .count();
    assert_eq!(holes, 1);
    let fog = load("fog.toml").fog.expect("fog.toml has fog");
    assert_eq!(fog.sigma_t, glam::Vec3::new(0.06, 0.07, 0.08));
    assert_eq!(fog.albedo, glam::Vec3::splat(0.9));
    assert_eq!(fog.g, 0.4);
    assert!(load("shapes.toml").fog.is_none());
    let smoke = load("smoke.toml").fog.expect("smoke.toml has fog");
    assert_eq!(smoke.density.as_ref().map(|d| d.size), Some([48; 3]));
    assert_eq!(
        smoke.bounds,
        Some((
            glam::Vec3::new(-1.0, 0.0, -1.0),
            glam::Vec3::new(1.0, 2.0, 1.0)
        ))
    );
}

fn err_of(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, text).unwrap();
    Scene::load(p.to_str().unwrap())
        .expect_err("must be refused")
        .to_string()
}

const HEAD: &str = "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\n";

#[test]
fn unknown_keys_are_errors_with_the_line() {
    let e = err_of(&format!(
        "{HEAD}[[objects]]\ntype = \"sphere\"\nradius = 1.0\ncolour = 3\n"
    ));
    assert!(e.contains("colour") && e.contains("bad.toml:"), "{e}");
    let e = err_of(&format!(
        "{HEAD}[[objects]]\ntype = \"box\"\nsize = [1.0, 1.0, 1.0]\nradius = 2.0\n"
    ));
    assert!(
        e.contains("'radius' does not apply to a box") && e.contains(":5"),
        "{e}"
    );
    let e = err_of(&format!("{HEAD}[[objects]]\ntype = \"torus\"\n"));
    assert!(e.contains("unknown object type"), "{e}");
    let e = err_of("[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\nzoom = 2\n");
    assert!(e.contains("zoom"), "{e}");
}

#[test]
fn bad_fog_is_an_error_with_the_line() {
    let ball = "[[objects]]\ntype = \"sphere\"\nradius = 1.0\n";
    for (fog, needle) in [
        ("sigma_t = -0.1", "sigma_t"),
        ("sigma_t = 0.0", "sigma_t is 0"),
        ("sigma_t = 0.1\nalbedo = [0.5, 1.2, 0.5]", "albedo"),
        ("sigma_t = 0.1\ng = -1.0", "g -1"),
        ("sigma_t = nan", "sigma_t"),
        ("albedo = 0.5", "sigma_t"),
        ("sigma_t = 0.1\ndensity = 2", "density"),
        ("sigma_t = 0.1\nmin = [0.0, 0.0, 0.0]", "both min and max"),
        (
            "sigma_t = 0.1\nmin = [1.0, 0.0, 0.0]\nmax = [0.0, 1.0, 1.0]",
            "min below its max",
        ),
    ] {
        let e = err_of(&format!("{HEAD}[fog]\n{fog}\n\n{ball}"));
        assert!(e.contains(needle) && e.contains("bad.toml:"), "{fog}: {e}");
    }
}

#[test]
fn invalid_values_name_the_object_and_line() {
    let e = err_of(&format!(
        "{HEAD}[[objects]]\ntype = \"sphere\"\nname = \"ball\"\nradius = -1.0\n"
    ));
    assert!(
        e.contains("object 0 (sphere 'ball')")
            && e.contains("radius = -1 must be > 0")
            && e.contains("bad.toml:5"),
        "{e}"
    );
    let e = err_of(&format!(
        "{HEAD}[[objects]]\ntype = \"polygon\"\nvertices = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]\n"
    ));
    assert!(e.contains("at least 3 vertices"), "{e}");
    let e = err_of(&format!(
        "{HEAD}[[objects]]\ntype = \"polygon\"\nvertices = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.5]]\n"
    ));
    assert!(e.contains("not planar") && e.contains("polygon"), "{e}");
    let e = err_of(&format!(
        "{HEAD}[[objects]]\ntype = \"sphere\"\ncenter = [nan, 0.0, 0.0]\nradius = 1.0\n"
    ));
    assert!(e.contains("'center' is not a finite number"), "{e}");
    let e = err_of(&format!(
        "{HEAD}[[objects]]\ntype = \"sphere\"\nradius = 1.0\nmaterial = \"gold\"\n"
    ));
    assert!(e.contains("no material named 'gold'"), "{e}");
    let e = err_of(&format!(
        "{HEAD}[materials.m]\nroughness = 2.0\n[[objects]]\ntype = \"sphere\"\nradius = 1.0\n"
    ));
    assert!(
        e.contains("material 'm'") && e.contains("roughness = 2"),
        "{e}"
    );
    for (key, value, needle) in [
        ("specular", "1.5", "specular = 1.5 is outside [0, 1]"),
        (
            "attenuation_distance",
            "0.0",
            "attenuation_distance = 0 must be > 0",
        ),
        ("attenuation_color", "[0.0, 0.5, 0.5]", "attenuation_color"),
        (
            "alpha_cutoff",
            "-0.5",
            "alpha_cutoff = -0.5 is outside [0, 1]",
        ),
        (
            "diffuse_transmission",
            "1.2",
            "diffuse_transmission = 1.2 is outside [0, 1]",
        ),
        (
            "diffuse_transmission_color",
            "[0.5, 1.5, 0.5]",
            "diffuse_transmission_color components must be in [0, 1]",
        ),
        ("dispersion", "-0.1", "dispersion = -0.1 must be >= 0"),
        (
            "scatter_albedo",
            "[0.5, 1.5, 0.5]",
            "scatter_albedo components must be in [0, 1]",
        ),
        (
            "scatter_anisotropy",
            "1.0",
            "scatter_anisotropy = 1 must be inside (-1, 1)",
        ),
        // (Without transmission and an attenuation there is no inside.)
        (
            "scatter_albedo",
            "[0.5, 0.5, 0.5]",
            "scatter_albedo needs a solid",
        ),
    ] {
        let e = err_of(&format!(
            "{HEAD}[materials.m]\n{key} = {value}\n[[objects]]\ntype = \"sphere\"\nradius = 1.0\n"
        ));
        assert!(
            e.contains("material 'm'") && e.contains(needle),
            "{key}: {e}"
        );
    }
    let e = err_of(&format!(
        "{HEAD}[[objects]]\ntype = \"disk\"\nradius = 1.0\ninner_radius = 1.5\n"
    ));
    assert!(e.contains("inner_radius"), "{e}");
    let e = err_of(&format!(
        "{HEAD}[[objects]]\ntype = \"box\"\nsize = [1.0, 1.0, 1.0]\nscale = [1.0, 0.0, 1.0]\n"
    ));
    assert!(e.contains("zero"), "{e}");
    let e = err_of(&format!("{HEAD}[[lights]]\ntype = \"spot\"\nposition = [0.0, 1.0, 0.0]\nintensity = [1.0, 1.0, 1.0]\n"));
    assert!(
        e.contains("light 0 (spot)") && e.contains("direction"),
        "{e}"
    );
    let e = err_of(&format!(
        "{HEAD}[[objects]]\ntype = \"gltf\"\npath = \"missing.gltf\"\n"
    ));
    assert!(e.contains("missing.gltf"), "{e}");
    let e = err_of("[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 5.0]\n[[objects]]\ntype = \"sphere\"\nradius = 1.0\n");
    assert!(e.contains("camera") && e.contains("coincide"), "{e}");
    let e = err_of("this is = = not toml");
    assert!(e.contains("bad.toml:1"), "{e}");
}

#[test]
fn the_documented_example_is_a_valid_scene() {
    let doc = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/scene-files.md");
    let text = std::fs::read_to_string(&doc).unwrap();
    let start = text
        .find("```toml\n")
        .expect("a toml example in docs/scene-files.md")
        + 8;
    let end = start + text[start..].find("```").unwrap();
    let scene = vkwave::scene::toml_scene::from_str(&text[start..end], &doc).unwrap();
    assert_eq!(scene.shapes.len(), 1);
    assert_eq!(scene.planes.len(), 1);
    assert!(scene.lens.radius > 0.0);
}

/// The floor rows (10 on) of `a` and `b` at 48 x 48, red channel, rendered
/// by the path tracer (wavefront) and Whitted (megakernel): the same mean
/// within 1% and images within 0.1 relative RMSE (Whitted: 0.25).
fn assert_lit_alike(a: &Scene, b: &Scene, what: &str) {
    assert_lit_alike_scaled(a, b, 1.0, [64, 16], what)
}

/// [`assert_lit_alike`] where `a`'s lamp gives `scale` times `b`'s light,
/// the path tracer and Whitted at `spp`.
fn assert_lit_alike_scaled(a: &Scene, b: &Scene, scale: f64, spp: [u32; 2], what: &str) {
    for (integrator, arch, spp) in [
        (Integrator::Path, Arch::Wavefront, spp[0]),
        (Integrator::Whitted, Arch::Megakernel, spp[1]),
    ] {
        let opts = RenderOptions {
            width: 48,
            height: 48,
            spp,
            integrator,
            arch,
            ..Default::default()
        };
        let (fa, fb) = common::with_gpu(|gpu| {
            let ga = gpu.upload(a).unwrap();
            let fa = gpu.render(&ga, &opts, &mut |_| {}).unwrap().film;
            let gb = gpu.upload(b).unwrap();
            (fa, gpu.render(&gb, &opts, &mut |_| {}).unwrap().film)
        });
        let rows = |f: &vkwave::film::Film| -> Vec<f32> {
            (10..48)
                .flat_map(|y| (0..48).map(move |x| (x, y)))
                .map(|(x, y)| f.radiance(x, y).x)
                .collect()
        };
        let (ra, rb) = (rows(&fa), rows(&fb));
        let mean = |v: &[f32]| v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64;
        let (ma, mb) = (mean(&ra), mean(&rb) * scale);
        let rmse = (ra
            .iter()
            .zip(&rb)
            .map(|(&x, &y)| (x as f64 - y as f64 * scale).powi(2))
            .sum::<f64>()
            / ra.len() as f64)
            .sqrt()
            / mb;
        eprintln!("{what}, {integrator:?}: {ma:.5} against {mb:.5}, relative RMSE {rmse:.4}");
        assert!(mb > 0.01, "{what}, {integrator:?}: the floor is lit ({mb})");
        assert!(
            (ma / mb - 1.0).abs() < 0.01,
            "{what}, {integrator:?}: {ma} against {mb}"
        );
        // (Whitted takes one emitter sample per hit: at 16 spp two ways of
        // sampling one lamp differ by their noise, about 0.13.)
        let limit = if integrator == Integrator::Path {
            0.1
        } else {
            0.25
        };
        assert!(
            rmse < limit,
            "{what}, {integrator:?}: the images differ by {rmse}"
        );
    }
}

/// A floor under an emissive lamp (`lamp`, a TOML object or light).
fn lamp_scene(dir: &Path, name: &str, lamp: &str) -> Scene {
    let text = format!(
        "background = [0.0, 0.0, 0.0]\n\
        [camera]\nposition = [0.0, 1.5, 4.0]\nlook_at = [0.0, 0.5, 0.0]\nfov = 45\n\
        [materials.grey]\nbase_color = [0.6, 0.6, 0.6]\nspecular = 0.0\n\
        [materials.lamp]\nbase_color = [0.0, 0.0, 0.0]\nemission = [5.0, 5.0, 5.0]\ndouble_sided = false\n\
        [[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"grey\"\n{lamp}"
    );
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    Scene::load(p.to_str().unwrap()).unwrap()
}

/// An emissive `disk` object is a light: next-event estimation samples it
/// by area (with MIS against the BSDF's hits), as it does the 64 triangles
/// of a `[[lights]]` disk of the same size, so both light a floor the same
/// (within the polygon's 0.16% less area and the noise), in the path tracer
/// and in Whitted, which sees no light it cannot sample; and the disk
/// object's image is as smooth as the triangles' (only BSDF sampling found
/// it before: 0.22 relative error at 256 spp against 0.010 now).
#[test]
fn an_emissive_disk_object_is_sampled_as_a_light() {
    let disk = "center = [-0.5, 2.0, 0.0]\nnormal = [0.0, -1.0, 0.0]\nradius = 0.5\n";
    let dir = tempfile::tempdir().unwrap();
    let shape = lamp_scene(
        dir.path(),
        "shape.toml",
        &format!("[[objects]]\ntype = \"disk\"\n{disk}material = \"lamp\"\n"),
    );
    let tris = lamp_scene(
        dir.path(),
        "tris.toml",
        &format!("[[lights]]\ntype = \"disk\"\n{disk}radiance = [5.0, 5.0, 5.0]\n"),
    );
    assert!(shape.triangles.is_empty() && !shape.shapes.is_empty());
    assert_lit_alike(&shape, &tris, "disk object against triangle disk");
}

/// An emissive `box` object is a light too, each face picked by its area:
/// it lights a floor as its twelve triangles do.
#[test]
fn an_emissive_box_object_is_sampled_as_a_light() {
    let dir = tempfile::tempdir().unwrap();
    let shape = lamp_scene(
        dir.path(),
        "box.toml",
        "[[objects]]\ntype = \"box\"\ncenter = [-0.5, 1.6, 0.0]\nsize = [0.8, 0.2, 0.5]\nrotate = [0.0, 30.0, 10.0]\nmaterial = \"lamp\"\n",
    );
    let mut tris = shape.clone();
    let b = tris.shapes.pop().unwrap();
    assert!(matches!(b.kind, ShapeKind::Box));
    let c = |x: f32, y: f32, z: f32| b.object_to_world.transform_point3(glam::Vec3::new(x, y, z));
    // Two triangles per face, emitting outwards (the lamp is one-sided).
    for axis in 0..3 {
        for side in [-1.0f32, 1.0] {
            let at = |u: f32, v: f32| {
                let mut p = [0.0; 3];
                p[axis] = side;
                p[(axis + 1) % 3] = u;
                p[(axis + 2) % 3] = v;
                c(p[0], p[1], p[2])
            };
            let (q0, q1, q2, q3) = (at(-1.0, -1.0), at(1.0, -1.0), at(1.0, 1.0), at(-1.0, 1.0));
            let tri = |a, b2, c2| {
                if side > 0.0 {
                    vkwave::scene::Triangle::flat([a, b2, c2], b.material)
                } else {
                    vkwave::scene::Triangle::flat([a, c2, b2], b.material)
                }
            };
            tris.triangles.push(tri(q0, q1, q2));
            tris.triangles.push(tri(q0, q2, q3));
        }
    }
    assert_lit_alike(&shape, &tris, "box object against its triangles");
}

/// The area of shape `s` (its canonical surface, stretched by its
/// transform), by a fine midpoint rule over the canonical parameters: the
/// reference the emitter test scales its tessellation's light by.
fn curved_shape_area(s: &vkwave::scene::Shape) -> f64 {
    use std::f64::consts::PI;
    let m = glam::Mat3::from_mat4(s.object_to_world).as_dmat3();
    let (det, inv_t) = (m.determinant().abs(), m.inverse().transpose());
    // dA_world = |det M| |M^-T n| dA_object.
    let stretch = |n: glam::DVec3| det * (inv_t * n.normalize()).length();
    let n = 400;
    let mut area = 0.0;
    for i in 0..n {
        for j in 0..n {
            let (a, b) = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
            let phi = 2.0 * PI * b;
            let (c, sn) = (phi.cos(), phi.sin());
            let d = 2.0 * PI / (n * n) as f64;
            area += match s.kind {
                ShapeKind::Ellipsoid => {
                    let theta = PI * a;
                    let n = glam::DVec3::new(theta.sin() * c, theta.cos(), theta.sin() * sn);
                    stretch(n) * theta.sin() * PI * d
                }
                // Side (height 2), then the two caps (r dr).
                ShapeKind::Cylinder => {
                    stretch(glam::DVec3::new(c, 0.0, sn)) * 2.0 * d
                        + 2.0 * stretch(glam::DVec3::Y) * a * d
                }
                // Side (slant sqrt 5, s ds), then the base.
                ShapeKind::Cone => {
                    stretch(glam::DVec3::new(2.0 * c, 1.0, 2.0 * sn)) * 5f64.sqrt() * a * d
                        + stretch(glam::DVec3::Y) * a * d
                }
                _ => unreachable!(),
            };
        }
    }
    area
}

/// Emissive ellipsoids, cylinders and cones are lights too: next-event
/// estimation samples them uniformly on their canonical surface and takes
/// how their transform stretches areas at each point into the density
/// (here under uneven scales and a rotation, where that stretch varies over
/// the surface), with MIS against BSDF hits. Each lights a floor as its
/// tessellation (radiosity's triangles) does, times the ratio of their
/// areas, in the path tracer and in Whitted, which saw no light at all from
/// them before (BSDF sampling only found them in the path tracer).
#[test]
fn emissive_ellipsoids_cylinders_and_cones_are_sampled_as_lights() {
    let dir = tempfile::tempdir().unwrap();
    for (kind, keys) in [
        (
            "ellipsoid",
            "radii = [0.5, 0.2, 0.3]\nrotate = [20.0, 30.0, 0.0]",
        ),
        (
            "cylinder",
            "radius = 0.2\nheight = 0.3\nscale = [1.0, 1.0, 2.5]\nrotate = [0.0, 30.0, 60.0]",
        ),
        // (Upside down: its base faces up, its side down to the floor.)
        (
            "cone",
            "radius = 0.35\nheight = 0.5\nscale = [2.0, 1.0, 1.0]\nrotate = [180.0, 0.0, 20.0]",
        ),
    ] {
        // Rotated and scaled about the origin, then moved above the floor.
        let keys = format!("center = [0.0, 0.0, 0.0]\n{keys}\ntranslate = [-0.3, 1.5, 0.0]");
        let shape = lamp_scene(
            dir.path(),
            &format!("{kind}.toml"),
            &format!("[[objects]]\ntype = \"{kind}\"\n{keys}\nmaterial = \"lamp\"\n"),
        );
        let tris = vkwave::radiosity::prepare(&shape);
        assert!(tris.shapes.is_empty() && !tris.triangles.is_empty());
        let tri_area: f64 = tris
            .triangles
            .iter()
            .map(|t| 0.5 * (t.p[1] - t.p[0]).cross(t.p[2] - t.p[0]).length() as f64)
            .sum();
        let ratio = curved_shape_area(&shape.shapes[0]) / tri_area;
        eprintln!("{kind}: area / tessellation's {ratio:.5}");
        // (One emitter sample a hit, weighted by the stretch at the point:
        // at 16 spp Whitted's floor under the cylinder is 0.40 from its
        // tessellation's, per pixel; 128 and 64 spp.)
        assert_lit_alike_scaled(
            &shape,
            &tris,
            ratio,
            [128, 64],
            &format!("{kind} object against its tessellation"),
        );
    }
}
