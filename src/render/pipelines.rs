//! The kernels (one per shader variant of build.rs) and their compute
//! pipelines: created on first use, or up front and in parallel
//! (Renderer::prepare), with compile progress reported.

use super::*;

/// Makes the Kernel enum of the rows of kernel_table.rs.
macro_rules! kernel_table {
    ($($(#[$doc:meta])* $variant:ident => $spv:ident, $file:literal,
       [$(($k:literal, $v:literal)),*], $name:expr, $weight:literal, $layout:ident;)*) => {
        /// Every compute kernel: one row of src/render/kernel_table.rs each,
        /// which build.rs compiles.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Kernel {
            $($(#[$doc])* $variant,)*
        }

        impl Kernel {
            /// Every kernel, in the table's order.
            pub const ALL: &'static [Kernel] = &[$(Kernel::$variant,)*];

            /// The pass name: debug label, timestamp scope and error reports.
            pub fn name(self) -> &'static str {
                match self {
                    $(Kernel::$variant => $name,)*
                }
            }

            /// The kernel's SPIR-V (build.rs).
            pub fn spirv(self) -> &'static [u8] {
                match self {
                    $(Kernel::$variant => crate::shaders::$spv,)*
                }
            }

            /// The entry shader, under shaders/.
            pub fn source(self) -> &'static str {
                match self {
                    $(Kernel::$variant => $file,)*
                }
            }

            /// The descriptor layout the kernel's bindings follow.
            pub fn layout(self) -> bindings::LayoutKind {
                match self {
                    $(Kernel::$variant => bindings::LayoutKind::$layout,)*
                }
            }

            /// The kernel's workgroup width (its SPIR-V's LocalSize x; 1 if
            /// the module cannot be read, which creating it reports).
            pub fn local_size_x(self) -> u32 {
                ash::util::read_spv(&mut std::io::Cursor::new(self.spirv()))
                    .ok()
                    .and_then(|w| crate::vk::spirv::workgroup_needs(&w))
                    .map_or(1, |n| n.size[0].max(1))
            }

            /// A rough rank of cold compile cost, for starting the longest
            /// compiles first.
            pub(super) fn compile_weight(self) -> u32 {
                match self {
                    $(Kernel::$variant => $weight,)*
                }
            }
        }
    };
}
include!("kernel_table.rs");

/// Renderer::set_compile_hook's callback.
pub(super) type CompileHook = Box<dyn FnMut(&CompileProgress) + Send>;

/// What [`Renderer::prepare`] reports before each pipeline it compiles, and
/// once more when all are done (`done == total`, `variant` the last one).
pub struct CompileProgress {
    /// The pipeline about to be compiled.
    pub variant: Variant,
    /// Pipelines already compiled in this call, and how many it will compile.
    pub done: usize,
    pub total: usize,
    /// Since the call began.
    pub elapsed: Duration,
}

/// Helper threads for compiling `n` pipelines: one per core beyond this
/// thread's (VKWAVE_COMPILE_THREADS caps the whole count, 1 turns helpers
/// off), none when the driver's shader cache, which carries their work
/// back, is switched off.
pub(super) fn compile_helpers(n: usize) -> usize {
    let cache_off = ["MESA_SHADER_CACHE_DISABLE", "MESA_DISK_CACHE_DISABLE"]
        .iter()
        .any(|v| std::env::var(v).is_ok_and(|x| x == "1" || x.eq_ignore_ascii_case("true")));
    if cache_off || n < 2 {
        return 0;
    }
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let threads = std::env::var("VKWAVE_COMPILE_THREADS")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(cores)
        .clamp(1, 8);
    threads.min(n) - 1
}

/// The most storage buffers one kernel binds: each pipeline's layout holds
/// the bindings its SPIR-V declares and no others (vk::spirv), so this is
/// what a device must allow per stage.
pub fn required_storage_buffers() -> u32 {
    static N: std::sync::OnceLock<u32> = std::sync::OnceLock::new();
    *N.get_or_init(|| {
        Kernel::ALL
            .iter()
            .map(|k| {
                let words =
                    ash::util::read_spv(&mut std::io::Cursor::new(k.spirv())).unwrap_or_default();
                crate::vk::spirv::buffer_bindings(&words)
                    .unwrap_or_default()
                    .iter()
                    .filter(|(_, ty)| *ty == ash::vk::DescriptorType::STORAGE_BUFFER)
                    .count() as u32
            })
            .max()
            .unwrap_or(0)
    })
}

/// How long one pipeline's compile (its warm-up dispatch) may take before it
/// fails as stuck. Cold compiles on lavapipe take up to seconds per kernel;
/// this is far past any of them, and shorter than a CI run.
pub const COMPILE_TIMEOUT: Duration = Duration::from_secs(20 * 60);

