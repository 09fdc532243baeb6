//! The Slurm path on a real scheduler: deploy/slurm/cluster.sh starts a
//! one-node Slurm cluster here (installing slurm-wlm and munge when
//! missing: as root, or with password-less sudo), deploy/slurm/submit.sh
//! queues a frame in 4 tiles, with one task's render killed mid-run (the
//! task retries it), and a 3-frame glTF animation in 2 tiles each (the
//! scene staged into the output folder); the merged frames must equal
//! whole renders bit for bit. The cluster is stopped however the test ends.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};
use vkwave::farm::{read_exr, ExrPart};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The one-node cluster in a folder; stopped on drop.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        let o = Command::new("bash")
            .arg(root().join("deploy/slurm/cluster.sh"))
            .arg("start")
            .arg(dir)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "deploy/slurm/cluster.sh start failed (it needs root or password-less sudo, and apt-get for slurm-wlm and munge):\n{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        Cluster {
            dir: dir.to_path_buf(),
            conf: dir.join("slurm.conf"),
        }
    }

    /// A command with this cluster's SLURM_CONF.
    fn cmd(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// Waits until the queue is empty (at most `limit`).
    fn drain(&self, limit: Duration) {
        let start = Instant::now();
        loop {
            let o = self.cmd("squeue").args(["-h"]).output().unwrap();
            let queue = String::from_utf8_lossy(&o.stdout).into_owned();
            if o.status.success() && queue.trim().is_empty() {
                return;
            }
            assert!(
                start.elapsed() < limit,
                "the queue did not drain in {limit:?}:\n{queue}"
            );
            std::thread::sleep(Duration::from_millis(250));
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(root().join("deploy/slurm/cluster.sh"))
            .arg("stop")
            .arg(&self.dir)
            .status();
    }
}

/// submit.sh SCENE TILES OPTIONS with the test's binary, into `out`;
/// returns the job ids it printed (the array first, then the merges).
fn submit(cluster: &Cluster, out: &Path, scene: &str, tiles: u32, opts: &[&str]) -> Vec<String> {
    let o = cluster
        .cmd("bash")
        .arg(root().join("deploy/slurm/submit.sh"))
        .arg(scene)
        .arg(tiles.to_string())
        .args(opts)
        .env("VKWAVE", env!("CARGO_BIN_EXE_vkwave"))
        .env("VKWAVE_OUT", out)
        // Two single-CPU tasks at a time on this node.
        .env("VKWAVE_SBATCH", "--cpus-per-task=1 --mem=1G")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "submit.sh: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(String::from)
        .collect()
}

fn whole(dir: &Path, name: &str, scene: &str, opts: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut args = vec!["render", scene];
    args.extend(opts);
    args.extend(["-o", out.to_str().unwrap()]);
    common::vkwave_ok(&args);
    out
}

fn same_bits(a: &Path, b: &Path) {
    let (x, y) = (read_exr(a).unwrap(), read_exr(b).unwrap());
    assert_eq!(x.meta, y.meta, "{} vs {}", a.display(), b.display());
    let bits =
        |p: &ExrPart| -> Vec<u32> { p.pixels.iter().flatten().map(|v| v.to_bits()).collect() };
    assert!(
        bits(&x) == bits(&y),
        "{} differs from {}",
        a.display(),
        b.display()
    );
    assert!(
        x.pixels.iter().any(|p| p[0] > 0.0),
        "{} is black",
        a.display()
    );
}

/// Kills, once, the first vkwave render of tile `tile` whose output is
/// under `out`, after it has run `after`; returns whether it found one
/// within `limit`.
fn kill_once(tile: &str, out: &str, after: Duration, limit: Duration) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        for entry in std::fs::read_dir("/proc").unwrap().flatten() {
            let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else {
                continue;
            };
            let args: Vec<String> = cmdline
                .split(|&b| b == 0)
                .map(|a| String::from_utf8_lossy(a).into_owned())
                .collect();
            let is_render =
                args.iter().any(|a| a.ends_with("vkwave")) && args.iter().any(|a| a == "render");
            let ours = args.iter().any(|a| a == tile) && args.iter().any(|a| a.starts_with(out));
            if is_render && ours {
                std::thread::sleep(after);
                let pid = entry.file_name().to_string_lossy().into_owned();
                let _ = Command::new("kill").args(["-9", &pid]).status();
                return true;
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

#[test]
fn slurm_merges_tiles_and_frames_bit_for_bit_with_a_killed_task_retried() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cluster = Cluster::start(&d.join("cluster"));

    // One frame in 4 tiles; tile 1's first render is killed mid-run.
    let opts = [
        "--integrator",
        "path",
        "--width",
        "96",
        "--height",
        "72",
        "--spp",
        "64",
        "--seed",
        "3",
        "--validate",
    ];
    let out = d.join("frame");
    let killer = {
        let out = out.to_str().unwrap().to_string();
        std::thread::spawn(move || {
            kill_once(
                "1/4",
                &out,
                Duration::from_millis(400),
                Duration::from_secs(300),
            )
        })
    };
    let jobs = submit(&cluster, &out, "cornell", 4, &opts);
    assert_eq!(jobs.len(), 2, "an array and one merge: {jobs:?}");
    assert!(
        killer.join().unwrap(),
        "tile 1's render was never seen running"
    );
    cluster.drain(Duration::from_secs(600));
    let log = std::fs::read_to_string(out.join(format!("logs/render-{}_1.log", jobs[0]))).unwrap();
    assert!(
        log.contains("attempt 1 of 3 failed"),
        "tile 1's log:\n{log}"
    );
    let reference = whole(d, "whole.exr", "cornell", &opts);
    same_bits(&out.join("frame.exr"), &reference);
    assert!(out.join("frame.png").exists());

    // Three frames of an animation in 2 tiles each: 6 tasks, 3 merges,
    // each waiting for its own frame's tiles; the file staged first.
    let anim = root().join("tests/scenes/animated.gltf");
    let anim = anim.to_str().unwrap();
    let opts = [
        "--width",
        "48",
        "--height",
        "32",
        "--spp",
        "4",
        "--validate",
    ];
    let out = d.join("frames");
    let mut with_frames = opts.to_vec();
    with_frames.extend(["--frames", "1..3"]);
    let jobs = submit(&cluster, &out, anim, 2, &with_frames);
    assert_eq!(jobs.len(), 4, "an array and three merges: {jobs:?}");
    cluster.drain(Duration::from_secs(600));
    assert!(
        out.join("scene/animated.gltf").exists(),
        "the scene was staged"
    );
    let mut frames = Vec::new();
    for f in 1..=3 {
        let mut one = opts.to_vec();
        let n = f.to_string();
        one.extend(["--frame", &n]);
        let reference = whole(d, &format!("whole-{f}.exr"), anim, &one);
        same_bits(&out.join(format!("frame-{f:04}.exr")), &reference);
        frames.push(read_exr(&reference).unwrap().pixels);
    }
    assert!(frames[0] != frames[2], "the animation moves");
}
