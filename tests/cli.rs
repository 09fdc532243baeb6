//! The `vkwave` binary as a user runs it: renders that write correct files
//! (under --validate, which fails the run on any message), and bad input that
//! exits non-zero with a clear message and leaves no output file behind.

use std::path::Path;

mod common;

use common::{assert_fails_cleanly, render_file, stderr, vkwave, vkwave_ok, Cli};

#[test]
fn render_cornell_png_under_validation() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cornell.png");
    let o = Cli::render("cornell", &out)
        .opt("--width", 64)
        .opt("--spp", 2)
        .arg("--validate")
        .ok();
    assert!(
        !stderr(&o).contains("vulkan:"),
        "validation messages: {}",
        stderr(&o)
    );
    let img = image::open(&out).unwrap().to_rgb8();
    assert_eq!(
        img.dimensions(),
        (64, 64),
        "height follows the camera's 1:1 aspect"
    );
    let mean: f64 = img
        .pixels()
        .map(|p| p.0.iter().map(|&c| c as f64).sum::<f64>())
        .sum::<f64>()
        / (64.0 * 64.0 * 3.0);
    assert!(
        mean > 10.0 && mean < 200.0,
        "neither black nor washed out: mean {mean}"
    );
}

/// The traversal reads its node and leaf rows as texel buffers, or as
/// storage buffers where a scene's rows are more than the device's texel
/// buffers hold (VKWAVE_TRAVERSAL_ROWS=storage forces that here): the same
/// image bit for bit either way, under validation (primitives: triangles,
/// spheres, shapes and planes in the BVH's leaves; the path tracer's
/// wavefront and Whitted's megakernel).
#[test]
fn traversal_rows_as_texels_or_storage_buffers_make_the_same_image() {
    let dir = tempfile::tempdir().unwrap();
    for (scene, integrator) in [("primitives", "path"), ("cornell", "whitted")] {
        let out = |how: &str| dir.path().join(format!("{scene}-{how}.exr"));
        let cli = |path: &Path| {
            Cli::render(scene, path)
                .opt("--integrator", integrator)
                .opt("--width", 48)
                .opt("--spp", 2)
                .arg("--validate")
        };
        let o = cli(&out("texels")).ok();
        assert!(!stderr(&o).contains("storage-rows"), "{}", stderr(&o));
        let o = cli(&out("storage")).ok_with_env("VKWAVE_TRAVERSAL_ROWS", "storage");
        assert!(stderr(&o).contains("storage-rows"), "{}", stderr(&o));
        let a = vkwave::farm::read_exr(&out("texels")).unwrap();
        let b = vkwave::farm::read_exr(&out("storage")).unwrap();
        assert!(a.pixels.iter().any(|p| p[0] > 0.0), "{scene}: black image");
        assert_eq!(a.pixels, b.pixels, "{scene} {integrator}");
    }
}

#[test]
fn render_exr_is_linear_float() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("spheres.exr");
    Cli::render("spheres", &out)
        .opt("--width", 40)
        .opt("--spp", 1)
        .ok();
    let img = image::open(&out).unwrap().to_rgb32f();
    assert_eq!(img.dimensions(), (40, 30));
    let max = img.pixels().flat_map(|p| p.0).fold(0.0f32, f32::max);
    assert!(max > 0.05, "has light: {max}");
}

#[test]
fn missing_scene_file_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    assert_fails_cleanly(
        &["render", "no/such/file.gltf", "-o", out.to_str().unwrap()],
        &out,
        "file.gltf",
    );
}

#[test]
fn flattening_the_forest_is_refused_by_name() {
    // 4 x 10^8 placed triangles: only the two-level BVH holds them, and
    // every way of asking for copies says so before anything is allocated.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("forest.png");
    let o = out.to_str().unwrap();
    for extra in [
        &["--flatten"][..],
        &["--accel", "kdtree"][..],
        &["--integrator", "radiosity"][..],
    ] {
        let mut args = vec!["render", "forest", "--width", "16", "-o", o];
        args.extend_from_slice(extra);
        assert_fails_cleanly(&args, &out, "two-level BVH");
    }
}

