//! Render farms without a cluster (src/farm.rs, `render --tile`, `vkwave
//! merge`, deploy/): tiles rendered as separate processes in any order, one
//! of them killed and run again, merge bit for bit into the whole-image
//! render, for both architectures; bad tile sets are refused with what is
//! wrong; seed passes average with their spp as weights; the Kubernetes
//! manifests match the API's types and their pods' scripts, run here,
//! merge bit for bit (tests/slurm.rs runs the Slurm path on a real
//! scheduler); `vkwave stage` copies a scene with the files it reads.

mod common;

use common::{vkwave, vkwave_ok, Cli};
use std::path::{Path, PathBuf};
use std::process::Command;
use vkwave::farm::{read_exr, ExrPart};

fn fails(args: &[&str], needle: &str) {
    let o = vkwave(args);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "must fail: {args:?}");
    assert!(e.contains(needle), "{args:?}: '{needle}' not in: {e}");
    assert!(!e.contains("panicked"), "{e}");
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The spheres scene (mirrors, glass, two point lights): Whitted's ray tree
/// and several shadow rays per hit make the wavefront add to a pixel from
/// many invocations at once, the case where float atomics would make the
/// bits depend on scheduling.
const SCENE: [&str; 6] = ["spheres", "--width", "64", "--height", "37", "--validate"];

fn render(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut args = vec!["render"];
    args.extend(SCENE);
    args.extend(extra);
    args.extend(["-o", s(&out)]);
    vkwave_ok(&args);
    out
}

#[test]
fn tiles_in_any_order_merge_into_the_whole_render_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for arch in ["megakernel", "wavefront"] {
        let common = ["--arch", arch, "--spp", "3", "--seed", "11"];
        let whole = render(d, &format!("whole-{arch}.exr"), &common);
        let n = 5;
        let tile = |i: u32| d.join(format!("tile-{arch}-{i}.exr"));
        // One unit is killed while it runs (as a preempted pod would be);
        // the scheduler runs it again.
        let mut args: Vec<String> = ["render"]
            .iter()
            .chain(&SCENE)
            .chain(&common)
            .map(|a| a.to_string())
            .collect();
        args.extend([
            "--tile".into(),
            format!("2/{n}"),
            "-o".into(),
            s(&tile(2)).into(),
        ]);
        let mut child = Command::new(env!("CARGO_BIN_EXE_vkwave"))
            .args(&args)
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(150));
        let _ = child.kill();
        let _ = child.wait();
        for i in [3u32, 0, 2, 4, 1] {
            let t = format!("{i}/{n}");
            let mut extra = common.to_vec();
            extra.extend(["--tile", &t]);
            render(d, &format!("tile-{arch}-{i}.exr"), &extra);
        }
        let merged = d.join(format!("merged-{arch}.exr"));
        let tiles: Vec<PathBuf> = (0..n).rev().map(tile).collect();
        let mut args = vec!["merge", s(&merged)];
        args.extend(tiles.iter().map(|p| s(p)));
        vkwave_ok(&args);
        let (a, b) = (read_exr(&whole).unwrap(), read_exr(&merged).unwrap());
        assert_eq!(a.meta, b.meta, "{arch}");
        let bits =
            |p: &ExrPart| -> Vec<u32> { p.pixels.iter().flatten().map(|x| x.to_bits()).collect() };
        assert_eq!(
            bits(&a),
            bits(&b),
            "{arch}: the merged tiles differ from the whole render"
        );
        assert!(a.pixels.iter().any(|p| p[0] > 0.0));
        // A tile is its rows of the whole render, placed.
        let t = read_exr(&tile(4)).unwrap();
        assert_eq!((t.meta.first_row, t.meta.rows), (29, 8));
        assert_eq!(t.pixels[..], a.pixels[29 * 64..]);
        // Bad sets: one missing, one twice, another seed, another split,
        // another size, a file that is not vkwave's.
        let out = d.join("bad.exr");
        let mut missing = vec!["merge", s(&out)];
        missing.extend(tiles[..4].iter().map(|p| s(p)));
        fails(&missing, "tile(s) 0/5 missing");
        let mut twice = missing.clone();
        twice.push(s(&tiles[0]));
        twice.push(s(&tiles[4]));
        fails(&twice, "given twice");
        // A fifth tile that does not belong: another seed, split or spp.
        for (name, seed, tile, spp, needle) in [
            ("seed.exr", "12", "0/5", "3", "seed"),
            ("split.exr", "11", "0/4", "3", "different splits"),
            ("spp.exr", "11", "0/5", "2", "spp"),
        ] {
            let odd = render(
                d,
                name,
                &["--arch", arch, "--spp", spp, "--seed", seed, "--tile", tile],
            );
            let mut args = missing.clone();
            args.push(s(&odd));
            fails(&args, needle);
        }
        assert!(!out.exists());
    }
    let png = d.join("plain.png");
    Cli::render("cornell", &png)
        .opt("--width", 8)
        .opt("--spp", 1)
        .ok();
    fails(
        &["merge", s(&d.join("m.exr")), s(&png)],
        "not a readable EXR",
    );
    fails(
        &["merge", s(&d.join("m.exr")), s(&d.join("nothere.exr"))],
        "nothere.exr",
    );
    fails(
        &[
            "render",
            "cornell",
            "--tile",
            "5/5",
            "-o",
            s(&d.join("t.exr")),
        ],
        "--tile 5/5",
    );
    fails(
        &[
            "render",
            "cornell",
            "--tile",
            "0/2",
            "-o",
            s(&d.join("t.png")),
        ],
        "use -o NAME.exr",
    );
    fails(
        &[
            "render",
            "cornell",
            "--tile",
            "0/2",
            "--denoise",
            "-o",
            s(&d.join("t.exr")),
        ],
        "does not combine with tiles",
    );
}

