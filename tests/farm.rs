//! Render farms without a cluster (src/farm.rs, `render --tile`, `vkwave
//! merge`, deploy/): tiles rendered as separate processes in any order, one
//! of them killed and run again, merge bit for bit into the whole-image
//! render, for both architectures; bad tile sets are refused with what is
//! wrong; seed passes average with their spp as weights; the Kubernetes and
//! Slurm files parse and ask for what vkwave needs.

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

fn yaml(path: &str) -> yaml_rust2::Yaml {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
    let mut docs =
        yaml_rust2::YamlLoader::load_from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert_eq!(docs.len(), 1, "{path}");
    docs.remove(0)
}

/// The Kubernetes manifests are Jobs of the batch/v1 API; the render Job is
/// Indexed, its completions are the tile count its args split into, each
/// pod's tile comes from JOB_COMPLETION_INDEX and goes to the shared
/// volume the merge Job reads. The Slurm script is an array of as many
/// tasks keyed on SLURM_ARRAY_TASK_ID, and submit.sh makes the merge wait
/// for it.
#[test]
fn cluster_files_ask_for_what_vkwave_needs() {
    let job = yaml("deploy/kubernetes/render-job.yaml");
    assert_eq!(job["apiVersion"].as_str(), Some("batch/v1"));
    assert_eq!(job["kind"].as_str(), Some("Job"));
    let spec = &job["spec"];
    assert_eq!(spec["completionMode"].as_str(), Some("Indexed"));
    let n = spec["completions"].as_i64().unwrap();
    let pod = &spec["template"]["spec"];
    assert_eq!(pod["restartPolicy"].as_str(), Some("Never"));
    let c = &pod["containers"][0];
    let args: Vec<&str> = c["args"]
        .as_vec()
        .unwrap()
        .iter()
        .map(|a| a.as_str().unwrap())
        .collect();
    assert_eq!(args[0], "render");
    let tile = args[args.iter().position(|a| *a == "--tile").unwrap() + 1];
    assert_eq!(tile, format!("$(JOB_COMPLETION_INDEX)/{n}"));
    let out = args[args.iter().position(|a| *a == "-o").unwrap() + 1];
    assert!(
        out.ends_with(".exr") && out.contains("$(JOB_COMPLETION_INDEX)"),
        "{out}"
    );
    let mount = c["volumeMounts"][0]["mountPath"].as_str().unwrap();
    assert!(out.starts_with(mount), "{out} outside {mount}");
    let claim = pod["volumes"][0]["persistentVolumeClaim"]["claimName"]
        .as_str()
        .unwrap();
    let merge = yaml("deploy/kubernetes/merge-job.yaml");
    assert_eq!(merge["kind"].as_str(), Some("Job"));
    let mpod = &merge["spec"]["template"]["spec"];
    assert_eq!(
        mpod["volumes"][0]["persistentVolumeClaim"]["claimName"].as_str(),
        Some(claim)
    );
    let margs = mpod["containers"][0]["args"][0].as_str().unwrap();
    assert!(
        margs.contains("vkwave merge") && margs.contains(&format!("{mount}/tile-*.exr")),
        "{margs}"
    );
    let pvc = yaml("deploy/kubernetes/output-pvc.yaml");
    assert_eq!(pvc["metadata"]["name"].as_str(), Some(claim));
    assert_eq!(
        pvc["spec"]["accessModes"][0].as_str(),
        Some("ReadWriteMany")
    );

    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sbatch = std::fs::read_to_string(root.join("deploy/slurm/render.sbatch")).unwrap();
    let array = sbatch
        .lines()
        .find_map(|l| l.strip_prefix("#SBATCH --array="))
        .unwrap();
    let (lo, hi) = array.split_once('-').unwrap();
    assert_eq!(lo, "0");
    assert_eq!(
        hi.parse::<i64>().unwrap() + 1,
        n,
        "the Slurm array and the Kubernetes Job split alike"
    );
    assert!(sbatch.contains("--tile \"${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}\""));
    let submit = std::fs::read_to_string(root.join("deploy/slurm/submit.sh")).unwrap();
    assert!(submit.contains("--dependency=\"afterok:${array}\" merge.sbatch"));
    let docker = std::fs::read_to_string(root.join("deploy/container/Dockerfile")).unwrap();
    assert!(docker.contains("mesa-vulkan-drivers") && docker.contains("ENTRYPOINT [\"vkwave\"]"));
}

/// The same procedure as the cluster's, with local processes: run_local.sh
/// splits, renders the units in parallel and merges.
#[test]
fn the_local_farm_script_renders_and_merges() {
    let dir = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy/local/run_local.sh");
    let o = Command::new("sh")
        .arg(&script)
        .args([s(dir.path()), "3", "cornell", "--width", "24", "--spp", "1"])
        .env("VKWAVE", env!("CARGO_BIN_EXE_vkwave"))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let merged = read_exr(&dir.path().join("frame.exr")).unwrap();
    assert_eq!(
        (merged.meta.width, merged.meta.height, merged.meta.rows),
        (24, 24, 24)
    );
    assert!(dir.path().join("frame.png").exists());
}