#[test]
fn malformed_gltf_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.gltf");
    std::fs::write(&bad, br#"{"asset": {"version": "2.0"}, "meshes": [{"primitives": []}], "accessors": [{"count": -1}]}"#).unwrap();
    let out = dir.path().join("x.png");
    assert_fails_cleanly(
        &["render", bad.to_str().unwrap(), "-o", out.to_str().unwrap()],
        &out,
        "bad.gltf",
    );
}

#[test]
fn unknown_output_format_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.bmp");
    assert_fails_cleanly(
        &[
            "render",
            "cornell",
            "--width",
            "8",
            "--spp",
            "1",
            "-o",
            out.to_str().unwrap(),
        ],
        &out,
        ".bmp",
    );
}

#[test]
fn unknown_device_lists_the_devices() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    assert_fails_cleanly(
        &[
            "render",
            "cornell",
            "--device",
            "no-such-gpu",
            "-o",
            out.to_str().unwrap(),
        ],
        &out,
        "available",
    );
}

#[test]
fn scenes_and_info_list_what_is_there() {
    let o = vkwave(&["scenes"]);
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    for name in ["cornell", "spheres", "heavy"] {
        assert!(s.contains(name), "{s}");
    }
    let o = vkwave_ok(&["info"]);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("maxStorageBufferRange") && s.contains('*'),
        "{s}"
    );
}

/// `vkwave warmup` compiles what the first renders use: the path tracer's
/// kernels as a plain render uses them, and as `vkwave serve` and denoised
/// renders do (recording AOVs, then the a-trous filter), each listed with
/// its compile time. The kernels that do not read the AOV constant
/// (extend, shadow, generate, indirect args) are one pipeline for both:
/// six wavefront kernels, two of them twice, the GGX table and four of
/// the filter.
#[test]
fn warmup_compiles_the_plain_and_the_viewer_variants() {
    let o = vkwave_ok(&[
        "warmup",
        "cornell",
        "--integrator",
        "path",
        "--arch",
        "wavefront",
    ]);
    let s = String::from_utf8_lossy(&o.stdout);
    for line in [
        "shade                    path[lambert]/bvh",
        "shade                    path+aov[lambert]/bvh",
        "denoise a-trous          any scene",
    ] {
        assert!(s.contains(line), "no '{line}' in:\n{s}");
    }
    for (kernel, n) in [
        ("extend ", 1),
        ("generate ", 1),
        ("accumulate ", 2),
        ("shade ", 2),
    ] {
        let found = s.lines().filter(|l| l.starts_with(kernel)).count();
        assert_eq!(found, n, "{kernel}in:\n{s}");
    }
    assert!(s.contains("13 pipelines"), "{s}");
}