/// The index from the environment, as a Kubernetes Indexed Job or a Slurm
/// array gives it.
#[test]
fn the_tile_index_comes_from_the_environment() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.exr");
    let o = Command::new(env!("CARGO_BIN_EXE_vkwave"))
        .args([
            "render",
            "cornell",
            "--width",
            "16",
            "--spp",
            "1",
            "--tiles",
            "4",
            "--tile-index-env",
            "JOB_COMPLETION_INDEX",
            "-o",
            s(&out),
        ])
        .env("JOB_COMPLETION_INDEX", "3")
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    // The summary counts the tile's pixels' samples, not the black rest.
    assert!(e.contains("16x16, 1 spp"), "{e}");
    let t = read_exr(&out).unwrap();
    assert_eq!((t.meta.tile.index, t.meta.tile.count), (3, 4));
    assert_eq!((t.meta.first_row, t.meta.rows), (12, 4));
    fails(
        &[
            "render",
            "cornell",
            "--tiles",
            "4",
            "--tile-index-env",
            "VKWAVE_NOT_SET_ANYWHERE",
            "-o",
            s(&out),
        ],
        "not set",
    );
}

/// Seed passes: `merge --average` weights each by its spp (exactly, per
/// pixel), records the summed spp and the seeds, and refuses a repeated
/// seed or a tile; the average of two passes is, in expectation, one render
/// of their summed spp (the means of the images agree within noise).
#[test]
fn seed_passes_average_by_their_spp() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let opts = |seed: &'static str, spp: &'static str| {
        vec!["--integrator", "path", "--spp", spp, "--seed", seed]
    };
    let a = render(d, "a.exr", &opts("1", "2"));
    let b = render(d, "b.exr", &opts("2", "6"));
    let avg = d.join("avg.exr");
    vkwave_ok(&["merge", "--average", s(&avg), s(&a), s(&b)]);
    let (pa, pb, m) = (
        read_exr(&a).unwrap(),
        read_exr(&b).unwrap(),
        read_exr(&avg).unwrap(),
    );
    assert_eq!(m.meta.spp_min, 8);
    assert_eq!(m.meta.seeds, vec![1, 2]);
    for i in 0..m.pixels.len() {
        for c in 0..3 {
            let want = ((pa.pixels[i][c] as f64 * 2.0 + pb.pixels[i][c] as f64 * 6.0) / 8.0) as f32;
            assert_eq!(m.pixels[i][c], want);
        }
    }
    let long = read_exr(&render(d, "long.exr", &opts("3", "64"))).unwrap();
    let mean = |p: &ExrPart| {
        p.pixels
            .iter()
            .map(|x| (x[0] + x[1] + x[2]) as f64)
            .sum::<f64>()
            / p.pixels.len() as f64
    };
    let (got, want) = (mean(&m), mean(&long));
    assert!(
        (got / want - 1.0).abs() < 0.05,
        "average mean {got}, 64-spp mean {want}"
    );
    fails(
        &["merge", "--average", s(&d.join("x.exr")), s(&a), s(&a)],
        "repeats seed 1",
    );
    let t = render(
        d,
        "t.exr",
        &[
            "--integrator",
            "path",
            "--spp",
            "2",
            "--seed",
            "5",
            "--tile",
            "0/2",
        ],
    );
    fails(
        &["merge", "--average", s(&d.join("x.exr")), s(&a), s(&t)],
        "takes whole images",
    );
    let other = render(
        d,
        "o.exr",
        &["--integrator", "whitted", "--spp", "2", "--seed", "9"],
    );
    fails(
        &["merge", "--average", s(&d.join("x.exr")), s(&a), s(&other)],
        "scene or render options",
    );
}

