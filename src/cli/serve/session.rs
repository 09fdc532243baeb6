//! The render thread of `vkwave serve`: it owns the device, the scene and
//! the running sum of the samples, and renders bands of rows at one sample
//! per pixel, each band sized to the time budget, so that a camera or a
//! setting from the page is taken up within one band. Frames go to the
//! encoder thread (latest wins); events and the state go to the HTTP side
//! through tokio channels.

use super::settings::{apply, CameraMove, Choices, Knobs, Redo, View};
use super::ServeArgs;
use crate::cli::render::{open_renderer, unlit_reason, upload};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};
use vkwave::film::{false_colour, srgb_encode, Aovs, Display, Film};
use vkwave::render::{DenoiseOptions, GpuScene, RenderOptions, Renderer};
use vkwave::scene::env::EnvMap;
use vkwave::scene::{Camera, LoadOptions, Scene};

/// What the HTTP side asks of the render thread.
pub enum Command {
    Camera(CameraMove),
    /// New settings, already checked against the choices.
    Settings(Knobs),
    /// Write the image as PNG and EXR; answers the files' names.
    Save(tokio::sync::oneshot::Sender<Result<Vec<String>, String>>),
    /// A page connected: render again if paused.
    Wake,
    Quit,
}

/// A message pushed to every page.
#[derive(Clone, Debug)]
pub enum Push {
    /// Something the user should read (pipeline compiles, reloads).
    Status(String),
    /// A request that failed after it was accepted (a reload, a render).
    Error(String),
    /// The server is stopping: streams end.
    Stop,
}

/// What the render thread and the HTTP side share.
pub struct Shared {
    /// Pages connected to the event stream; 0 pauses the render.
    pub clients: AtomicUsize,
    /// The latest encoded frame, as the event's JSON ("" before the first).
    pub frames: tokio::sync::watch::Sender<Arc<String>>,
    /// The latest state (settings, camera, stats), as JSON.
    pub state: tokio::sync::watch::Sender<Arc<String>>,
    pub pushes: tokio::sync::broadcast::Sender<Push>,
    /// The settings last accepted (what a patch applies to).
    pub knobs: Mutex<Knobs>,
    pub choices: Choices,
    /// Files written by Save, by name (what /download serves).
    pub saved: Mutex<Vec<(String, PathBuf)>>,
}

impl Shared {
    pub fn new(knobs: Knobs, choices: Choices) -> Shared {
        Shared {
            clients: AtomicUsize::new(0),
            frames: tokio::sync::watch::channel(Arc::new(String::new())).0,
            state: tokio::sync::watch::channel(Arc::new(String::new())).0,
            pushes: tokio::sync::broadcast::channel(64).0,
            knobs: Mutex::new(knobs),
            choices,
            saved: Mutex::new(Vec::new()),
        }
    }

    fn push(&self, p: Push) {
        // No receiver (no page) is not an error.
        let _ = self.pushes.send(p);
    }
}

/// What the render thread reports once it is ready to serve.
pub struct Ready {
    pub device: String,
    pub scene: String,
    pub width: u32,
    pub height: u32,
}

/// The running sums of every sample taken since the last restart.
struct Accum {
    width: u32,
    /// Per pixel: radiance times samples, and samples.
    sum: Vec<[f32; 3]>,
    weight: Vec<f32>,
    albedo: Vec<[f32; 3]>,
    normal: Vec<[f32; 3]>,
    /// Sum of the finite depths and how many there were.
    depth: Vec<f32>,
    hits: Vec<f32>,
    moments: Vec<[f32; 2]>,
    coverage: Vec<f32>,
    emitter: Vec<f32>,
}