/// The path tracer with a time budget writes checkpoints and the final image,
/// and the AOVs beside it: albedo of the Cornell walls, unit normals, finite
/// distances inside the box.
#[test]
fn path_render_with_time_limit_checkpoints_and_aovs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("box.exr");
    let o = Cli::render("cornell", &out)
        .opt("--integrator", "path")
        .opt("--width", 32)
        .opt("--time", 4)
        .opt("--checkpoint", 2)
        .arg("--aov")
        .arg("--validate")
        .ok();
    let err = stderr(&o);
    let spp: u32 = err
        .split(" spp, path")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no sample count in: {err}"));
    assert!(spp >= 2, "a 4 s budget takes at least two samples: {err}");
    let img = image::open(&out).unwrap().to_rgb32f();
    assert_eq!(img.dimensions(), (32, 32));
    let albedo = image::open(dir.path().join("box.albedo.exr"))
        .unwrap()
        .to_rgb32f();
    let normal = image::open(dir.path().join("box.normal.exr"))
        .unwrap()
        .to_rgb32f();
    let depth = image::open(dir.path().join("box.depth.exr"))
        .unwrap()
        .to_rgb32f();
    // Above the boxes the pixels see the back wall: white (0.725, 0.71, 0.68),
    // facing -z.
    let a = albedo.get_pixel(16, 8).0;
    assert!(
        (a[0] - 0.725).abs() < 0.02 && (a[2] - 0.68).abs() < 0.02,
        "albedo {a:?}"
    );
    let n = normal.get_pixel(16, 8).0;
    assert!(n[2] < -0.99, "back wall normal faces the camera: {n:?}");
    let d = depth.get_pixel(16, 8).0[0];
    assert!(d > 13.0 && d < 15.0, "distance to the back wall {d}");
    // Moments: mean luminance, mean squared luminance (>= its square), and
    // the emitter fraction: 0 on the wall, (nearly) all samples on the lamp
    // (an edge pixel's antialiasing samples may miss it).
    let moments = image::open(dir.path().join("box.moments.exr"))
        .unwrap()
        .to_rgb32f();
    let m = moments.get_pixel(16, 8).0;
    assert!(
        m[0] > 0.0 && m[1] >= m[0] * m[0] * 0.999 && m[2] == 0.0,
        "wall moments {m:?}"
    );
    let lamp = moments.pixels().map(|p| p.0[2]).fold(0.0f32, f32::max);
    assert!(
        lamp > 0.99,
        "some pixel sees the lamp with its samples: {lamp}"
    );
}

#[test]
fn tonemappers_and_exposure_change_the_png() {
    let dir = tempfile::tempdir().unwrap();
    let mut means = Vec::new();
    for (name, extra) in [
        ("clamp", vec![]),
        ("aces", vec!["--tonemap", "aces"]),
        ("dark", vec!["--exposure", "-2"]),
    ] {
        let out = dir.path().join(format!("{name}.png"));
        let mut args = vec![
            "render",
            "cornell",
            "-o",
            out.to_str().unwrap(),
            "--width",
            "24",
            "--spp",
            "1",
        ];
        args.extend(extra);
        let o = vkwave(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let img = image::open(&out).unwrap().to_rgb8();
        let mean = img.pixels().map(|p| p.0[0] as f64).sum::<f64>() / 576.0;
        means.push(mean);
    }
    assert!(means[1] != means[0], "aces differs from clamp: {means:?}");
    assert!(means[2] < means[0] * 0.8, "two stops darker: {means:?}");
    let o = vkwave(&["render", "cornell", "--exposure", "nan", "-o", "x.png"]);
    assert!(!o.status.success());
}

/// An environment map lights the path tracer; a map with a NaN texel and a
/// missing map are clean errors that name the problem and write nothing.
#[test]
fn environment_maps_light_the_scene_and_bad_ones_fail_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let sky = dir.path().join("sky.exr");
    let (w, h) = (32u32, 64u32);
    let mut data: Vec<f32> = (0..w * h)
        .flat_map(|i| {
            if i < w * h / 2 {
                [2.0, 2.0, 2.5]
            } else {
                [0.1, 0.1, 0.1]
            }
        })
        .collect();
    image::Rgb32FImage::from_raw(w, h, data.clone())
        .unwrap()
        .save(&sky)
        .unwrap();
    let out = dir.path().join("lit.exr");
    Cli::render("spheres", &out)
        .opt("--integrator", "path")
        .opt("--env", sky.to_str().unwrap())
        .opt("--width", 24)
        .opt("--spp", 2)
        .ok();
    let img = image::open(&out).unwrap().to_rgb32f();
    // The top rows see the sky itself.
    let top = img.get_pixel(12, 0).0;
    assert!((top[2] - 2.5).abs() < 0.05, "sky pixel {top:?}");

    data[3 * 5 + 1] = f32::NAN;
    let bad = dir.path().join("bad.exr");
    image::Rgb32FImage::from_raw(w, h, data)
        .unwrap()
        .save(&bad)
        .unwrap();
    let out = dir.path().join("never.png");
    assert_fails_cleanly(
        &[
            "render",
            "spheres",
            "--env",
            bad.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ],
        &out,
        "texel (5, 0)",
    );
    assert_fails_cleanly(
        &[
            "render",
            "spheres",
            "--env",
            "no-such-sky.hdr",
            "-o",
            out.to_str().unwrap(),
        ],
        &out,
        "no-such-sky.hdr",
    );
}

