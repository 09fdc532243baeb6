//! `vkwave serve`: the progressive sums (library), the HTTP server and its
//! event stream against 127.0.0.1 on an ephemeral port, and the page in a
//! real browser (headless Chromium through ChromeDriver).

mod common;

use base64::Engine as _;
use serde_json::Value;
use std::io::{BufRead, BufReader, Read};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long a cold start (pipelines compiled on an empty shader cache) may
/// take before the server is given up on.
const START: Duration = Duration::from_secs(600);

/// A running `vkwave serve`, stopped (SIGKILL) if the test fails.
struct Server {
    child: Option<Child>,
    base: String,
    stderr: Arc<Mutex<String>>,
}

impl Server {
    fn start(args: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_vkwave"))
            .arg("serve")
            .args(args)
            .args(["--port", "0"])
            .env_remove("VKWAVE_DEVICE")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("run vkwave serve");
        let stderr = Arc::new(Mutex::new(String::new()));
        {
            let mut pipe = child.stderr.take().unwrap();
            let sink = Arc::clone(&stderr);
            std::thread::spawn(move || {
                let mut buf = [0u8; 4096];
                while let Ok(n) = pipe.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    sink.lock()
                        .unwrap()
                        .push_str(&String::from_utf8_lossy(&buf[..n]));
                }
            });
        }
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut lines = BufReader::new(stdout).lines();
            for line in lines.by_ref().map_while(Result::ok) {
                if let Some(url) = line.strip_prefix("serving ") {
                    let _ = tx.send(url.trim_end_matches('/').to_string());
                    break;
                }
            }
            // Keep reading so the server never blocks on a full pipe.
            for _ in lines {}
        });
        let mut s = Server {
            child: Some(child),
            base: String::new(),
            stderr,
        };
        match rx.recv_timeout(START) {
            Ok(url) => s.base = url,
            Err(_) => panic!(
                "vkwave serve {args:?} printed no address in {START:?}: {}",
                s.stderr()
            ),
        }
        s
    }

    fn stderr(&self) -> String {
        self.stderr.lock().unwrap().clone()
    }

    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// Sends `signal` (INT or TERM) and waits for the exit.
    fn stop(&mut self, signal: &str) -> std::process::ExitStatus {
        let mut child = self.child.take().unwrap();
        let pid = child.id().to_string();
        let ok = Command::new("kill")
            .args([&format!("-{signal}"), &pid])
            .status()
            .unwrap();
        assert!(ok.success());
        let t0 = Instant::now();
        loop {
            if let Some(st) = child.try_wait().unwrap() {
                return st;
            }
            if t0.elapsed() > Duration::from_secs(30) {
                let _ = child.kill();
                panic!(
                    "vkwave serve did not stop within 30 s of SIG{signal}: {}",
                    self.stderr()
                );
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn agent() -> ureq::Agent {
    ureq::AgentBuilder::new()
        .timeout_read(Duration::from_secs(120))
        .build()
}

/// Status and JSON body of a request (4xx and 5xx included).
fn request(method: &str, url: &str, body: Option<&str>) -> (u16, String) {
    let req = agent().request(method, url);
    let res = match body {
        Some(b) => req.set("Content-Type", "application/json").send_string(b),
        None => req.call(),
    };
    match res {
        Ok(r) => (r.status(), r.into_string().unwrap_or_default()),
        Err(ureq::Error::Status(code, r)) => (code, r.into_string().unwrap_or_default()),
        Err(e) => panic!("{method} {url}: {e}"),
    }
}

fn json(s: &str) -> Value {
    serde_json::from_str(s).unwrap_or_else(|e| panic!("not JSON ({e}): {s}"))
}

/// The event stream of one page.
struct Events {
    reader: Box<dyn BufRead>,
}

impl Events {
    fn open(server: &Server) -> Events {
        let r = agent()
            .get(&server.url("/events"))
            .call()
            .expect("GET /events");
        assert_eq!(r.header("content-type"), Some("text/event-stream"));
        Events {
            reader: Box::new(BufReader::new(r.into_reader())),
        }
    }

    /// The next event: (name, data).
    fn next(&mut self) -> (String, String) {
        let (mut name, mut data) = (String::new(), String::new());
        loop {
            let mut line = String::new();
            let n = self
                .reader
                .read_line(&mut line)
                .expect("read the event stream");
            assert!(n > 0, "the event stream ended");
            let line = line.trim_end_matches(['\r', '\n']);
            if line.is_empty() {
                if !data.is_empty() {
                    return (name, data);
                }
                continue;
            }
            if let Some(v) = line.strip_prefix("event:") {
                name = v.trim().to_string();
            } else if let Some(v) = line.strip_prefix("data:") {
                data.push_str(v.strip_prefix(' ').unwrap_or(v));
            }
        }
    }

    /// The next frame event's JSON.
    fn frame(&mut self) -> Value {
        loop {
            let (name, data) = self.next();
            if name == "frame" {
                return json(&data);
            }
        }
    }

    /// Frames until `pred` holds (within `limit`).
    fn frame_where(&mut self, limit: Duration, mut pred: impl FnMut(&Value) -> bool) -> Value {
        let t0 = Instant::now();
        loop {
            let f = self.frame();
            if pred(&f) {
                return f;
            }
            assert!(
                t0.elapsed() < limit,
                "no frame as wanted in {limit:?}; last {}",
                strip(&f)
            );
        }
    }
}

/// A frame's stats without its image (for messages).
fn strip(f: &Value) -> Value {
    let mut f = f.clone();
    f["image"] = "...".into();
    f
}

/// A frame's picture.
fn picture(f: &Value) -> image::RgbImage {
    let url = f["image"].as_str().expect("a frame has an image");
    let b64 = url
        .strip_prefix("data:image/jpeg;base64,")
        .expect("a JPEG data URL");
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(b64)
        .unwrap();
    image::load_from_memory(&bytes).unwrap().to_rgb8()
}

/// Mean absolute difference of two pictures, 0..255.
fn difference(a: &image::RgbImage, b: &image::RgbImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let sum: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| x.abs_diff(*y) as u64)
        .sum();
    sum as f64 / a.as_raw().len() as f64
}

/// Mean RGB of the columns from `x0` to `x1` (fractions of the width) over
/// the middle third of the rows.
fn mean_rgb(img: &image::RgbImage, x0: f32, x1: f32) -> [f64; 3] {
    let (w, h) = img.dimensions();
    let mut s = [0.0f64; 3];
    let mut n = 0.0f64;
    for y in h / 3..2 * h / 3 {
        for x in (x0 * w as f32) as u32..(x1 * w as f32) as u32 {
            let p = img.get_pixel(x, y);
            for c in 0..3 {
                s[c] += p[c] as f64;
            }
            n += 1.0;
        }
    }
    s.map(|v| v / n.max(1.0))
}

/// The Cornell box: the left wall red, the right wall green.
fn assert_cornell(img: &image::RgbImage, what: &str) {
    let left = mean_rgb(img, 0.02, 0.12);
    let right = mean_rgb(img, 0.88, 0.98);
    assert!(
        left[0] > 1.5 * left[1].max(left[2]) && left[0] > 40.0,
        "{what}: the left wall is not red: {left:?}"
    );
    assert!(
        right[1] > 1.25 * right[0] && right[1] > 2.0 * right[2] && right[1] > 40.0,
        "{what}: the right wall is not green: {right:?}"
    );
}

#[test]
fn samples_rendered_in_several_calls_sum_to_one_render() {
    use vkwave::render::{Arch, Integrator, RenderOptions};
    let scene = vkwave::scene::Scene::load("cornell").unwrap();
    let base = RenderOptions {
        width: 24,
        height: 24,
        arch: Arch::Megakernel,
        integrator: Integrator::Whitted,
        ..RenderOptions::default()
    };
    let render = |first_sample: u32, spp: u32, rows: Option<(u32, u32)>| {
        common::render(
            &scene,
            &RenderOptions {
                spp,
                first_sample,
                tile_rows: rows,
                ..base.clone()
            },
        )
        .film
    };
    let whole = render(0, 4, None);
    // Two calls of two samples, the second in two bands of rows, as the
    // viewer renders them.
    let a = render(0, 2, None);
    let b_top = render(2, 2, Some((0, 10)));
    let b_bottom = render(2, 2, Some((10, 14)));
    let again = render(0, 2, None);
    let mut worst = 0f32;
    let mut repeated = 0f32;
    for i in 0..whole.pixels.len() {
        let b = if i < 24 * 10 {
            b_top.pixels[i]
        } else {
            b_bottom.pixels[i]
        };
        let (a, again, want) = (a.pixels[i], again.pixels[i], whole.pixels[i]);
        assert_eq!(a[3] + b[3], 4.0, "pixel {i}: samples");
        for c in 0..3 {
            let sum = (a[c] * 2.0 + b[c] * 2.0) / 4.0;
            worst = worst.max((sum - want[c]).abs() / want[c].max(0.05));
            repeated = repeated.max(((a[c] + again[c]) / 2.0 - want[c]).abs());
        }
    }
    assert!(
        worst < 1e-4,
        "the sum of the calls is off the render by {worst}"
    );
    // The sample number matters: two calls from sample 0 are not 4 spp.
    assert!(repeated > 1e-3, "first_sample has no effect ({repeated})");
}

#[test]
fn server_streams_frames_follows_the_camera_and_refuses_bad_requests() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().to_str().unwrap();
    let mut server = Server::start(&[
        "cornell",
        "--width",
        "96",
        "--height",
        "96",
        "--output-dir",
        dir,
    ]);
    // The page and its script.
    let (code, page) = request("GET", &server.url("/"), None);
    assert_eq!(code, 200);
    assert!(
        page.contains("<canvas") && page.contains("/app.js"),
        "{page}"
    );
    let (code, js) = request("GET", &server.url("/app.js"), None);
    assert!(code == 200 && js.contains("EventSource"), "{code}");
    let (code, state) = request("GET", &server.url("/api/state"), None);
    assert_eq!(code, 200);
    let state = json(&state);
    assert_eq!(state["settings"]["integrator"], "whitted");
    assert_eq!(state["scene"], "cornell");
    let home_eye = state["camera"]["eye"].clone();

    // Frames arrive, their spp grows, and they show the Cornell box.
    let mut events = Events::open(&server);
    let first = events.frame();
    let g0 = first["generation"].as_u64().unwrap();
    let mut spp = first["spp"].as_u64().unwrap();
    let f = events.frame_where(Duration::from_secs(120), |f| {
        let s = f["spp"].as_u64().unwrap();
        assert!(
            f["generation"] != g0 || s >= spp,
            "spp went down: {}",
            strip(f)
        );
        spp = spp.max(s);
        s >= 3
    });
    assert!(f["samples_per_s"].as_f64().unwrap() > 0.0, "{}", strip(&f));
    assert!(f["mrays_per_s"].as_f64().unwrap() > 0.0, "{}", strip(&f));
    let before = picture(&f);
    assert_eq!(before.dimensions(), (96, 96));
    assert_cornell(&before, "the first frames");

    // A camera move restarts the samples and changes the picture.
    let (code, body) = request(
        "POST",
        &server.url("/api/camera"),
        Some(r#"{"orbit":[0.7,0.2]}"#),
    );
    assert_eq!(code, 204, "{body}");
    let moved = events.frame_where(Duration::from_secs(60), |f| {
        f["generation"].as_u64().unwrap() > g0 && f["spp"].as_u64().unwrap() >= 1
    });
    assert!(moved["spp"].as_u64().unwrap() < 50, "{}", strip(&moved));
    let after = picture(&moved);
    let d = difference(&before, &after);
    assert!(
        d > 8.0,
        "the orbit did not change the picture (mean difference {d:.2})"
    );
    let (_, state) = request("GET", &server.url("/api/state"), None);
    let eye = &json(&state)["camera"]["eye"];
    assert_ne!(eye, &home_eye, "the camera did not move");

    // A view setting is taken up: the normals AOV.
    let (code, body) = request(
        "POST",
        &server.url("/api/settings"),
        Some(r#"{"view":"normal"}"#),
    );
    assert_eq!(code, 200, "{body}");
    assert_eq!(json(&body)["view"], "normal");
    let normal = events.frame_where(Duration::from_secs(60), |f| f["view"] == "normal");
    assert!(
        difference(&picture(&normal), &after) > 8.0,
        "the normal view looks like the image"
    );

    // Bad requests: 4xx and a message that names what is wrong.
    for (path, body, code, words) in [
        (
            "/api/settings",
            r#"{"integrator":"magic"}"#,
            400,
            "whitted, path",
        ),
        (
            "/api/settings",
            r#"{"integrator":"radiosity"}"#,
            400,
            "radiosity",
        ),
        ("/api/settings", r#"{"max_depth":99}"#, 400, "max_depth"),
        ("/api/settings", r#"{"exposure":1e30}"#, 400, "exposure"),
        ("/api/settings", r#"{"spp":4}"#, 400, "unknown field"),
        ("/api/settings", r#"{"camera":"2"}"#, 400, "no camera"),
        ("/api/settings", "not json", 400, "settings"),
        ("/api/camera", r#"{"zoom":0}"#, 400, "zoom"),
        ("/api/camera", r#"{"orbit":[1e9,0]}"#, 400, "orbit"),
        ("/api/camera", r#"{"fly":1}"#, 400, "camera"),
    ] {
        let (got, text) = request("POST", &server.url(path), Some(body));
        assert_eq!(got, code, "{path} {body}: {text}");
        let e = json(&text)["error"]
            .as_str()
            .unwrap_or_default()
            .to_string();
        assert!(
            e.contains(words),
            "{path} {body}: '{e}' does not say '{words}'"
        );
    }
    for (path, code) in [
        ("/download/..%2F..%2Fetc%2Fpasswd", 400),
        ("/download/a%5C..%5Cb.png", 400),
        ("/download/cornell-0001.png", 404),
        ("/nothing-here", 404),
    ] {
        let (got, text) = request("GET", &server.url(path), None);
        assert_eq!(got, code, "{path}: {text}");
        assert!(json(&text)["error"].is_string(), "{path}: {text}");
    }
    // The settings survived the refusals.
    let (_, state) = request("GET", &server.url("/api/state"), None);
    let state = json(&state);
    assert_eq!(state["settings"]["max_depth"], 8);
    assert_eq!(state["settings"]["integrator"], "whitted");

    // Save writes PNG and EXR on the server and offers them.
    let (code, body) = request("POST", &server.url("/api/save"), Some(""));
    assert_eq!(code, 200, "{body}");
    let files = json(&body)["files"].as_array().unwrap().clone();
    let names: Vec<&str> = files.iter().map(|f| f["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["cornell-0001.png", "cornell-0001.exr"]);
    let png = agent()
        .get(&server.url(files[0]["url"].as_str().unwrap()))
        .call()
        .unwrap();
    assert_eq!(png.header("content-type"), Some("image/png"));
    let mut bytes = Vec::new();
    png.into_reader().read_to_end(&mut bytes).unwrap();
    let img = image::load_from_memory(&bytes).unwrap();
    assert_eq!((img.width(), img.height()), (96, 96));
    let exr = image::open(out.path().join("cornell-0001.exr")).unwrap();
    assert_eq!((exr.width(), exr.height()), (96, 96));

    // No page connected: the render pauses.
    drop(events);
    std::thread::sleep(Duration::from_millis(1500));
    let spp_of = || {
        let (_, s) = request("GET", &server.url("/api/state"), None);
        let s = json(&s);
        (
            s["stats"]["render_s"].as_f64().unwrap(),
            s["stats"]["paused"].clone(),
        )
    };
    let (t1, paused) = spp_of();
    assert_eq!(paused, true);
    std::thread::sleep(Duration::from_millis(1500));
    let (t2, _) = spp_of();
    assert_eq!(t1, t2, "the render went on with no page connected");

    // Ctrl-C stops it cleanly.
    let status = server.stop("INT");
    assert!(status.success(), "{status}: {}", server.stderr());
    assert!(server.stderr().contains("stopped"), "{}", server.stderr());
}

/// tests/scenes/cornell.gltf with a second camera, "high", and a material
/// variant, "blue", that paints the red wall blue.
fn cornell_with_cameras_and_variants(dir: &std::path::Path) -> std::path::PathBuf {
    let src = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/cornell.gltf");
    let mut d: Value = json(&std::fs::read_to_string(src).unwrap());
    let high = serde_json::json!({"name": "high", "type": "perspective",
        "perspective": {"yfov": 0.9, "aspectRatio": 1.0, "znear": 0.01}});
    d["cameras"].as_array_mut().unwrap().push(high);
    let nodes = d["nodes"].as_array_mut().unwrap();
    nodes.push(serde_json::json!({"name": "high", "camera": 1,
        "translation": [2.78, 4.6, -5.0], "rotation": [0.0, 0.966, 0.259, 0.0]}));
    let node = nodes.len() - 1;
    d["scenes"][0]["nodes"]
        .as_array_mut()
        .unwrap()
        .push(node.into());
    let materials = d["materials"].as_array_mut().unwrap();
    let red = materials.iter().position(|m| m["name"] == "red").unwrap();
    materials.push(serde_json::json!({"name": "blue",
        "pbrMetallicRoughness": {"baseColorFactor": [0.1, 0.15, 0.7, 1.0], "metallicFactor": 0.0}}));
    let blue = materials.len() - 1;
    for mesh in d["meshes"].as_array_mut().unwrap() {
        for prim in mesh["primitives"].as_array_mut().unwrap() {
            if prim["material"] == red {
                prim["extensions"] = serde_json::json!({"KHR_materials_variants":
                    {"mappings": [{"material": blue, "variants": [0]}]}});
            }
        }
    }
    d["extensionsUsed"] = serde_json::json!(["KHR_materials_variants"]);
    d["extensions"] =
        serde_json::json!({"KHR_materials_variants": {"variants": [{"name": "blue"}]}});
    let path = dir.join("cornell-choices.gltf");
    std::fs::write(&path, d.to_string()).unwrap();
    path
}

#[test]
fn a_gltf_files_cameras_and_variants_are_offered_and_switch_the_picture() {
    let dir = tempfile::tempdir().unwrap();
    let scene = cornell_with_cameras_and_variants(dir.path());
    let server = Server::start(&[
        scene.to_str().unwrap(),
        "--width",
        "128",
        "--height",
        "128",
        // Restarts show a low-resolution preview first (however fast the
        // device sweeps the image).
        "--preview",
        "always",
        "--camera",
        "high",
    ]);
    let (_, state) = request("GET", &server.url("/api/state"), None);
    let state = json(&state);
    assert_eq!(
        state["choices"],
        serde_json::json!({"cameras": [["0", "camera 0"], ["1", "1: high"]], "variants": ["blue"]})
    );
    // --camera by name is the chooser's index.
    assert_eq!(state["settings"]["camera"], "1");
    let mut events = Events::open(&server);
    let high = events.frame_where(Duration::from_secs(120), |f| {
        f["spp"].as_u64().unwrap() >= 2
    });
    let g = high["generation"].as_u64().unwrap();
    let (code, body) = request(
        "POST",
        &server.url("/api/settings"),
        Some(r#"{"camera":"0"}"#),
    );
    assert_eq!(code, 200, "{body}");
    let mut previews = Vec::new();
    let front = events.frame_where(Duration::from_secs(120), |f| {
        let new = f["generation"].as_u64().unwrap() > g;
        if new && f["spp"] == 0 {
            previews.push(f["preview"].clone());
        }
        new && f["spp"].as_u64().unwrap() >= 2
    });
    // The first frame after the restart is a whole picture at 1/2, 1/4 or
    // 1/8 of the resolution.
    assert!(
        matches!(previews.first().and_then(Value::as_u64), Some(2 | 4 | 8)),
        "no preview came first: {previews:?}"
    );
    let (high, front_picture) = (picture(&high), picture(&front));
    let d = difference(&high, &front_picture);
    assert!(d > 8.0, "the other camera shows the same picture ({d:.2})");
    assert_cornell(&front_picture, "camera 0");
    let g = front["generation"].as_u64().unwrap();
    let (code, body) = request(
        "POST",
        &server.url("/api/settings"),
        Some(r#"{"variant":"blue"}"#),
    );
    assert_eq!(code, 200, "{body}");
    let blue = events.frame_where(Duration::from_secs(120), |f| {
        f["generation"].as_u64().unwrap() > g && f["spp"].as_u64().unwrap() >= 2
    });
    // The albedo view shows the wall's new base colour without the noise.
    let (code, body) = request(
        "POST",
        &server.url("/api/settings"),
        Some(r#"{"view":"albedo"}"#),
    );
    assert_eq!(code, 200, "{body}");
    let g = blue["generation"].clone();
    let albedo = events.frame_where(Duration::from_secs(60), |f| {
        f["view"] == "albedo" && f["generation"] == g
    });
    let left = mean_rgb(&picture(&albedo), 0.02, 0.12);
    assert!(
        left[2] > 1.5 * left[0] && left[2] > 1.5 * left[1],
        "the variant did not paint the left wall blue: {left:?}"
    );
    let (code, body) = request(
        "POST",
        &server.url("/api/settings"),
        Some(r#"{"variant":"green"}"#),
    );
    assert_eq!(code, 400, "{body}");
    assert!(body.contains("no variant 'green'"), "{body}");
}

#[test]
fn serve_refuses_what_it_cannot_do_and_warns_beyond_loopback() {
    for (args, words) in [
        (
            vec!["serve", "cornell", "--integrator", "radiosity"],
            "radiosity",
        ),
        (vec!["serve", "cornell", "--spp", "0"], "--spp"),
        (
            vec!["serve", "cornell", "--output-dir", "/no/such/folder"],
            "no such folder",
        ),
        (vec!["serve", "no-such-scene.gltf"], "no-such-scene.gltf"),
        (
            vec![
                "serve",
                "cornell-glass",
                "--integrator",
                "whitted",
                "--caustics",
            ],
            "--caustics",
        ),
    ] {
        let o = common::vkwave(&args);
        assert!(!o.status.success(), "{args:?} succeeded");
        let e = common::stderr(&o);
        assert!(e.contains(words), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{args:?}: {e}");
    }
    let mut server = Server::start(&["cornell", "--width", "32", "--bind", "0.0.0.0"]);
    // The warning goes to stderr before the address goes to stdout, but the
    // two pipes are read by different threads: give stderr's a moment.
    let warned = || server.stderr().contains("warning: listening on 0.0.0.0");
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while !warned() && std::time::Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(warned(), "{}", server.stderr());
    let status = server.stop("TERM");
    assert!(status.success(), "{status}: {}", server.stderr());
}

/// Fog reaches the viewer: `--fog`, or a scene file's [fog], makes the path
/// tracer the default, and the frames are rendered with it (a haze the
/// clear room does not have).
#[test]
fn serve_renders_fog_with_the_path_tracer() {
    let fog_toml = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/fog.toml");
    let mut server = Server::start(&[fog_toml, "--width", "32"]);
    let (_, state) = request("GET", &server.url("/api/state"), None);
    assert_eq!(json(&state)["settings"]["integrator"], "path");
    let status = server.stop("TERM");
    assert!(status.success(), "{status}: {}", server.stderr());
    let mut pictures = Vec::new();
    for fog in [None, Some("0.004")] {
        let mut args = vec![
            "cornell",
            "--width",
            "32",
            "--integrator",
            "path",
            "--spp",
            "4",
        ];
        if let Some(f) = fog {
            args.extend(["--fog", f]);
        }
        let mut server = Server::start(&args);
        let mut events = Events::open(&server);
        let f = events.frame_where(Duration::from_secs(120), |f| f["spp"] == 4);
        pictures.push(picture(&f));
        let status = server.stop("TERM");
        assert!(status.success(), "{status}: {}", server.stderr());
    }
    let d = difference(&pictures[0], &pictures[1]);
    // Mean absolute difference per channel, of 255.
    assert!(d > 5.0, "the fog changes the picture: difference {d}");
}

/// Caustic photons reach the viewer: with --caustics the path tracer is the
/// default and its frames come (the render thread would stop at the first
/// error, e.g. photons it was not told about).
#[test]
fn serve_renders_caustics_with_the_path_tracer() {
    let mut server = Server::start(&["cornell-glass", "--width", "32", "--caustics", "2048"]);
    let (_, state) = request("GET", &server.url("/api/state"), None);
    assert_eq!(json(&state)["settings"]["integrator"], "path");
    let mut events = Events::open(&server);
    events.frame_where(Duration::from_secs(120), |f| f["spp"] == 2);
    let status = server.stop("TERM");
    assert!(status.success(), "{status}: {}", server.stderr());
}

/// A WebDriver session of headless Chromium through ChromeDriver.
struct Browser {
    driver: Child,
    base: String,
    session: String,
    _profile: tempfile::TempDir,
}

impl Browser {
    fn start() -> Browser {
        let chromedriver = ["/usr/bin/chromedriver", "/usr/lib/chromium/chromedriver"]
            .into_iter()
            .find(|p| std::path::Path::new(p).exists())
            .unwrap_or_else(|| {
                panic!(
                    "the browser test needs Debian's chromium and chromium-driver \
                     (hint: sudo apt-get install chromium chromium-driver, or bash .ci/install)"
                )
            });
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let driver = Command::new(chromedriver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start chromedriver");
        let base = format!("http://127.0.0.1:{port}");
        let t0 = Instant::now();
        while ureq::get(&format!("{base}/status")).call().is_err() {
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "chromedriver did not start"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        let profile = tempfile::tempdir().unwrap();
        let caps = serde_json::json!({
            "capabilities": { "alwaysMatch": {
                "browserName": "chrome",
                "goog:chromeOptions": {
                    "binary": "/usr/bin/chromium",
                    "args": [
                        "--headless=new", "--no-sandbox", "--disable-gpu",
                        "--disable-dev-shm-usage", "--disable-background-networking",
                        "--disable-component-update", "--disable-sync", "--no-first-run",
                        "--disable-quic", "--window-size=900,700",
                        format!("--user-data-dir={}", profile.path().display()),
                    ]
                }
            }}
        });
        let (code, body) = request("POST", &format!("{base}/session"), Some(&caps.to_string()));
        assert_eq!(code, 200, "new WebDriver session: {body}");
        let session = json(&body)["value"]["sessionId"]
            .as_str()
            .unwrap()
            .to_string();
        Browser {
            driver,
            base,
            session,
            _profile: profile,
        }
    }

    fn call(&self, method: &str, path: &str, body: Value) -> Value {
        let url = format!("{}/session/{}{path}", self.base, self.session);
        let body = body.to_string();
        let (code, text) = request(method, &url, (method == "POST").then_some(body.as_str()));
        assert_eq!(code, 200, "{method} {path}: {text}");
        json(&text)["value"].clone()
    }

    fn script(&self, js: &str) -> Value {
        self.call(
            "POST",
            "/execute/sync",
            serde_json::json!({ "script": js, "args": [] }),
        )
    }

    /// Polls `js` until it returns true.
    fn wait_for(&self, js: &str, limit: Duration) {
        let t0 = Instant::now();
        while self.script(js) != Value::Bool(true) {
            assert!(
                t0.elapsed() < limit,
                "the page never got to `{js}`: {}",
                self.script("return JSON.stringify({frames: window.vkwave.frames, errors: window.vkwave.errors, stats: document.getElementById('stats').textContent})")
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// A PNG screenshot of the element with id `id` (or the page).
    fn screenshot(&self, id: Option<&str>) -> Vec<u8> {
        let b64 = match id {
            Some(id) => {
                let el = self.call(
                    "POST",
                    "/element",
                    serde_json::json!({ "using": "css selector", "value": format!("#{id}") }),
                );
                let eid = el
                    .as_object()
                    .unwrap()
                    .values()
                    .next()
                    .unwrap()
                    .as_str()
                    .unwrap()
                    .to_string();
                self.call("GET", &format!("/element/{eid}/screenshot"), Value::Null)
            }
            None => self.call("GET", "/screenshot", Value::Null),
        };
        base64::engine::general_purpose::STANDARD
            .decode(b64.as_str().unwrap())
            .unwrap()
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = agent()
            .delete(&format!("{}/session/{}", self.base, self.session))
            .call();
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

/// Where screenshots go: VKWAVE_SCREENSHOTS (.ci/run: .ci/images), else
/// the test's temporary folder.
fn screenshot_path(name: &str) -> std::path::PathBuf {
    let dir = std::env::var_os("VKWAVE_SCREENSHOTS")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn the_page_shows_the_cornell_box_in_a_browser_and_orbits_on_a_drag() {
    let server = Server::start(&["cornell", "--width", "256", "--height", "256"]);
    let browser = Browser::start();
    browser.call(
        "POST",
        "/url",
        serde_json::json!({ "url": server.url("/") }),
    );
    let loaded = Instant::now();
    browser.wait_for("return window.vkwave.frames >= 1", Duration::from_secs(60));
    let first_picture = loaded.elapsed();
    // The goal is 1 s for 512 x 512 (docs/serve.md); a shared CI machine
    // gets slack, a regression (waiting for a sweep, say) does not.
    assert!(
        first_picture < Duration::from_secs(3),
        "the first picture took {first_picture:?} after the page was opened"
    );
    browser.wait_for(
        "return window.vkwave.last !== null && window.vkwave.last.spp >= 4",
        Duration::from_secs(120),
    );
    let page = browser.screenshot(None);
    std::fs::write(screenshot_path("serve.png"), &page).unwrap();
    let canvas = image::load_from_memory(&browser.screenshot(Some("view")))
        .unwrap()
        .to_rgb8();
    assert_cornell(&canvas, "the canvas in the browser");
    let generation = browser.script("return window.vkwave.last.generation");
    // Drag across the canvas: an orbit.
    browser.call(
        "POST",
        "/actions",
        serde_json::json!({ "actions": [{
            "type": "pointer", "id": "mouse", "parameters": { "pointerType": "mouse" },
            "actions": [
                { "type": "pointerMove", "duration": 0, "origin": "viewport", "x": 100, "y": 120 },
                { "type": "pointerDown", "button": 0 },
                { "type": "pointerMove", "duration": 300, "origin": "viewport", "x": 130, "y": 125 },
                { "type": "pointerUp", "button": 0 }
            ]
        }]}),
    );
    browser.wait_for(
        &format!("const l = window.vkwave.last; return l.generation > {generation} && l.spp >= 2"),
        Duration::from_secs(60),
    );
    let orbited = image::load_from_memory(&browser.screenshot(Some("view")))
        .unwrap()
        .to_rgb8();
    std::fs::write(
        screenshot_path("serve-orbited.png"),
        browser.screenshot(None),
    )
    .unwrap();
    let d = difference(&canvas, &orbited);
    assert!(
        d > 8.0,
        "the drag did not change the picture (mean difference {d:.2})"
    );
    // A pinch (two touch points moving apart): a zoom, which moves the eye
    // towards the target.
    let before = browser.script("return window.vkwave.last.generation");
    let eye = |s: &str| json(s)["camera"]["eye"].clone();
    let eye_before = eye(&request("GET", &server.url("/api/state"), None).1);
    let finger = |id: &str, x0: i64, x1: i64| {
        serde_json::json!({
            "type": "pointer", "id": id, "parameters": { "pointerType": "touch" },
            "actions": [
                { "type": "pointerMove", "duration": 0, "origin": "viewport", "x": x0, "y": 130 },
                { "type": "pointerDown", "button": 0 },
                { "type": "pointerMove", "duration": 300, "origin": "viewport", "x": x1, "y": 130 },
                { "type": "pointerUp", "button": 0 }
            ]
        })
    };
    browser.call(
        "POST",
        "/actions",
        serde_json::json!({ "actions": [finger("f1", 120, 60), finger("f2", 150, 210)] }),
    );
    browser.wait_for(
        &format!("return window.vkwave.last.generation > {before}"),
        Duration::from_secs(60),
    );
    let eye_after = eye(&request("GET", &server.url("/api/state"), None).1);
    let target = [2.78f64, 2.73, 0.0];
    let dist = |e: &Value| {
        let e: Vec<f64> = e
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        ((e[0] - target[0]).powi(2) + (e[1] - target[1]).powi(2) + (e[2] - target[2]).powi(2))
            .sqrt()
    };
    assert!(
        dist(&eye_after) < 0.9 * dist(&eye_before),
        "the pinch did not zoom in: eye {eye_before} -> {eye_after}"
    );
    let errors = browser.script("return window.vkwave.errors");
    assert_eq!(errors, serde_json::json!([]), "the page showed errors");
    eprintln!(
        "first picture {:.0} ms after the page was opened",
        first_picture.as_secs_f64() * 1e3
    );
}