impl Accum {
    fn new(width: u32, height: u32) -> Accum {
        let n = width as usize * height as usize;
        Accum {
            width,
            sum: vec![[0.0; 3]; n],
            weight: vec![0.0; n],
            albedo: vec![[0.0; 3]; n],
            normal: vec![[0.0; 3]; n],
            depth: vec![0.0; n],
            hits: vec![0.0; n],
            moments: vec![[0.0; 2]; n],
            coverage: vec![0.0; n],
            emitter: vec![0.0; n],
        }
    }

    fn clear(&mut self) {
        *self = Accum::new(self.width, (self.sum.len() / self.width as usize) as u32);
    }

    /// Adds rows `first .. first + rows` of a render's film and AOVs.
    fn add(&mut self, film: &Film, aov: &Aovs, first: u32, rows: u32) {
        let w = self.width as usize;
        for i in first as usize * w..(first + rows) as usize * w {
            let p = film.pixels[i];
            let n = p[3];
            if n <= 0.0 {
                continue;
            }
            let add3 = |acc: &mut [f32; 3], v: [f32; 3]| {
                for c in 0..3 {
                    acc[c] += v[c] * n;
                }
            };
            add3(&mut self.sum[i], [p[0], p[1], p[2]]);
            add3(&mut self.albedo[i], aov.albedo[i]);
            add3(&mut self.normal[i], aov.normal[i]);
            self.weight[i] += n;
            if aov.depth[i].is_finite() {
                self.depth[i] += aov.depth[i] * n;
                self.hits[i] += n;
            }
            self.moments[i][0] += aov.moments[i][0] * n;
            self.moments[i][1] += aov.moments[i][1] * n;
            self.coverage[i] += aov.coverage[i] * n;
            self.emitter[i] += aov.emitter[i] * n;
        }
    }

    /// The mean image so far (w: samples taken).
    fn film(&self, height: u32) -> Film {
        let mut f = Film::new(self.width, height);
        for (i, p) in f.pixels.iter_mut().enumerate() {
            let n = self.weight[i];
            let s = self.sum[i];
            let m = 1.0 / n.max(1e-20);
            *p = [s[0] * m, s[1] * m, s[2] * m, n];
        }
        f
    }

    /// The mean AOVs so far (what the denoiser reads).
    fn aovs(&self) -> Aovs {
        let n = self.sum.len();
        let mut a = Aovs::new(n);
        for i in 0..n {
            let m = 1.0 / self.weight[i].max(1e-20);
            a.albedo[i] = self.albedo[i].map(|v| v * m);
            a.normal[i] = self.normal[i].map(|v| v * m);
            if self.hits[i] > 0.0 {
                a.depth[i] = self.depth[i] / self.hits[i];
            }
            a.moments[i] = self.moments[i].map(|v| v * m);
            a.coverage[i] = self.coverage[i] * m;
            a.emitter[i] = self.emitter[i] * m;
        }
        a
    }
}

/// A frame to encode: 8-bit RGB and the stats that go with it.
pub struct Job {
    pub rgb: Vec<u8>,
    pub width: u32,
    pub height: u32,
    pub meta: serde_json::Value,
}

/// The encoder's in-tray: only the newest frame waits; an older one not yet
/// taken is replaced (a slow encoder drops frames, never falls behind).
#[derive(Default)]
pub struct Slot {
    job: Mutex<(Option<Job>, bool)>,
    ready: Condvar,
}

impl Slot {
    pub fn put(&self, job: Job) {
        let mut g = self.job.lock().unwrap_or_else(|e| e.into_inner());
        g.0 = Some(job);
        self.ready.notify_one();
    }

    pub fn close(&self) {
        self.job.lock().unwrap_or_else(|e| e.into_inner()).1 = true;
        self.ready.notify_one();
    }

    /// The next frame, or None once closed.
    pub fn take(&self) -> Option<Job> {
        let mut g = self.job.lock().unwrap_or_else(|e| e.into_inner());
        loop {
            if let Some(j) = g.0.take() {
                return Some(j);
            }
            if g.1 {
                return None;
            }
            g = self.ready.wait(g).unwrap_or_else(|e| e.into_inner());
        }
    }
}