impl Renderer {
    /// Creates the kernel's pipeline for scenes with `features` if this
    /// renderer has not yet (lavapipe compiles it through LLVM here, so only
    /// once per process).
    ///
    /// Mesa 25's lavapipe compiles a compute shader to machine code at its
    /// first dispatch, not at pipeline creation (seconds for the path
    /// tracer's kernels without a warm shader cache), which would land in the
    /// first sample pass's GPU time and eat a `--time` budget. So each new
    /// pipeline is dispatched once, with no workgroups, here; its
    /// `create_time` includes that.
    pub fn ensure(&mut self, kernel: Kernel, features: SceneFeatures) -> Result<&ComputePipeline> {
        if !self.pipelines.contains_key(&(kernel, features)) {
            let words = frozen_module(kernel, features)?;
            let key = (kernel, module_hash(&words));
            // Another variant froze to the same module: the constants that
            // tell them apart are ones this kernel does not read.
            if let Some(p) = self.modules.get(&key) {
                let p = Arc::clone(p);
                self.pipelines.insert((kernel, features), p);
                return Ok(&*self.pipelines[&(kernel, features)]);
            }
            let mut p = ComputePipeline::new(
                &self.device,
                kernel.name(),
                &words,
                kernel.layout().push_bytes() as u32,
            )?;
            let start = Instant::now();
            let frame = self.frame_buffer(&GpuFrame::default())?;
            let set = match kernel.layout() {
                bindings::LayoutKind::Render => self.set_with(&[(Binding::Frame, &frame)])?,
                other => self.set_in(other, &[])?,
            };
            // The driver compiles here, which is not a stuck shader: the
            // submission gets the compile limit, not the pass timeout.
            let pass_timeout = self.ctx.timeout;
            self.ctx.timeout = pass_timeout.max(COMPILE_TIMEOUT);
            let mut rec = self.ctx.record()?;
            rec.dispatch(
                "pipeline warm-up",
                &p,
                &set,
                &vec![0u8; kernel.layout().push_bytes()],
                [0, 0, 0],
            );
            let waited = rec.submit_and_wait();
            self.ctx.timeout = pass_timeout;
            waited?;
            p.create_time += start.elapsed();
            self.created.push((kernel, features, p.create_time));
            log_pipeline(kernel, features, p.create_time);
            let p = Arc::new(p);
            self.modules.insert(key, Arc::clone(&p));
            self.pipelines.insert((kernel, features), p);
        }
        Ok(&*self.pipelines[&(kernel, features)])
    }

    /// Whether the pipeline of `kernel` for `features` exists already.
    pub fn has_pipeline(&self, kernel: Kernel, features: SceneFeatures) -> bool {
        self.pipelines.contains_key(&(kernel, features))
    }

    /// Calls `hook` before each pipeline that [`Renderer::prepare`] compiles.
    pub fn set_compile_hook(&mut self, hook: impl FnMut(&CompileProgress) + Send + 'static) {
        self.compile_hook = Some(Box::new(hook));
    }

