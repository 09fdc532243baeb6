//! Shared test support: one validated Vulkan renderer per test process (lavapipe
//! compiles each pipeline through LLVM once, so sharing keeps the suite fast),
//! handed out one test at a time so every validation message is attributed to
//! the test that caused it.

#![allow(dead_code)]

pub mod gltf_builder;

use std::sync::{Mutex, MutexGuard, OnceLock};
use vkwave::render::Renderer;
use vkwave::vk::instance::InstanceOptions;

static GPU: OnceLock<Mutex<Renderer>> = OnceLock::new();

fn renderer() -> &'static Mutex<Renderer> {
    GPU.get_or_init(|| {
        let options = InstanceOptions {
            validation: true,
            echo_messages: false,
        };
        match vkwave::render::open(None, options) {
            Ok(mut r) => {
                // A shader stuck in a loop fails its test, naming the pass.
                r.set_timeout(std::time::Duration::from_secs(120));
                Mutex::new(r)
            }
            Err(e) => panic!(
                "GPU tests need a Vulkan device and the validation layers: {e}\n\
                 (hint: {})",
                vkwave::error::INSTALL_HINT
            ),
        }
    })
}

/// The shared renderer, locked for one test.
pub struct Gpu {
    guard: MutexGuard<'static, Renderer>,
}

impl std::ops::Deref for Gpu {
    type Target = Renderer;
    fn deref(&self) -> &Renderer {
        &self.guard
    }
}

impl std::ops::DerefMut for Gpu {
    fn deref_mut(&mut self) -> &mut Renderer {
        &mut self.guard
    }
}

/// Runs `f` with the shared renderer, then fails if the validation layers
/// reported anything while it ran.
pub fn with_gpu<T>(f: impl FnOnce(&mut Gpu) -> T) -> T {
    let m = renderer();
    let guard = m.lock().unwrap_or_else(|e| e.into_inner());
    let mut gpu = Gpu { guard };
    // Drop what an earlier, panicked test may have left.
    let stale = gpu.device.instance.sink().take();
    drop(stale);
    let out = f(&mut gpu);
    let messages = gpu.device.instance.sink().take();
    if !messages.is_empty() {
        let text: Vec<String> = messages.iter().map(|m| m.to_string()).collect();
        panic!(
            "{} validation message(s):\n{}",
            messages.len(),
            text.join("\n")
        );
    }
    out
}

/// A small deterministic random source for test inputs.
pub fn rng(seed: u64) -> rand::rngs::StdRng {
    use rand::SeedableRng;
    rand::rngs::StdRng::seed_from_u64(seed)
}

/// A point with each coordinate uniform in [-half, half).
pub fn random_vec3(r: &mut rand::rngs::StdRng, half: f32) -> glam::Vec3 {
    use rand::Rng;
    let x = r.random_range(-half..half);
    let y = r.random_range(-half..half);
    let z = r.random_range(-half..half);
    glam::Vec3::new(x, y, z)
}

/// The unbounded ray from `origin` towards `target` (unit direction).
pub fn ray_towards(origin: glam::Vec3, target: glam::Vec3) -> vkwave::gpu_types::GpuRay {
    vkwave::gpu_types::GpuRay {
        origin: origin.to_array(),
        tmin: 0.0,
        dir: (target - origin).normalize().to_array(),
        tmax: 1e30,
    }
}

/// Uploads `scene` and renders it with `opts` on the shared renderer.
pub fn render(
    scene: &vkwave::scene::Scene,
    opts: &vkwave::render::RenderOptions,
) -> vkwave::render::RenderReport {
    with_gpu(|gpu| {
        let gs = gpu.upload(scene).unwrap();
        gpu.render(&gs, opts, &mut |_| {}).unwrap()
    })
}
