//! The neural denoiser: a small U-Net (docs/denoising.md, "The network")
//! trained on vkwave's own renders by `tests/denoiser/train.py`, run in
//! vkwave's compute shaders (`shaders/denoise/neural_*.comp`), one dispatch
//! per layer. Its input features per pixel are the log of the colour
//! divided by the albedo, the albedo, the shading normal, the log of the
//! pixel mean's standard deviation over the albedo's luminance, and the
//! emitter fraction; its output is the log illumination, which times the
//! albedo is the colour. Pixels that see an emitter or only the environment
//! keep their radiance, as with the a-trous filter.
//!
//! The same network runs on the CPU here ([`Network::denoise_cpu`]), the
//! reference the shaders are checked against (tests/neural.rs).

use super::*;

/// The neural denoiser's passes.
pub(super) const INPUT: &str = "neural input";
pub(super) const CONV: &str = "neural conv";
pub(super) const POOL: &str = "neural pool";
pub(super) const OUTPUT: &str = "neural output";
/// Every neural denoiser pass name.
pub const NEURAL_PASSES: [&str; 4] = [INPUT, CONV, POOL, OUTPUT];

/// Input features per pixel.
pub const FEATURES: usize = 11;
/// Channels at full, 1/2, 1/4 and 1/8 resolution.
pub const LEVELS: [usize; 4] = [16, 32, 48, 64];
/// The smallest albedo the colour is divided by.
pub const MIN_ALBEDO: f32 = 0.02;
/// Output channels per shader invocation (neural.glsl: NN_BLOCK): each
/// layer's are padded to a multiple of it in the device's weight buffer.
const BLOCK: usize = 8;

/// The trained weights (tests/denoiser/train.py: write_weights).
const BUILTIN_WEIGHTS: &[u8] = include_bytes!("../../shaders/denoise/unet.vkwn");

/// (inputs, outputs) of each 3x3 convolution, in the weight file's order:
/// two per encoder level and the bottleneck, two per decoder level but one
/// at full resolution, and the output layer.
pub fn architecture() -> Vec<(usize, usize)> {
    let [c0, c1, c2, c3] = LEVELS;
    vec![
        (FEATURES, c0),
        (c0, c0),
        (c0, c1),
        (c1, c1),
        (c1, c2),
        (c2, c2),
        (c2, c3),
        (c3, c3),
        (c2 + c3, c2),
        (c2, c2),
        (c1 + c2, c1),
        (c1, c1),
        (c0 + c1, c0),
        (c0, 3),
    ]
}

/// One 3x3 convolution: weights (out, in, 3, 3) and biases (out).
#[derive(Clone, Debug)]
pub struct Conv {
    pub inputs: usize,
    pub outputs: usize,
    pub weights: Vec<f32>,
    pub bias: Vec<f32>,
}

/// The U-Net's weights.
#[derive(Clone, Debug)]
pub struct Network {
    pub convs: Vec<Conv>,
}

/// A planar tensor: `channels` images of `width` x `height`.
#[derive(Clone, Debug, PartialEq)]
pub struct Tensor {
    pub channels: usize,
    pub width: usize,
    pub height: usize,
    pub data: Vec<f32>,
}

impl Tensor {
    fn zeros(channels: usize, width: usize, height: usize) -> Tensor {
        Tensor {
            channels,
            width,
            height,
            data: vec![0.0; channels * width * height],
        }
    }

    fn at(&self, c: usize, x: usize, y: usize) -> f32 {
        self.data[(c * self.height + y) * self.width + x]
    }
}

fn luminance(c: [f32; 3]) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

/// Whether pixel `i` goes through the network (neural.glsl: nn_filtered).
fn filtered(film: &Film, aovs: &Aovs, i: usize) -> bool {
    film.pixels[i][3] > 0.0 && aovs.coverage[i] > 0.0 && aovs.emitter[i] <= 0.0
}

impl Network {
    /// The network vkwave ships (shaders/denoise/unet.vkwn).
    pub fn builtin() -> Result<Network> {
        Network::parse(BUILTIN_WEIGHTS, "the built-in weights")
    }