/// JPEG quality of the frames (the saved files are lossless).
const JPEG_QUALITY: u8 = 90;

/// The encoder thread: JPEG, base64, the frame event's JSON.
pub fn encode_frames(slot: &Slot, shared: &Shared) {
    use base64::Engine as _;
    while let Some(job) = slot.take() {
        let mut jpeg = Vec::new();
        let mut enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, JPEG_QUALITY);
        if let Err(e) = enc.encode(
            &job.rgb,
            job.width,
            job.height,
            image::ExtendedColorType::Rgb8,
        ) {
            shared.push(Push::Error(format!("encoding a frame: {e}")));
            continue;
        }
        let mut meta = job.meta;
        meta["image"] = format!(
            "data:image/jpeg;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&jpeg)
        )
        .into();
        shared.frames.send_replace(Arc::new(meta.to_string()));
    }
}

/// Reductions of a camera move's preview, the least first.
const PREVIEW_FACTORS: [u32; 3] = [2, 4, 8];

/// How often a frame goes out at most between completed sweeps.
const FRAME_EVERY: Duration = Duration::from_millis(250);
/// How long a paused thread waits for a command before it looks again.
const IDLE_WAIT: Duration = Duration::from_millis(200);

/// The render thread's state.
pub struct Session {
    r: Renderer,
    args: ServeArgs,
    shared: Arc<Shared>,
    slot: Arc<Slot>,
    scene: Scene,
    gs: GpuScene,
    env: Option<Arc<EnvMap>>,
    /// The scene's own camera (Reset goes back to it).
    home: Camera,
    /// The settings in effect (the last that worked).
    knobs: Knobs,
    width: u32,
    height: u32,
    acc: Accum,
    /// Sweeps completed since the restart (each one sample per pixel).
    sweep: u32,
    /// The first row of the next band.
    row: u32,
    /// Measured render time per row of one sample, ms (moving average).
    ms_per_row: Option<f64>,
    /// The last picture sent (pixels not yet sampled since a restart keep it).
    shown: Vec<u8>,
    /// The cost heatmap of the current camera, made when first shown.
    cost: Option<Vec<u8>>,
    /// The last denoised image of this accumulation, and the render time
    /// (since the restart) at which it was made.
    denoised: Option<(Film, Duration)>,
    /// What the last denoise took.
    denoise_cost: Duration,
    /// Since the restart: render time, rays and samples.
    render_time: Duration,
    rays: u64,
    samples: u64,
    restarted: Instant,
    /// Counts restarts: a frame says which accumulation it shows.
    generation: u64,
    last_frame: Instant,
    /// Rendering stopped on an error until the next change.
    failed: bool,
    /// Set by the compile hook: the band that compiled a pipeline does not
    /// measure the render's speed.
    compiled: Arc<std::sync::atomic::AtomicBool>,
    /// A restart (a camera move, a new setting) waits for its preview: a
    /// quick low-resolution frame.
    preview_due: bool,
}

/// Loads the scene with the settings' camera and variant.
fn load(args: &ServeArgs, knobs: &Knobs) -> anyhow::Result<(Scene, Option<Arc<EnvMap>>)> {
    let scene = Scene::load_with(
        &args.scene,
        &LoadOptions {
            camera: knobs.camera.clone(),
            variant: knobs.variant.clone(),
            animation: None,
            time: None,
        },
    )?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    let scene = if args.integrator.flatten && scene.is_instanced() {
        scene.flattened()?
    } else {
        scene
    };
    let i = &args.integrator;
    let env = match &i.env {
        Some(p) => Some(Arc::new(EnvMap::load(p)?)),
        None if i.background.is_none() => unlit_reason(&scene).map(|reason| {
            eprintln!(
                "note: '{}' {reason}; lighting it with the built-in studio environment",
                args.scene
            );
            Arc::new(EnvMap::studio())
        }),
        None => None,
    };
    Ok((scene, env))
}

