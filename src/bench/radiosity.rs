//! `--integrators radiosity`: the solver against the path tracer.

use super::*;

/// Radiosity on the Cornell box at the default patch size and epsilon, and
/// at half the patch size and a tenth of the epsilon; then the path tracer
/// at 1, 2, 4, .. spp until it is as close to the reference off the light
/// as the closer of the two.
pub(super) fn radiosity_bench(r: &mut Renderer) -> Result<Vec<RadiosityTest>> {
    use crate::radiosity::{default_patch_size, prepare, RadiosityMesh, RadiosityOptions};
    let (size, reference) = cornell_reference()?;
    let scene = prepare(&crate::scene::builtin::cornell());
    let mut gs = r.upload(&scene)?;
    let (base, off) = cornell_setup(r, &gs, size)?;
    let mean_off = |px: &mut dyn Iterator<Item = [f32; 3]>| -> f64 {
        let (mut sum, mut n) = (0.0, 0.0);
        for (p, &o) in px.zip(&off) {
            if o {
                sum += 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64;
                n += 1.0;
            }
        }
        sum / n
    };
    let ref_mean = mean_off(&mut reference.iter().copied());
    let d = default_patch_size(&scene);
    let display = RenderOptions {
        spp: RADIOSITY_DISPLAY_SPP,
        integrator: Integrator::Radiosity,
        arch: Arch::Megakernel,
        ..base.clone()
    };
    let mut out = Vec::new();
    // The default setting's mesh, kept for the shots-to-mean sweep below.
    let mut default_mesh = None;
    for (patch_size, epsilon) in [(d, crate::radiosity::DEFAULT_EPSILON), (0.5 * d, 0.001)] {
        let start = std::time::Instant::now();
        let mesh = RadiosityMesh::build(&scene, patch_size)?;
        let opts = RadiosityOptions {
            patch_size: Some(patch_size),
            epsilon,
            ..Default::default()
        };
        let s = r.solve_radiosity(&gs, &mesh, &opts, &mut |_| {})?;
        let wall = start.elapsed();
        r.attach_radiosity(&mut gs, &mesh, &s, true, false)?;
        let rep = r.render(&gs, &display, &mut |_| {})?;
        out.push(RadiosityTest {
            patch_size,
            epsilon,
            elements: mesh.elements.len(),
            shooters: mesh.shooters.len(),
            iterations: s.iterations,
            solve_gpu_ms: s.gpu_ns / 1e6,
            solve_wall_ms: wall.as_secs_f64() * 1e3,
            mrays: s.rays as f64 / s.gpu_ns.max(1.0) * 1e3,
            display_ms: rep.gpu_ns_all() / 1e6,
            mean_ratio: mean_off(&mut rep.film.pixels.iter().map(|p| [p[0], p[1], p[2]]))
                / ref_mean,
            rel_rmse_off_emitters: crate::quality::relative_rmse(&rep.film, &reference, Some(&off)),
            ..Default::default()
        });
        default_mesh.get_or_insert(mesh);
    }
    // How soon the default setting's image has the right mean: solves of
    // 1, 2, 4, .. shots, each shown with the ambient term.
    let mesh = default_mesh.expect("the default setting ran first");
    let mut shots = 1;
    while shots <= out[0].iterations {
        let opts = RadiosityOptions {
            max_iterations: shots,
            ..Default::default()
        };
        let s = r.solve_radiosity(&gs, &mesh, &opts, &mut |_| {})?;
        r.attach_radiosity(&mut gs, &mesh, &s, true, false)?;
        let rep = r.render(&gs, &display, &mut |_| {})?;
        let px = &mut rep.film.pixels.iter().map(|p| [p[0], p[1], p[2]]);
        let ratio = mean_off(px) / ref_mean;
        if (ratio - 1.0).abs() < 0.03 {
            out[0].shots_to_mean = shots;
            out[0].ms_to_mean = s.gpu_ns / 1e6;
            break;
        }
        shots *= 2;
    }
    let goal = out
        .iter()
        .map(|t| t.rel_rmse_off_emitters)
        .fold(f64::INFINITY, f64::min);
    let mut spp = 1;
    while spp <= PATH_MAX_SPP {
        let rep = r.render(
            &gs,
            &RenderOptions {
                spp,
                ..base.clone()
            },
            &mut |_| {},
        )?;
        let e = crate::quality::relative_rmse(&rep.film, &reference, Some(&off));
        let ms = rep.gpu_ns_all() / 1e6;
        for t in out.iter_mut() {
            if t.path_spp == 0 && e <= t.rel_rmse_off_emitters {
                t.path_spp = spp;
                t.path_ms = ms;
            }
        }
        if e <= goal {
            break;
        }
        spp *= 2;
    }
    Ok(out)
}