/// --cost writes the traversal-cost heatmap: per pixel, nodes fetched and
/// primitives tested by the camera ray; every ray fetches the root, those
/// that enter the box test primitives, and the PNG is not blank.
#[test]
fn cost_heatmap_counts_the_traversal_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("box.png");
    render_file(
        Path::new("cornell"),
        &out,
        &["--width", "24", "--spp", "1", "--cost"],
    );
    let exr = image::open(dir.path().join("box.cost.exr"))
        .unwrap()
        .to_rgb32f();
    assert_eq!(exr.dimensions(), (24, 24));
    let mut tested = 0;
    for p in exr.pixels() {
        assert!(p[0] >= 1.0, "every ray fetches the root: {p:?}");
        assert_eq!(p[2], p[0] + p[1]);
        tested += (p[1] >= 1.0) as usize;
    }
    assert!(
        tested > 24 * 24 * 9 / 10,
        "rays into the box test primitives"
    );
    let png = image::open(dir.path().join("box.cost.png"))
        .unwrap()
        .to_rgb8();
    assert!(png.pixels().any(|p| p.0 != [0, 0, 0]));
}

/// `bench --traversal-only` writes the traversal table and the very rays it
/// traced (32-byte GpuRay records) for peers.
#[test]
fn bench_traversal_only_writes_its_rays() {
    let dir = tempfile::tempdir().unwrap();
    vkwave_ok(&[
        "bench",
        "--traversal-only",
        "--scenes",
        "cornell",
        "--size",
        "16",
        "--runs",
        "1",
        "-o",
        dir.path().to_str().unwrap(),
    ]);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("bench.json")).unwrap()).unwrap();
    let rows = json["traversal"].as_array().unwrap();
    let kinds: Vec<&str> = rows.iter().map(|r| r["rays"].as_str().unwrap()).collect();
    assert_eq!(
        kinds,
        ["camera", "diffuse", "diffuse, sorted", "diffuse any-hit"]
    );
    for r in rows {
        assert!(r["mrays"].as_f64().unwrap() > 0.0);
        assert!(r["nodes_per_ray"].as_f64().unwrap() >= 1.0);
        let simd = r["simd_use"].as_f64().unwrap();
        assert!(simd > 0.0 && simd <= 1.0, "SIMD use {simd}");
    }
    // Sorting reorders the same rays: the same work in total.
    assert_eq!(rows[1]["count"], rows[2]["count"]);
    assert_eq!(rows[1]["nodes_per_ray"], rows[2]["nodes_per_ray"]);
    let camera = std::fs::read(dir.path().join("rays-cornell-camera.bin")).unwrap();
    assert_eq!(camera.len(), 16 * 16 * 32);
    let diffuse = std::fs::read(dir.path().join("rays-cornell-diffuse.bin")).unwrap();
    assert_eq!(
        diffuse.len(),
        rows[1]["count"].as_u64().unwrap() as usize * 32
    );
    assert!(json["path_results"].as_array().unwrap().is_empty());
}