    /// [`Network::builtin`], read once.
    pub fn shared() -> Result<&'static Network> {
        static NET: std::sync::OnceLock<std::result::Result<Network, String>> =
            std::sync::OnceLock::new();
        NET.get_or_init(|| Network::parse_message(BUILTIN_WEIGHTS, "the built-in weights"))
            .as_ref()
            .map_err(|e| Error::Invalid(e.clone()))
    }

    /// Reads a weight file: b"VKWN", u32 version 1, u32 layer count, then
    /// per layer u32 inputs, u32 outputs, u32 kernel size (3), f32 weights
    /// (out, in, ky, kx) and f32 biases, little-endian. The layers must be
    /// [`architecture`]'s.
    pub fn parse(bytes: &[u8], what: &str) -> Result<Network> {
        Network::parse_message(bytes, what).map_err(Error::Invalid)
    }

    /// [`Network::parse`] with its error as a message.
    fn parse_message(bytes: &[u8], what: &str) -> std::result::Result<Network, String> {
        let bad = |m: String| format!("{what}: {m}");
        let mut at = 0usize;
        let u32_at = |at: &mut usize| -> std::result::Result<u32, String> {
            let b = bytes
                .get(*at..*at + 4)
                .ok_or_else(|| bad(format!("ends at byte {}", *at)))?;
            *at += 4;
            Ok(u32::from_le_bytes(b.try_into().unwrap()))
        };
        if bytes.get(0..4) != Some(b"VKWN") {
            return Err(bad("not a vkwave weight file (no VKWN magic)".into()));
        }
        at += 4;
        let version = u32_at(&mut at)?;
        if version != 1 {
            return Err(bad(format!("version {version} (this build reads 1)")));
        }
        let arch = architecture();
        let count = u32_at(&mut at)? as usize;
        if count != arch.len() {
            return Err(bad(format!(
                "{count} layers, the network has {}",
                arch.len()
            )));
        }
        let mut convs = Vec::new();
        for (l, &(ci, co)) in arch.iter().enumerate() {
            let (i, o, k) = (
                u32_at(&mut at)? as usize,
                u32_at(&mut at)? as usize,
                u32_at(&mut at)?,
            );
            if (i, o, k) != (ci, co, 3) {
                return Err(bad(format!(
                    "layer {l} is {i} -> {o} channels, kernel {k}; the network's is {ci} -> {co}, kernel 3"
                )));
            }
            let n = co * ci * 9 + co;
            let raw = bytes
                .get(at..at + 4 * n)
                .ok_or_else(|| bad(format!("layer {l}'s weights end past the file")))?;
            at += 4 * n;
            let v: Vec<f32> = raw
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
                .collect();
            if let Some(j) = v.iter().position(|x| !x.is_finite()) {
                return Err(bad(format!("layer {l} weight {j} is {}", v[j])));
            }
            convs.push(Conv {
                inputs: ci,
                outputs: co,
                weights: v[..co * ci * 9].to_vec(),
                bias: v[co * ci * 9..].to_vec(),
            });
        }
        if at != bytes.len() {
            return Err(bad(format!(
                "{} bytes after the last layer",
                bytes.len() - at
            )));
        }
        Ok(Network { convs })
    }

    /// Every layer's weights as the shader reads them (neural_conv.comp),
    /// and where each (layer, output block, input chunk) starts, in floats.
    /// A layer's inputs are chunks of BLOCK channels, each from one source
    /// (A's, then B's); per output block: its BLOCK biases, then per chunk
    /// the weights in (chunk channel, tap, output within the block) order.
    /// Channels and outputs past the layer's are zero.
    fn device_weights(&self, splits: &[usize]) -> (Vec<f32>, Vec<Vec<Vec<u32>>>) {
        let mut all = Vec::new();
        let mut offsets = Vec::new();
        for (c, &split) in self.convs.iter().zip(splits) {
            // Each chunk's first input channel in the layer's numbering,
            // and the channels it has.
            let mut chunks = Vec::new();
            for (start, count) in [(0, split), (split, c.inputs - split)] {
                for k in (0..count).step_by(BLOCK) {
                    chunks.push((start + k, (count - k).min(BLOCK)));
                }
            }
            let mut layer = Vec::new();
            for b in 0..c.outputs.div_ceil(BLOCK) {
                for o in 0..BLOCK {
                    let out = b * BLOCK + o;
                    all.push(if out < c.outputs { c.bias[out] } else { 0.0 });
                }
                let mut block = Vec::new();
                for &(first, count) in &chunks {
                    block.push(all.len() as u32);
                    for j in 0..BLOCK {
                        for t in 0..9 {
                            for o in 0..BLOCK {
                                let out = b * BLOCK + o;
                                all.push(if out < c.outputs && j < count {
                                    c.weights[(out * c.inputs + first + j) * 9 + t]
                                } else {
                                    0.0
                                });
                            }
                        }
                    }
                }
                layer.push(block);
            }
            offsets.push(layer);
        }
        (all, offsets)
    }

    /// The input features of a render (neural_input.comp).
    pub fn features(film: &Film, aovs: &Aovs) -> Tensor {
        let (w, h) = (film.width as usize, film.height as usize);
        let n = w * h;
        let mut t = Tensor::zeros(FEATURES, w, h);
        for i in 0..n {
            let c = film.pixels[i];
            let a = aovs.albedo[i];
            let nrm = aovs.normal[i];
            let m = aovs.moments[i];
            let var = (m[1] - m[0] * m[0]).max(0.0);
            let la = luminance(a).max(MIN_ALBEDO);
            let noise = (1.0 + (var / c[3].max(1.0)).sqrt() / la).ln();
            let f = [
                (1.0 + c[0].max(0.0) / a[0].max(MIN_ALBEDO)).ln(),
                (1.0 + c[1].max(0.0) / a[1].max(MIN_ALBEDO)).ln(),
                (1.0 + c[2].max(0.0) / a[2].max(MIN_ALBEDO)).ln(),
                a[0],
                a[1],
                a[2],
                nrm[0],
                nrm[1],
                nrm[2],
                noise,
                aovs.emitter[i],
            ];
            for (k, v) in f.into_iter().enumerate() {
                t.data[k * n + i] = v;
            }
        }
        t
    }

    /// Layer `l` over [a, b upsampled x2] (b: None for one input).
    fn conv(&self, l: usize, a: &Tensor, b: Option<&Tensor>, relu: bool) -> Tensor {
        let c = &self.convs[l];
        let (w, h) = (a.width, a.height);
        let mut out = Tensor::zeros(c.outputs, w, h);
        let cb = b.map_or(0, |b| b.channels);
        assert_eq!(a.channels + cb, c.inputs);
        for o in 0..c.outputs {
            for y in 0..h {
                for x in 0..w {
                    let mut acc = c.bias[o];
                    for ci in 0..c.inputs {
                        for t in 0..9 {
                            let (qx, qy) = (x as i64 + t % 3 - 1, y as i64 + t / 3 - 1);
                            if qx < 0 || qy < 0 || qx >= w as i64 || qy >= h as i64 {
                                continue;
                            }
                            let (qx, qy) = (qx as usize, qy as usize);
                            let v = if ci < a.channels {
                                a.at(ci, qx, qy)
                            } else {
                                b.unwrap().at(ci - a.channels, qx / 2, qy / 2)
                            };
                            acc += v * c.weights[(o * c.inputs + ci) * 9 + t as usize];
                        }
                    }
                    out.data[(o * h + y) * w + x] = if relu { acc.max(0.0) } else { acc };
                }
            }
        }
        out
    }

    /// The network's log illumination (before the residual) of `features`.
    pub fn forward(&self, x: &Tensor) -> Tensor {
        let s0 = self.conv(1, &self.conv(0, x, None, true), None, true);
        let s1 = self.conv(3, &self.conv(2, &pool(&s0), None, true), None, true);
        let s2 = self.conv(5, &self.conv(4, &pool(&s1), None, true), None, true);
        let b = self.conv(7, &self.conv(6, &pool(&s2), None, true), None, true);
        let d2 = self.conv(9, &self.conv(8, &s2, Some(&b), true), None, true);
        let d1 = self.conv(11, &self.conv(10, &s1, Some(&d2), true), None, true);
        let d0 = self.conv(12, &s0, Some(&d1), true);
        self.conv(13, &d0, None, false)
    }

    /// Denoises `film` on the CPU: the reference of [`Renderer::denoise`]
    /// with [`DenoiseMethod::Neural`] (slow: for tests on small images).
    pub fn denoise_cpu(&self, film: &Film, aovs: &Aovs) -> Film {
        let x = Network::features(film, aovs);
        let y = self.forward(&x);
        let n = film.pixels.len();
        let mut out = film.clone();
        for i in 0..n {
            if !filtered(film, aovs, i) {
                continue;
            }
            for (k, a) in aovs.albedo[i].iter().enumerate() {
                let v = y.data[k * n + i] + x.data[k * n + i];
                out.pixels[i][k] = (v.max(0.0).exp() - 1.0) * a.max(MIN_ALBEDO);
            }
        }
        out
    }
}