impl Session {
    /// Opens the device, loads and uploads the scene, and renders the first
    /// band (which compiles the pipelines).
    pub fn open(
        args: ServeArgs,
        knobs: Knobs,
        shared: Arc<Shared>,
        slot: Arc<Slot>,
    ) -> anyhow::Result<(Session, Ready)> {
        let mut r = open_renderer(&args.dev)?;
        let pushes = shared.pushes.clone();
        let compiled = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let flag = Arc::clone(&compiled);
        r.set_compile_hook(move |p| {
            flag.store(true, Ordering::SeqCst);
            crate::cli::report_compile(p);
            let (kernel, features) = p.variant;
            let msg = if p.done == p.total {
                format!(
                    "compiled {} pipeline(s) in {:.1} s",
                    p.total,
                    p.elapsed.as_secs_f64()
                )
            } else {
                format!(
                    "compiling pipeline {}/{} ({} {features}): {:.1} s so far",
                    p.done + 1,
                    p.total,
                    kernel.name(),
                    p.elapsed.as_secs_f64()
                )
            };
            let _ = pushes.send(Push::Status(msg));
        });
        let mut knobs = knobs;
        if args.integrator.arch.is_none() {
            knobs.arch = vkwave::render::Arch::default_for(&r.device.info, knobs.integrator);
            shared.knobs.lock().unwrap_or_else(|e| e.into_inner()).arch = knobs.arch;
        }
        let (scene, env) = load(&args, &knobs)?;
        let (gs, _) = upload(&mut r, None, &scene, knobs.accel)?;
        let width = args.width;
        let home = scene.camera_or_default();
        let height = args.height.unwrap_or_else(|| {
            let aspect = home.aspect.unwrap_or(1.0).max(1e-3);
            ((width as f32 / aspect).round() as u32).max(1)
        });
        let n = width as usize * height as usize * 3;
        let mut s = Session {
            r,
            shared,
            slot,
            scene,
            gs,
            env,
            home,
            knobs,
            width,
            height,
            acc: Accum::new(width, height),
            sweep: 0,
            row: 0,
            ms_per_row: None,
            shown: vec![0; n],
            cost: None,
            denoised: None,
            denoise_cost: Duration::ZERO,
            render_time: Duration::ZERO,
            rays: 0,
            samples: 0,
            restarted: Instant::now(),
            generation: 0,
            last_frame: Instant::now(),
            failed: false,
            compiled,
            preview_due: false,
            args,
        };
        // The first band compiles every pipeline the render uses, before the
        // address is printed: the first page then gets pictures at once.
        s.band(1)?;
        s.publish_state();
        let ready = Ready {
            device: s.r.device.info.name.clone(),
            scene: s.gs.name.clone(),
            width,
            height,
        };
        Ok((s, ready))
    }

    /// The render options of one band.
    fn options(&self, first: u32, rows: u32) -> RenderOptions {
        let (a, k) = (&self.args, &self.knobs);
        RenderOptions {
            width: self.width,
            height: self.height,
            spp: 1,
            seed: a.seed,
            arch: k.arch,
            integrator: k.integrator,
            background: a.integrator.background,
            fog: a.integrator.fog(),
            // (The path tracer's: the viewer may switch to another.)
            caustics: a
                .integrator
                .caustics(self.width as u64 * self.height as u64)
                .filter(|_| k.integrator == vkwave::render::Integrator::Path),
            env: self.env.clone(),
            aov: true,
            max_depth: k.max_depth,
            wave_bytes: a.integrator.wave_size << 20,
            clamp: a.clamp,
            tile_rows: Some((first, rows)),
            first_sample: self.sweep,
            ..RenderOptions::default()
        }
    }