    /// Creates every pipeline of `list` that does not exist yet, telling the
    /// compile hook before each one.
    ///
    /// Lavapipe compiles a pipeline through LLVM on its device's one queue
    /// thread, one at a time. With two or more to make and cores to spare,
    /// helper threads open devices of their own on the same physical
    /// device and compile from the same work list (largest kernels first);
    /// the driver's disk shader cache carries what they compiled to this
    /// device, whose own creation of those pipelines is then a cache hit.
    /// Helpers only ever save time: one that fails leaves its share to
    /// this thread.
    pub fn prepare(&mut self, list: &[Variant]) -> Result<()> {
        // One of each module: variants that freeze to the same words share
        // a pipeline (ensure), so compiling both would compile it twice.
        let mut todo: Vec<Variant> = Vec::new();
        let mut keys = std::collections::HashSet::new();
        for &(k, f) in list {
            if self.has_pipeline(k, f) {
                continue;
            }
            let key = (k, module_hash(&frozen_module(k, f)?));
            if self.modules.contains_key(&key) {
                self.ensure(k, f)?;
            } else if keys.insert(key) {
                todo.push((k, f));
            }
        }
        if todo.is_empty() {
            return Ok(());
        }
        // Longest first, so the last one to finish is short.
        todo.sort_by_key(|(k, _)| std::cmp::Reverse(k.compile_weight()));
        let start = Instant::now();
        let total = todo.len();
        let hook = std::sync::Mutex::new(self.compile_hook.take());
        let tell = |variant: Variant, done: usize| {
            if let Some(h) = hook.lock().unwrap_or_else(|e| e.into_inner()).as_mut() {
                h(&CompileProgress {
                    variant,
                    done,
                    total,
                    elapsed: start.elapsed(),
                });
            }
        };
        let next = std::sync::atomic::AtomicUsize::new(0);
        let take = || {
            let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            todo.get(i).map(|&v| (i, v))
        };
        let helpers = compile_helpers(total);
        let device_index = self.device.info.index;
        let result = std::thread::scope(|scope| {
            for _ in 0..helpers {
                scope.spawn(|| {
                    let options = crate::vk::instance::InstanceOptions {
                        validation: false,
                        echo_messages: false,
                    };
                    let Ok(mut helper) = open(Some(&device_index.to_string()), options) else {
                        return;
                    };
                    while let Some((i, v)) = take() {
                        tell(v, i);
                        if helper.ensure(v.0, v.1).is_err() {
                            return;
                        }
                    }
                });
            }
            while let Some((i, v)) = take() {
                tell(v, i);
                self.ensure(v.0, v.1)?;
            }
            Ok::<(), Error>(())
        });
        // The helpers' share, from the disk cache now that they are closed,
        // and the variants that share their module with one of `todo`.
        let finished = result.and_then(|()| {
            todo.iter()
                .chain(list)
                .try_for_each(|&(k, f)| self.ensure(k, f).map(|_| ()))
        });
        if finished.is_ok() {
            tell(todo[total - 1], total);
        }
        self.compile_hook = hook.into_inner().unwrap_or_else(|e| e.into_inner());
        finished
    }

    /// Every pipeline created so far, in order, with its creation time
    /// (driver compile, first dispatch included).
    pub fn created_pipelines(&self) -> &[(Kernel, SceneFeatures, Duration)] {
        &self.created
    }
}

/// With `VKWAVE_PIPELINE_LOG=FILE`, appends one line per pipeline created
/// (process id, kernel, variant, seconds, thread name; tab-separated): what
/// a whole test run compiles, summed across its processes, and which test
/// asked (libtest names each test's thread after it; docs/cold-start.md).
/// A diagnostic: a file that cannot be written is said once, not an error.
fn log_pipeline(kernel: Kernel, features: SceneFeatures, time: Duration) {
    use std::io::Write as _;
    static FAILED: std::sync::Once = std::sync::Once::new();
    let Some(path) = std::env::var_os("VKWAVE_PIPELINE_LOG") else {
        return;
    };
    let line = format!(
        "{}\t{}\t{features}\t{:.3}\t{}\n",
        std::process::id(),
        kernel.name(),
        time.as_secs_f64(),
        std::thread::current().name().unwrap_or("-")
    );
    let written = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .and_then(|mut f| f.write_all(line.as_bytes()));
    if let Err(e) = written {
        FAILED.call_once(|| {
            eprintln!(
                "warning: VKWAVE_PIPELINE_LOG {}: {e}",
                std::path::Path::new(&path).display()
            )
        });
    }
}

/// A pipeline made by [`Renderer::ensure`] (a free function, so that it can
/// borrow the pipelines while the command context records).
pub(super) fn pipe(
    pipelines: &Pipelines,
    kernel: Kernel,
    features: SceneFeatures,
) -> &ComputePipeline {
    pipelines
        .get(&(kernel, features))
        .expect("pipeline created by ensure()")
        .as_ref()
}

/// The module a pipeline of `kernel` for `features` is made from: the
/// kernel's SPIR-V with the variant's constants frozen in, and those the
/// kernel does not read left out (vk::spirv).
pub fn frozen_module(kernel: Kernel, features: SceneFeatures) -> Result<Vec<u32>> {
    let name = kernel.name();
    let words = ash::util::read_spv(&mut std::io::Cursor::new(kernel.spirv()))
        .map_err(|e| Error::Invalid(format!("SPIR-V of '{name}' is malformed: {e}")))?;
    crate::vk::spirv::freeze_specialization(&words, &features.constants())
        .map_err(|e| Error::Invalid(format!("SPIR-V of '{name}': {e}")))
}

/// 128 bits of the module's words (two SipHash passes under different
/// prefixes): the key under which variants share a pipeline.
pub(super) fn module_hash(words: &[u32]) -> (u64, u64) {
    use std::hash::{Hash, Hasher};
    let pass = |prefix: u64| {
        let mut h = std::collections::hash_map::DefaultHasher::new();
        prefix.hash(&mut h);
        words.hash(&mut h);
        h.finish()
    };
    (pass(0x766b_7761_7665), pass(0x6d6f_6475_6c65))
}