/// 2x2 max-pooling, the output's size rounded up (neural_pool.comp).
fn pool(t: &Tensor) -> Tensor {
    let (w, h) = (t.width.div_ceil(2), t.height.div_ceil(2));
    let mut out = Tensor::zeros(t.channels, w, h);
    for c in 0..t.channels {
        for y in 0..h {
            for x in 0..w {
                let (x0, y0) = (2 * x, 2 * y);
                let (x1, y1) = ((x0 + 1).min(t.width - 1), (y0 + 1).min(t.height - 1));
                let m = t
                    .at(c, x0, y0)
                    .max(t.at(c, x1, y0))
                    .max(t.at(c, x0, y1))
                    .max(t.at(c, x1, y1));
                out.data[(c * h + y) * w + x] = m;
            }
        }
    }
    out
}

/// One tensor on the device, and its size.
struct DeviceTensor {
    buffer: Buffer,
    channels: u32,
    width: u32,
    height: u32,
}

impl Renderer {
    /// Denoises `film` with the neural network (see the module), on the
    /// device.
    pub(super) fn denoise_neural(&mut self, film: &Film, aovs: &Aovs) -> Result<Denoised> {
        let net = Network::shared()?;
        let (w, h) = (film.width, film.height);
        let n = w as usize * h as usize;
        let levels: Vec<(u32, u32)> = (0..4)
            .map(|l| (w.div_ceil(1 << l), h.div_ceil(1 << l)))
            .collect();
        let widest = LEVELS.iter().copied().max().unwrap() as u64;
        let limit = self.device.info.max_buffer_bytes();
        let largest = (levels[0].0 as u64 * levels[0].1 as u64 * 4 * LEVELS[0] as u64)
            .max(levels[3].0 as u64 * levels[3].1 as u64 * 4 * widest);
        if largest > limit {
            return Err(Error::OverLimits(format!(
                "the neural denoiser on a {w}x{h} image needs {} MiB per buffer, over the device's {} MiB",
                largest >> 20,
                limit >> 20
            )));
        }
        for k in NEURAL_KERNELS {
            self.ensure(k, SceneFeatures::default())?;
        }
        let [color_in, albedo_in, normal_in, moments_in] =
            self.upload_denoise_inputs("neural", film, aovs)?;
        // Where each layer's B starts in its inputs (0: one source).
        let splits: Vec<usize> = architecture()
            .iter()
            .enumerate()
            .map(|(l, &(i, _))| match l {
                8 => LEVELS[2],
                10 => LEVELS[1],
                12 => LEVELS[0],
                _ => i,
            })
            .collect();
        let (weights, offsets) = net.device_weights(&splits);
        let weights = self
            .ctx
            .upload("neural weights", bytemuck::cast_slice(&weights))?;

        let color_out = self.storage("neural output", n as u64 * 16)?;
        let tensor =
            |r: &Renderer, name: &str, channels: usize, level: usize| -> Result<DeviceTensor> {
                let (tw, th) = levels[level];
                Ok(DeviceTensor {
                    buffer: r.storage(name, channels as u64 * tw as u64 * th as u64 * 4)?,
                    channels: channels as u32,
                    width: tw,
                    height: th,
                })
            };
        let [c0, c1, c2, c3] = LEVELS;
        let x = tensor(self, "neural features", FEATURES, 0)?;
        let t0 = tensor(self, "neural level 0 a", c0, 0)?;
        let s0 = tensor(self, "neural level 0 skip", c0, 0)?;
        let p1 = tensor(self, "neural level 1 pooled", c0, 1)?;
        let t1 = tensor(self, "neural level 1 a", c1, 1)?;
        let s1 = tensor(self, "neural level 1 skip", c1, 1)?;
        let p2 = tensor(self, "neural level 2 pooled", c1, 2)?;
        let t2 = tensor(self, "neural level 2 a", c2, 2)?;
        let s2 = tensor(self, "neural level 2 skip", c2, 2)?;
        let p3 = tensor(self, "neural level 3 pooled", c2, 3)?;
        let t3 = tensor(self, "neural level 3 a", c3, 3)?;
        let b3 = tensor(self, "neural level 3 b", c3, 3)?;
        let d2 = tensor(self, "neural decoder 2", c2, 2)?;
        let d1 = tensor(self, "neural decoder 1", c1, 1)?;
        let y = tensor(self, "neural log illumination", 3, 0)?;
        use bindings::NeuralBinding as B;
        let set = self.set_in(
            bindings::LayoutKind::Neural,
            &[
                (B::ColorIn as u32, &color_in),
                (B::AlbedoIn as u32, &albedo_in),
                (B::NormalIn as u32, &normal_in),
                (B::MomentsIn as u32, &moments_in),
                (B::ColorOut as u32, &color_out),
            ],
        )?;
        // Each step: a convolution (layer, A, B, output, ReLU) or a pool.
        enum Step<'a> {
            Conv(
                usize,
                &'a DeviceTensor,
                Option<&'a DeviceTensor>,
                &'a DeviceTensor,
                bool,
            ),
            Pool(&'a DeviceTensor, &'a DeviceTensor),
        }
        // t0 is free once s0 is made; the full-resolution decoder reuses it.
        let steps = [
            Step::Conv(0, &x, None, &t0, true),
            Step::Conv(1, &t0, None, &s0, true),
            Step::Pool(&s0, &p1),
            Step::Conv(2, &p1, None, &t1, true),
            Step::Conv(3, &t1, None, &s1, true),
            Step::Pool(&s1, &p2),
            Step::Conv(4, &p2, None, &t2, true),
            Step::Conv(5, &t2, None, &s2, true),
            Step::Pool(&s2, &p3),
            Step::Conv(6, &p3, None, &t3, true),
            Step::Conv(7, &t3, None, &b3, true),
            Step::Conv(8, &s2, Some(&b3), &t2, true),
            Step::Conv(9, &t2, None, &d2, true),
            Step::Conv(10, &s1, Some(&d2), &t1, true),
            Step::Conv(11, &t1, None, &d1, true),
            Step::Conv(12, &s0, Some(&d1), &t0, true),
            Step::Conv(13, &t0, None, &y, false),
        ];
        let addr = |t: &DeviceTensor| -> [u32; 2] {
            let a = t.buffer.device_address();
            [a as u32, (a >> 32) as u32]
        };
        let size = |t: &DeviceTensor| t.width | t.height << 16;
        let wa = weights.device_address();
        let addr_weights = [wa as u32, (wa >> 32) as u32];
        let groups = |t: &DeviceTensor, z: u32| [t.width.div_ceil(16), t.height.div_ceil(4), z];
        let f = SceneFeatures::default();
        let mut rec = self.ctx.record()?;
        let input = GpuNeuralPush {
            size: size(&x),
            addr_out: addr(&x),
            ..Default::default()
        };
        rec.dispatch(
            INPUT,
            pipe(&self.pipelines, Kernel::NeuralInput, f),
            &set,
            bytemuck::bytes_of(&input),
            groups(&x, 1),
        );
        for s in &steps {
            match *s {
                Step::Conv(l, a, b, out, relu) => {
                    // Per output block, the chunks of A then of B, each
                    // adding to what the earlier ones wrote.
                    for (block, chunks) in offsets[l].iter().enumerate() {
                        let sources = (0..a.channels).step_by(BLOCK).map(|k| (a, k)).chain(
                            b.into_iter()
                                .flat_map(|b| (0..b.channels).step_by(BLOCK).map(move |k| (b, k))),
                        );
                        for (k, ((src, first), &offset)) in sources.zip(chunks).enumerate() {
                            let mut flags = 0;
                            if src.width != out.width {
                                flags |= NEURAL_UPSAMPLE;
                            }
                            if k == 0 {
                                flags |= NEURAL_FIRST;
                            }
                            if relu && k + 1 == chunks.len() {
                                flags |= NEURAL_RELU;
                            }
                            let push = GpuNeuralPush {
                                size: size(out),
                                src_size: size(src),
                                src_channels: src.channels,
                                src_first: first,
                                out_first: (block * BLOCK) as u32,
                                out_flags: out.channels | flags << 16,
                                weight_offset: offset,
                                addr_src: addr(src),
                                addr_out: addr(out),
                                addr_weights,
                                ..Default::default()
                            };
                            rec.compute_barrier();
                            rec.dispatch(
                                CONV,
                                pipe(&self.pipelines, Kernel::NeuralConv, f),
                                &set,
                                bytemuck::bytes_of(&push),
                                groups(out, 1),
                            );
                        }
                    }
                }
                Step::Pool(a, out) => {
                    let push = GpuNeuralPush {
                        size: size(out),
                        src_size: size(a),
                        src_channels: a.channels,
                        addr_src: addr(a),
                        addr_out: addr(out),
                        ..Default::default()
                    };
                    rec.compute_barrier();
                    rec.dispatch(
                        POOL,
                        pipe(&self.pipelines, Kernel::NeuralPool, f),
                        &set,
                        bytemuck::bytes_of(&push),
                        groups(out, a.channels),
                    );
                }
            }
        }
        rec.compute_barrier();
        let output = GpuNeuralPush {
            size: size(&x),
            addr_src: addr(&y),
            addr_aux: addr(&x),
            ..Default::default()
        };
        rec.dispatch(
            OUTPUT,
            pipe(&self.pipelines, Kernel::NeuralOutput, f),
            &set,
            bytemuck::bytes_of(&output),
            groups(&x, 1),
        );
        let pass_times = rec.submit_and_wait()?;
        self.download_denoised(&color_out, w, h, pass_times)
    }
}