    /// Renders rows `row .. row + rows` at one more sample and adds them.
    fn band(&mut self, rows: u32) -> anyhow::Result<()> {
        let rows = rows.clamp(1, self.height - self.row);
        let opts = self.options(self.row, rows);
        let report = self.r.render(&self.gs, &opts, &mut |_| {})?;
        let aov = report.aov.as_ref().expect("the viewer asks for AOVs");
        self.acc.add(&report.film, aov, self.row, rows);
        let ms = report.wall.as_secs_f64() * 1e3 / rows as f64;
        if !self.compiled.swap(false, Ordering::SeqCst) {
            self.ms_per_row = Some(match self.ms_per_row {
                Some(m) => 0.5 * m + 0.5 * ms,
                None => ms,
            });
        }
        self.render_time += report.wall;
        self.rays += report.total_rays();
        self.samples += rows as u64 * self.width as u64;
        self.row += rows;
        if self.row >= self.height {
            self.row = 0;
            self.sweep += 1;
        }
        Ok(())
    }

    /// Rows of the next band: what fits the time budget, or the rest of the
    /// sweep when that is under half as much again.
    fn next_rows(&self) -> u32 {
        let left = self.height - self.row;
        let rows = match self.ms_per_row {
            Some(ms) => (self.args.budget_ms as f64 / ms.max(1e-3)).floor() as u32,
            None => self.height / 8,
        }
        .max(1);
        if rows as f64 * 1.5 >= left as f64 {
            left
        } else {
            rows
        }
    }

    /// Whether to wait for a command instead of rendering: after an error,
    /// once --spp samples are taken, and with no page connected (but not
    /// before the first sample of every pixel, so that a page that opens
    /// gets a whole picture at once).
    fn paused(&self) -> bool {
        self.failed
            || self.done()
            || (self.sweep > 0 && self.shared.clients.load(Ordering::SeqCst) == 0)
    }

    /// The reduction of a camera move's preview: none when one band holds
    /// the whole first sweep anyway; else the least of 2, 4 and 8 whose
    /// sweep fits the budget (8 where none does). Only the image has one.
    /// With `--preview always`, 2 at least; `never`, none.
    fn preview_factor(&self) -> Option<u32> {
        let always = self.args.preview == super::Preview::Always;
        if self.knobs.view != View::Beauty || self.args.preview == super::Preview::Never {
            return None;
        }
        let Some(ms_per_row) = self.ms_per_row else {
            return always.then_some(PREVIEW_FACTORS[0]);
        };
        let sweep_ms = ms_per_row * self.height as f64;
        let budget = self.args.budget_ms as f64;
        if sweep_ms <= budget * 1.5 {
            return always.then_some(PREVIEW_FACTORS[0]);
        }
        PREVIEW_FACTORS
            .into_iter()
            .find(|&f| sweep_ms / (f * f) as f64 <= budget)
            .or(Some(PREVIEW_FACTORS[PREVIEW_FACTORS.len() - 1]))
    }

    /// Renders one sample at 1/f of the width and height and shows it
    /// enlarged, so that a camera move shows at once; the samples start
    /// again at full resolution after it (the preview is not summed).
    fn preview(&mut self, f: u32) -> anyhow::Result<()> {
        let (w, h) = (self.width.div_ceil(f), self.height.div_ceil(f));
        let opts = RenderOptions {
            width: w,
            height: h,
            tile_rows: None,
            first_sample: 0,
            ..self.options(0, 1)
        };
        let report = self.r.render(&self.gs, &opts, &mut |_| {})?;
        let small = report.film.to_srgb8_with(&self.display());
        let mut rgb = Vec::with_capacity(self.shown.len());
        for y in 0..self.height {
            let row = &small[(y / f * w * 3) as usize..][..(w * 3) as usize];
            for x in 0..self.width {
                let at = (x / f * 3) as usize;
                rgb.extend_from_slice(&row[at..at + 3]);
            }
        }
        self.shown.clone_from(&rgb);
        self.last_frame = Instant::now();
        let mut meta = self.stats();
        meta["preview"] = f.into();
        self.publish_state();
        self.slot.put(Job {
            rgb,
            width: self.width,
            height: self.height,
            meta,
        });
        Ok(())
    }