/// `--denoise` writes the denoised image at the output path and, with
/// `--keep-noisy`, the raw one beside it: the two differ, and the denoised
/// one is smoother. `--keep-noisy` alone and `--denoise-iterations 0` are
/// refused.
#[test]
fn denoise_writes_the_clean_and_the_noisy_image() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("box.exr");
    let o = Cli::render("cornell", &out)
        .path(32, 4)
        .arg("--denoise")
        .arg("--keep-noisy")
        .ok();
    assert!(
        stderr(&o).contains("denoised (5 a-trous levels)"),
        "{}",
        stderr(&o)
    );
    let clean = image::open(&out).unwrap().to_rgb32f();
    let noisy = image::open(dir.path().join("box.noisy.exr"))
        .unwrap()
        .to_rgb32f();
    let rough = |img: &image::Rgb32FImage| -> f32 {
        (8..14)
            .flat_map(|y| (10..22).map(move |x| (x, y)))
            .map(|(x, y)| (img.get_pixel(x + 1, y).0[0] - img.get_pixel(x, y).0[0]).abs())
            .sum()
    };
    assert!(
        rough(&clean) < 0.5 * rough(&noisy),
        "back wall roughness: denoised {} vs raw {}",
        rough(&clean),
        rough(&noisy)
    );
    // The network: smoother than the raw image too.
    let neural = dir.path().join("neural.exr");
    let o = Cli::render("cornell", &neural)
        .path(32, 4)
        .opt("--denoise", "neural")
        .ok();
    assert!(stderr(&o).contains("denoised (neural)"), "{}", stderr(&o));
    let nn = image::open(&neural).unwrap().to_rgb32f();
    assert!(
        rough(&nn) < 0.5 * rough(&noisy),
        "back wall roughness: neural {} vs raw {}",
        rough(&nn),
        rough(&noisy)
    );
    let bad = dir.path().join("bad.png");
    let o = Cli::render("cornell", &bad)
        .opt("--denoise", "median")
        .run();
    assert!(
        !o.status.success() && stderr(&o).contains("atrous") && stderr(&o).contains("neural"),
        "{}",
        stderr(&o)
    );
    assert!(!bad.exists());
    let o = Cli::render("cornell", &bad).arg("--keep-noisy").run();
    assert!(!o.status.success() && stderr(&o).contains("--denoise"));
    assert_fails_cleanly(
        &[
            "render",
            "cornell",
            "-o",
            bad.to_str().unwrap(),
            "--denoise",
            "--denoise-iterations",
            "0",
        ],
        &bad,
        "iterations 0",
    );
}

/// `--adaptive` writes the spp map beside the image (values between the
/// minimum and --spp, not all equal on the Cornell box) and says how many
/// samples it took; a negative threshold and a minimum over --spp are
/// refused before anything is written.
#[test]
fn adaptive_writes_the_spp_map() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("box.png");
    let o = Cli::render("cornell", &out)
        .path(32, 16)
        .opt("--arch", "wavefront")
        .opt("--adaptive", "0.3")
        .opt("--adaptive-min-spp", 4)
        .ok();
    assert!(
        stderr(&o).contains("spp on average, at most 16"),
        "{}",
        stderr(&o)
    );
    assert!(out.exists());
    let map = image::open(dir.path().join("box.spp.exr"))
        .unwrap()
        .to_rgb32f();
    let v: Vec<f32> = map.pixels().map(|p| p.0[0]).collect();
    assert!(v.iter().all(|&n| (4.0..=16.0).contains(&n)), "{v:?}");
    assert!(v.contains(&4.0) && v.contains(&16.0), "{v:?}");
    let bad = dir.path().join("bad.png");
    for (args, what) in [
        (&["--adaptive", "-0.5"][..], "--adaptive -0.5"),
        (
            &["--adaptive", "0.1", "--adaptive-min-spp", "64"][..],
            "--adaptive-min-spp 64",
        ),
    ] {
        let mut all = vec![
            "render",
            "cornell",
            "-o",
            bad.to_str().unwrap(),
            "--spp",
            "16",
        ];
        all.extend_from_slice(args);
        assert_fails_cleanly(&all, &bad, what);
    }
    assert!(!dir.path().join("bad.spp.exr").exists());
}

/// `--upscale 2` writes a full-size image from paths traced at half the
/// width and height and says what the guide pass and the upsampling cost;
/// a factor of 3 and an odd width are refused before anything is written.
#[test]
fn upscale_writes_a_full_size_image() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("box.png");
    let o = Cli::render("cornell", &out)
        .path(32, 4)
        .opt("--upscale", 2)
        .arg("--denoise")
        .ok();
    assert!(
        stderr(&o).contains("upscaled x2: paths at 16x16"),
        "{}",
        stderr(&o)
    );
    let img = image::open(&out).unwrap();
    assert_eq!((img.width(), img.height()), (32, 32));
    let bad = dir.path().join("bad.png");
    let base = ["render", "cornell", "-o", bad.to_str().unwrap()];
    for (args, what) in [
        (&["--upscale", "3"][..], "--upscale 3"),
        (&["--width", "33", "--upscale", "2"][..], "divisible by 2"),
    ] {
        let mut all = base.to_vec();
        all.extend_from_slice(args);
        assert_fails_cleanly(&all, &bad, what);
    }
}