/// A YAML document as JSON (what the Kubernetes API takes).
fn json_of(y: &yaml_rust2::Yaml) -> serde_json::Value {
    use serde_json::Value;
    use yaml_rust2::Yaml;
    match y {
        Yaml::Real(r) => serde_json::json!(r.parse::<f64>().unwrap()),
        Yaml::Integer(i) => Value::from(*i),
        Yaml::String(s) => Value::from(s.clone()),
        Yaml::Boolean(b) => Value::from(*b),
        Yaml::Array(a) => Value::Array(a.iter().map(json_of).collect()),
        Yaml::Hash(h) => Value::Object(
            h.iter()
                .map(|(k, v)| (k.as_str().expect("string keys").to_string(), json_of(v)))
                .collect(),
        ),
        Yaml::Null => Value::Null,
        other => panic!("not JSON: {other:?}"),
    }
}

fn yaml_docs(text: &str, what: &str) -> Vec<serde_json::Value> {
    yaml_rust2::YamlLoader::load_from_str(text)
        .unwrap_or_else(|e| panic!("{what}: {e}"))
        .iter()
        .map(json_of)
        .collect()
}

fn manifest(path: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
    let mut docs = yaml_docs(&text, path);
    assert_eq!(docs.len(), 1, "{path}");
    docs.remove(0)
}

/// Where `a` (what the manifest says) and `b` (what the API's types kept
/// of it) first differ: a field the API does not have vanishes in the
/// round trip.
fn first_difference(a: &serde_json::Value, b: &serde_json::Value, at: &str) -> Option<String> {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => x.iter().find_map(|(k, v)| match y.get(k) {
            None => Some(format!("{at}.{k}: no such field in the API")),
            Some(w) => first_difference(v, w, &format!("{at}.{k}")),
        }),
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (v, w))| first_difference(v, w, &format!("{at}[{i}]"))),
        _ if a == b => None,
        _ => Some(format!("{at}: {a} became {b}")),
    }
}