    /// Whether the samples asked for (--spp) are all taken.
    fn done(&self) -> bool {
        self.args.spp.is_some_and(|cap| self.sweep >= cap)
    }

    /// Starts the samples again (the camera or the integrator changed).
    fn restart(&mut self) {
        self.acc.clear();
        self.sweep = 0;
        self.row = 0;
        self.denoised = None;
        self.render_time = Duration::ZERO;
        self.rays = 0;
        self.samples = 0;
        self.restarted = Instant::now();
        self.generation += 1;
        self.failed = false;
        self.preview_due = true;
    }

    /// The thread's loop: commands between bands; paused with no page, on
    /// an error, and once --spp samples are taken.
    pub fn run(mut self, rx: Receiver<Command>) {
        loop {
            let first = if self.paused() {
                match rx.recv_timeout(IDLE_WAIT) {
                    Ok(c) => Some(c),
                    Err(RecvTimeoutError::Timeout) => continue,
                    Err(RecvTimeoutError::Disconnected) => break,
                }
            } else {
                None
            };
            let mut show = false;
            for cmd in first.into_iter().chain(rx.try_iter()) {
                match cmd {
                    Command::Quit => {
                        self.slot.close();
                        return;
                    }
                    Command::Wake => show = true,
                    Command::Camera(m) => {
                        self.gs.camera = apply(&self.gs.camera, &self.home, &m);
                        self.cost = None;
                        self.restart();
                        show = true;
                    }
                    Command::Settings(k) => {
                        show = true;
                        if let Err(e) = self.change(k) {
                            self.shared.push(Push::Error(crate::cli::error_chain(&e)));
                            *self.shared.knobs.lock().unwrap_or_else(|e| e.into_inner()) =
                                self.knobs.clone();
                        }
                    }
                    Command::Save(reply) => {
                        let _ = reply.send(self.save().map_err(|e| crate::cli::error_chain(&e)));
                    }
                }
            }
            if std::mem::take(&mut self.preview_due) && !self.paused() {
                if let Some(f) = self.preview_factor() {
                    match self.preview(f) {
                        // Moves that came meanwhile get their own preview
                        // before any full-resolution band.
                        Ok(()) => continue,
                        Err(e) => self.shared.push(Push::Error(format!(
                            "preview: {}",
                            crate::cli::error_chain(&e)
                        ))),
                    }
                }
            }
            if !self.paused() {
                let rows = self.next_rows();
                let sweep = self.sweep;
                if let Err(e) = self.band(rows) {
                    self.failed = true;
                    self.shared.push(Push::Error(format!(
                        "rendering stopped: {} (change a setting or the camera to try again)",
                        crate::cli::error_chain(&e)
                    )));
                }
                let swept = self.sweep > sweep;
                if swept {
                    self.maybe_denoise();
                }
                show |= sweep == 0 || swept || self.last_frame.elapsed() >= FRAME_EVERY;
            }
            // The state first: a page that sees a frame finds its camera.
            self.publish_state();
            if show {
                self.send_frame();
            }
        }
        self.slot.close();
    }

    /// Takes new settings: reloads, restarts or only redraws, as they need.
    fn change(&mut self, k: Knobs) -> anyhow::Result<()> {
        match self.knobs.redo(&k) {
            Redo::Reload => {
                self.shared.push(Push::Status("loading the scene".into()));
                let (scene, env) = load(&self.args, &k)?;
                let (mut gs, _) = upload(&mut self.r, None, &scene, k.accel)?;
                if k.camera == self.knobs.camera {
                    gs.camera = self.gs.camera.clone();
                } else {
                    self.home = scene.camera_or_default();
                }
                self.scene = scene;
                self.gs = gs;
                self.env = env;
                self.cost = None;
                self.restart();
            }
            Redo::Restart => self.restart(),
            Redo::Show => {
                if k.denoise != self.knobs.denoise {
                    self.denoised = None;
                }
            }
        }
        self.knobs = k;
        if self.knobs.denoise.is_some() && self.sweep > 0 && self.denoised.is_none() {
            self.maybe_denoise();
        }
        Ok(())
    }