/// `--integrator radiosity` solves and shows the Cornell box (colour
/// bleeding: the floor by the red wall is redder than by the green one);
/// `--radiosity-save` then `--radiosity-load` gives the same image without
/// solving; bad radiosity input fails cleanly.
#[test]
fn radiosity_renders_saves_and_reloads() {
    let dir = tempfile::tempdir().unwrap();
    let (out, again, sol) = (
        dir.path().join("rad.exr"),
        dir.path().join("again.exr"),
        dir.path().join("cornell.rad"),
    );
    let p = |x: &Path| x.to_str().unwrap().to_string();
    let common = [
        "render",
        "cornell",
        "--integrator",
        "radiosity",
        "--width",
        "32",
        "--spp",
        "2",
        "--patch-size",
        "0.6",
        "--validate",
    ];
    let mut args: Vec<String> = common.iter().map(|s| s.to_string()).collect();
    args.extend(["-o".into(), p(&out), "--radiosity-save".into(), p(&sol)]);
    let o = vkwave_ok(&args.iter().map(|s| s.as_str()).collect::<Vec<_>>());
    let e = stderr(&o);
    assert!(
        e.contains("shooting patches") && e.contains("unshot"),
        "{e}"
    );
    assert!(sol.exists());
    let mut args: Vec<String> = common.iter().map(|s| s.to_string()).collect();
    args.retain(|a| a != "--patch-size" && a != "0.6");
    args.extend(["-o".into(), p(&again), "--radiosity-load".into(), p(&sol)]);
    let o = vkwave_ok(&args.iter().map(|s| s.as_str()).collect::<Vec<_>>());
    assert!(stderr(&o).contains("loaded"), "{}", stderr(&o));
    let a = image::open(&out).unwrap().to_rgb32f();
    let b = image::open(&again).unwrap().to_rgb32f();
    assert_eq!(a.as_raw(), b.as_raw());
    let (w, h) = a.dimensions();
    let (l, r) = (a.get_pixel(4, h - 3), a.get_pixel(w - 5, h - 3));
    assert!(
        l[0] / l[1] > r[0] / r[1],
        "floor by the red wall {l:?}, by the green {r:?}"
    );
    // Bad input: radiosity options without the integrator, a file that is
    // not a solution, a solution for another patch size, a bad epsilon.
    let bad = dir.path().join("bad.png");
    let junk = dir.path().join("junk.rad");
    std::fs::write(&junk, b"junk").unwrap();
    for (extra, needle) in [
        (
            vec!["--integrator", "path", "--patch-size", "0.5"],
            "need --integrator radiosity",
        ),
        (
            vec![
                "--integrator",
                "radiosity",
                "--radiosity-load",
                junk.to_str().unwrap(),
            ],
            "not a vkwave radiosity solution",
        ),
        (
            vec![
                "--integrator",
                "radiosity",
                "--radiosity-load",
                sol.to_str().unwrap(),
                "--patch-size",
                "0.5",
            ],
            "leave --patch-size out",
        ),
        (
            vec!["--integrator", "radiosity", "--radiosity-epsilon", "2"],
            "--radiosity-epsilon",
        ),
        (
            vec!["--integrator", "radiosity", "--radiosity-rays", "5"],
            "--radiosity-rays",
        ),
    ] {
        let mut args = vec![
            "render",
            "cornell",
            "--width",
            "16",
            "-o",
            bad.to_str().unwrap(),
        ];
        args.extend(extra);
        assert_fails_cleanly(&args, &bad, needle);
    }
}