/// Checks one manifest against the Kubernetes API's types (k8s-openapi,
/// API 1.33): it must deserialise as its kind (a wrong type or apiVersion
/// fails) and serialise back to itself (a misspelt or unknown field does
/// not survive).
fn check_api(doc: &serde_json::Value) -> Result<(), String> {
    fn round<T: serde::de::DeserializeOwned + serde::Serialize>(
        doc: &serde_json::Value,
    ) -> Result<serde_json::Value, String> {
        let typed: T = serde_json::from_value(doc.clone()).map_err(|e| e.to_string())?;
        serde_json::to_value(&typed).map_err(|e| e.to_string())
    }
    use k8s_openapi::api::{batch::v1::Job, core::v1::PersistentVolumeClaim, core::v1::Pod};
    let back = match doc["kind"].as_str() {
        Some("Job") => round::<Job>(doc)?,
        Some("PersistentVolumeClaim") => round::<PersistentVolumeClaim>(doc)?,
        Some("Pod") => round::<Pod>(doc)?,
        other => return Err(format!("unexpected kind {other:?}")),
    };
    match first_difference(doc, &back, "") {
        Some(d) => Err(d),
        None => Ok(()),
    }
}

/// run.sh's manifests for SCENE TILES OPTIONS (VKWAVE_K8S_PRINT=1).
fn k8s_print(args: &[&str]) -> Vec<serde_json::Value> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy/kubernetes/run.sh");
    let o = Command::new("bash")
        .arg(&script)
        .args(args)
        .env("VKWAVE_K8S_PRINT", "1")
        .env("VKWAVE", env!("CARGO_BIN_EXE_vkwave"))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "run.sh: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    yaml_docs(&String::from_utf8_lossy(&o.stdout), "run.sh's output")
}