    /// Denoises the image so far when a denoiser is chosen and the render
    /// has run at least twice as long as the last denoise took since then.
    fn maybe_denoise(&mut self) {
        let Some(method) = self.knobs.denoise else {
            return;
        };
        if let Some((_, at)) = &self.denoised {
            if self.render_time < *at + self.denoise_cost * 2 {
                return;
            }
        }
        let t0 = Instant::now();
        let film = self.acc.film(self.height);
        let aovs = self.acc.aovs();
        let o = DenoiseOptions {
            method,
            ..Default::default()
        };
        match self.r.denoise(&film, &aovs, &o) {
            Ok(d) => {
                self.denoised = Some((d.film, self.render_time));
                self.denoise_cost = t0.elapsed();
            }
            Err(e) => {
                self.knobs.denoise = None;
                self.shared
                    .knobs
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .denoise = None;
                self.shared
                    .push(Push::Error(format!("denoising failed, turned off: {e}")));
            }
        }
    }

    fn display(&self) -> Display {
        Display {
            tonemap: self.knobs.tonemap,
            exposure: self.knobs.exposure,
        }
    }

    /// The picture of the current view, 8-bit RGB; pixels without a sample
    /// since the restart keep the last picture's.
    fn picture(&mut self) -> Vec<u8> {
        let n = self.width as usize * self.height as usize;
        if self.knobs.view == View::Cost {
            if self.cost.is_none() {
                match self.r.traversal_cost(&self.gs, self.width, self.height) {
                    Ok(c) => self.cost = Some(vkwave::film::cost_rgb8(&c).0),
                    Err(e) => {
                        self.shared.push(Push::Error(format!("cost heatmap: {e}")));
                        return self.shown.clone();
                    }
                }
            }
            return self.cost.clone().unwrap_or_default();
        }
        let view = self.knobs.view;
        let mut rgb = self.shown.clone();
        // The image through the display's tonemap (Film::to_srgb8_with).
        let beauty = (view == View::Beauty).then(|| match &self.denoised {
            Some((f, _)) => f.to_srgb8_with(&self.display()),
            None => self.acc.film(self.height).to_srgb8_with(&self.display()),
        });
        let most = self
            .acc
            .weight
            .iter()
            .copied()
            .fold(0.0f32, f32::max)
            .max(1.0);
        let srgb = |v: f32| (srgb_encode(v) * 255.0 + 0.5) as u8;
        // Depth: bright at the nearest hit, dark at the farthest.
        let (near, far) = match view {
            View::Depth => self.depth_range(),
            _ => (0.0, 1.0),
        };
        for i in 0..n {
            let w = self.acc.weight[i];
            if w <= 0.0 && view != View::Spp {
                continue;
            }
            let m = 1.0 / w.max(1e-20);
            let px: [u8; 3] = match view {
                View::Beauty => {
                    let b = beauty.as_deref().unwrap_or_default();
                    [b[i * 3], b[i * 3 + 1], b[i * 3 + 2]]
                }
                View::Albedo => self.acc.albedo[i].map(|v| srgb(v * m)),
                View::Normal => self.acc.normal[i].map(|v| {
                    let n = v * m;
                    ((n * 0.5 + 0.5).clamp(0.0, 1.0) * 255.0 + 0.5) as u8
                }),
                View::Depth => {
                    let g = if self.acc.hits[i] > 0.0 {
                        let d = self.acc.depth[i] / self.acc.hits[i];
                        1.0 - 0.85 * ((d - near) / (far - near).max(1e-6)).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    [(g * 255.0 + 0.5) as u8; 3]
                }
                View::Spp => false_colour(w / most),
                View::Cost => unreachable!("handled above"),
            };
            rgb[i * 3..i * 3 + 3].copy_from_slice(&px);
        }
        rgb
    }

    /// The nearest and farthest mean first-hit distance over the image.
    fn depth_range(&self) -> (f32, f32) {
        let a = &self.acc;
        a.depth
            .iter()
            .zip(&a.hits)
            .filter(|(_, &h)| h > 0.0)
            .map(|(d, h)| d / h)
            .fold((f32::INFINITY, 0.0f32), |(lo, hi), d| {
                (lo.min(d), hi.max(d))
            })
    }

    /// Hands the current picture and its stats to the encoder.
    fn send_frame(&mut self) {
        let rgb = self.picture();
        if rgb.len() != self.width as usize * self.height as usize * 3 {
            return;
        }
        self.shown.clone_from(&rgb);
        self.last_frame = Instant::now();
        self.slot.put(Job {
            rgb,
            width: self.width,
            height: self.height,
            meta: self.stats(),
        });
    }

    /// The numbers the page shows under the picture.
    fn stats(&self) -> serde_json::Value {
        let secs = self.render_time.as_secs_f64().max(1e-9);
        serde_json::json!({
            "generation": self.generation,
            "spp": self.sweep,
            "sweep_rows": self.row,
            "width": self.width,
            "height": self.height,
            "samples_per_s": if self.samples > 0 { self.samples as f64 / secs } else { 0.0 },
            "mrays_per_s": if self.rays > 0 { self.rays as f64 / secs / 1e6 } else { 0.0 },
            "elapsed_s": self.restarted.elapsed().as_secs_f64(),
            "render_s": self.render_time.as_secs_f64(),
            "view": self.knobs.view,
            "denoised": self.denoised.is_some() && self.knobs.view == View::Beauty,
            "paused": self.paused(),
            "done": self.done(),
        })
    }

    /// Publishes the settings, the camera and the stats (GET /api/state).
    fn publish_state(&self) {
        let c = &self.gs.camera;
        let state = serde_json::json!({
            "device": self.r.device.info.name,
            "scene": self.gs.name,
            "settings": self.knobs,
            "choices": self.shared.choices,
            "camera": {
                "eye": c.eye.to_array(),
                "target": c.target.to_array(),
                "up": c.up.to_array(),
                "yfov_deg": c.yfov.to_degrees(),
            },
            "spp_cap": self.args.spp,
            "stats": self.stats(),
        });
        self.shared.state.send_replace(Arc::new(state.to_string()));
    }

    /// Writes the image so far as `<stem>-NNNN.png` (as shown: denoised
    /// where chosen, tonemapped) and `.exr` (linear) in --output-dir.
    fn save(&mut self) -> anyhow::Result<Vec<String>> {
        let film = match &self.denoised {
            Some((f, _)) => f.clone(),
            None => self.acc.film(self.height),
        };
        let dir = &self.args.output_dir;
        let stem = std::path::Path::new(&self.args.scene)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "render".into());
        let stem = (1..10000)
            .map(|i| format!("{stem}-{i:04}"))
            .find(|s| {
                !dir.join(format!("{s}.png")).exists() && !dir.join(format!("{s}.exr")).exists()
            })
            .ok_or_else(|| anyhow::anyhow!("{} holds 9999 saved images already", dir.display()))?;
        let mut names = Vec::new();
        for ext in ["png", "exr"] {
            let name = format!("{stem}.{ext}");
            let path = dir.join(&name);
            film.write_with(&path, &self.display())?;
            self.shared
                .saved
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push((name.clone(), path));
            names.push(name);
        }
        eprintln!("saved {} ({} spp)", names.join(", "), self.sweep);
        Ok(names)
    }
}