/// The Kubernetes manifests, committed and made by run.sh, against the
/// API's own types: every field known, every value of its type. The
/// committed Jobs are run.sh's for the Cornell box in 16 tiles. A
/// misspelt field, a field of the wrong type and an unknown container
/// field fail, naming where.
#[test]
fn kubernetes_manifests_match_the_api_schema() {
    let files = [
        "deploy/kubernetes/output-pvc.yaml",
        "deploy/kubernetes/render-job.yaml",
        "deploy/kubernetes/merge-job.yaml",
    ];
    let committed: Vec<_> = files.iter().map(|f| manifest(f)).collect();
    for (f, doc) in files.iter().zip(&committed) {
        check_api(doc).unwrap_or_else(|e| panic!("{f}: {e}"));
    }
    let made = k8s_print(&[
        "cornell",
        "16",
        "--integrator",
        "path",
        "--width",
        "3840",
        "--height",
        "2160",
        "--spp",
        "1024",
        "--seed",
        "1",
    ]);
    assert_eq!(
        made, committed,
        "the committed manifests are run.sh's for these parameters"
    );
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/animated.gltf");
    let staged = k8s_print(&[
        scene,
        "3",
        "--spp",
        "16",
        "--frames",
        "2..5",
        "--background",
        "0.1,0.2,0.3",
    ]);
    let kinds: Vec<_> = staged.iter().map(|d| d["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["PersistentVolumeClaim", "Pod", "Job", "Job"]);
    for doc in &staged {
        check_api(doc).unwrap_or_else(|e| panic!("run.sh's {}: {e}", doc["kind"]));
    }
    let job = &staged[2]["spec"];
    assert_eq!(job["completions"], 12, "4 frames x 3 tiles");
    let args = &job["template"]["spec"]["containers"][0]["args"];
    assert_eq!(args[2], "/out/scene/animated.gltf", "the staged scene");
    // Kubernetes expands $(NAME) in args: the pods' scripts must have none.
    for doc in &staged[2..] {
        let text = doc["spec"]["template"]["spec"]["containers"][0]["args"].to_string();
        assert!(!text.contains("$("), "{text}");
    }
    for (field, value, needle) in [
        (
            "/spec/completionz",
            serde_json::json!(16),
            ".spec.completionz: no such field",
        ),
        ("/spec/completions", serde_json::json!("16"), "invalid type"),
        (
            "/spec/template/spec/containers/0/imagePullPolicyy",
            serde_json::json!("Never"),
            "imagePullPolicyy: no such field",
        ),
    ] {
        let mut bad = committed[1].clone();
        let (parent, key) = field.rsplit_once('/').unwrap();
        bad.pointer_mut(parent).unwrap()[key] = value;
        let e = check_api(&bad).expect_err(field);
        assert!(e.contains(needle), "{field}: {e}");
    }
}

/// The pods' own scripts, run here as Kubernetes would run them (each
/// index with JOB_COMPLETION_INDEX and the container's environment, the
/// volume a folder): the merged frames equal whole renders bit for bit,
/// for one frame and for an animation's frames.
#[test]
fn kubernetes_pods_render_and_merge_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let bin = d.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_vkwave"), bin.join("vkwave")).unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/animated.gltf");
    let opts = [
        "--width",
        "40",
        "--height",
        "24",
        "--spp",
        "2",
        "--validate",
    ];
    for (case, frames) in [("still", None), ("frames", Some((1, 2)))] {
        let vol = d.join(case);
        let mut args = vec![scene, "2"];
        args.extend(opts);
        let range = frames.map(|(a, b): (u32, u32)| format!("{a}..{b}"));
        if let Some(r) = &range {
            args.extend(["--frames", r.as_str()]);
        }
        let docs = k8s_print(&args);
        // Stage as run.sh's pod copy would: the scene under /out/scene.
        vkwave_ok(&["stage", scene, s(&vol.join("scene"))]);
        let run_pod = |job: &serde_json::Value, index: Option<u32>| {
            let c = &job["spec"]["template"]["spec"]["containers"][0];
            let argv: Vec<String> = c["args"]
                .as_array()
                .unwrap()
                .iter()
                .map(|a| a.as_str().unwrap().replace("/out", s(&vol)))
                .collect();
            assert_eq!(c["command"], serde_json::json!(["sh", "-c"]));
            let mut cmd = Command::new("sh");
            cmd.arg("-c").args(&argv).env("PATH", &path);
            for e in c["env"].as_array().unwrap() {
                cmd.env(e["name"].as_str().unwrap(), e["value"].as_str().unwrap());
            }
            if let Some(k) = index {
                cmd.env("JOB_COMPLETION_INDEX", k.to_string());
            }
            let o = cmd.output().unwrap();
            assert!(
                o.status.success(),
                "{case} pod {index:?}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        };
        let render = docs
            .iter()
            .find(|j| j["metadata"]["name"] == "vkwave-render")
            .unwrap();
        let n = render["spec"]["completions"].as_u64().unwrap() as u32;
        for k in (0..n).rev() {
            run_pod(render, Some(k));
        }
        run_pod(
            docs.iter()
                .find(|j| j["metadata"]["name"] == "vkwave-merge")
                .unwrap(),
            None,
        );
        let wanted: Vec<(Option<u32>, PathBuf)> = match frames {
            None => vec![(None, vol.join("frame.exr"))],
            Some((a, b)) => (a..=b)
                .map(|f| (Some(f), vol.join(format!("frame-{f:04}.exr"))))
                .collect(),
        };
        assert_eq!(n as usize, 2 * wanted.len());
        for (frame, merged) in wanted {
            let whole = d.join(format!("{case}-{frame:?}.exr"));
            let f = frame.map(|f| f.to_string());
            let mut a = vec!["render", scene];
            a.extend(opts);
            if let Some(f) = &f {
                a.extend(["--frame", f.as_str()]);
            }
            a.extend(["-o", s(&whole)]);
            vkwave_ok(&a);
            let (x, y) = (read_exr(&whole).unwrap(), read_exr(&merged).unwrap());
            assert_eq!(x.meta, y.meta, "{case} {frame:?}");
            assert!(
                x.pixels == y.pixels,
                "{case} {frame:?}: the merged tiles differ"
            );
            assert!(vol.join(merged.with_extension("png")).exists());
        }
    }
    // The Dockerfile the image comes from runs vkwave on lavapipe.
    let docker = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy/container/Dockerfile"),
    )
    .unwrap();
    assert!(docker.contains("mesa-vulkan-drivers") && docker.contains("ENTRYPOINT [\"vkwave\"]"));
}

/// The same procedure as the cluster's, with local processes and the
/// same parameters: run_local.sh splits, renders the units in parallel and
/// merges, one frame or each frame of --frames; it refuses an option the
/// tasks set themselves.
#[test]
fn the_local_farm_script_renders_and_merges() {
    let dir = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy/local/run_local.sh");
    let run = |out: &Path, args: &[&str]| {
        Command::new("bash")
            .arg(&script)
            .args(args)
            .env("VKWAVE", env!("CARGO_BIN_EXE_vkwave"))
            .env("VKWAVE_OUT", out)
            .output()
            .unwrap()
    };
    let ok = |o: std::process::Output| {
        assert!(
            o.status.success(),
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let still = dir.path().join("still");
    ok(run(
        &still,
        &["cornell", "3", "--width", "24", "--spp", "1"],
    ));
    let merged = read_exr(&still.join("frame.exr")).unwrap();
    assert_eq!(
        (merged.meta.width, merged.meta.height, merged.meta.rows),
        (24, 24, 24)
    );
    assert!(still.join("frame.png").exists());
    let anim = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/animated.gltf");
    let frames = dir.path().join("frames");
    ok(run(
        &frames,
        &[anim, "2", "--width", "16", "--spp", "1", "--frames", "4..5"],
    ));
    for f in ["frame-0004.exr", "frame-0005.exr", "frame-0005.png"] {
        assert!(frames.join(f).exists(), "{f}");
    }
    let o = run(&frames, &["cornell", "2", "-o", "x.exr"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("leave out '-o'"));
}

/// `vkwave stage`: a TOML scene including a glTF file in another folder,
/// whose buffer and image (in a subfolder, its name percent-encoded) are
/// external files, is copied with all four in their relative layout; the
/// staged scene loads as the original does, `--list` names the four files,
/// a built-in scene is printed as it is, and a missing image is an error
/// naming it that copies nothing.
#[test]
fn stage_copies_a_scene_and_every_file_it_reads() {
    use common::gltf_builder::{png_bytes, quad_doc, write, Parts};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let models = d.join("models");
    std::fs::create_dir_all(models.join("tex dir")).unwrap();
    std::fs::write(
        models.join("tex dir/checker.png"),
        png_bytes(2, 1, &[255, 0, 0, 255, 0, 255, 0, 255]),
    )
    .unwrap();
    let mut p = Parts::new();
    let mut g = quad_doc(
        &mut p,
        serde_json::json!({
            "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
            "textures": [{"source": 0}],
            "images": [{"uri": "tex%20dir/checker.png"}]
        }),
    );
    g["meshes"][0]["primitives"][0]["material"] = serde_json::json!(0);
    write(&models, "m.gltf", &g, &p.bin);
    std::fs::create_dir_all(d.join("scenes")).unwrap();
    let toml = d.join("scenes/s.toml");
    std::fs::write(
        &toml,
        "[camera]\nposition = [0.0, 0.0, 3.0]\nlook_at = [0.0, 0.0, 0.0]\n\n[[objects]]\ntype = \"gltf\"\npath = \"../models/m.gltf\"\n",
    )
    .unwrap();
    let out = d.join("staged");
    let o = vkwave_ok(&["stage", s(&toml), s(&out)]);
    let staged = PathBuf::from(String::from_utf8_lossy(&o.stdout).trim());
    assert_eq!(staged, out.join("scenes/s.toml"));
    for f in [
        "models/m.gltf",
        "models/data.bin",
        "models/tex dir/checker.png",
    ] {
        assert!(out.join(f).is_file(), "{f} staged");
    }
    let (a, b) = (
        vkwave::scene::Scene::load(s(&toml)).unwrap(),
        vkwave::scene::Scene::load(s(&staged)).unwrap(),
    );
    assert_eq!((a.triangles, a.images), (b.triangles, b.images));
    let o = vkwave_ok(&["stage", "--list", s(&toml), s(&out)]);
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 4);
    let o = vkwave_ok(&["stage", "cornell", s(&d.join("none"))]);
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "cornell");
    assert!(!d.join("none").exists());
    std::fs::remove_file(models.join("tex dir/checker.png")).unwrap();
    fails(&["stage", s(&toml), s(&d.join("again"))], "checker.png");
    assert!(!d.join("again").exists());
}
