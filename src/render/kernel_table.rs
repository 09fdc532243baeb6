// The one list of compute kernels. Each row: the `Kernel` variant => the
// SPIR-V constant build.rs writes (crate::shaders), the entry shader under
// shaders/, its preprocessor defines, the pass name (debug label, timestamp
// scope, error reports), a rough rank of its cold compile cost (from
// `vkwave warmup --cold`: prepare starts the longest first) and the
// descriptor layout its bindings follow (bindings::LayoutKind).
//
// build.rs includes this file to compile every row; src/render/pipelines.rs
// includes it to make the Kernel enum. A kernel is added here, and only here.
kernel_table! {
    /// The whole render in one dispatch (megakernel.comp).
    Megakernel => MEGAKERNEL, "megakernel.comp", [], "megakernel", 4, Render;
    /// Wavefront: camera rays into the ray queue.
    WfGenerate => WF_GENERATE, "wavefront/generate.comp", [], "generate", 0, Render;
    /// Wavefront: the indirect dispatch sizes from the queue counts.
    WfArgs => WF_ARGS, "wavefront/args.comp", [], "indirect args", 0, Render;
    /// Wavefront: closest hit of every queued ray.
    WfExtend => WF_EXTEND, "wavefront/extend.comp", [], "extend", 1, Render;
    /// Wavefront: shading; shadow, reflected and refracted rays queued.
    WfShade => WF_SHADE, "wavefront/shade.comp", [], "shade", 3, Render;
    /// WfShade with one global atomic per queued item (the bench's baseline).
    WfShadeNaive => WF_SHADE_NAIVE, "wavefront/shade.comp", [("QUEUE_APPEND_NAIVE", "1")], "shade (naive appends)", 3, Render;
    /// Wavefront: any hit of every queued shadow ray.
    WfShadow => WF_SHADOW, "wavefront/shadow.comp", [], "shadow", 1, Render;
    /// Wavefront: the pass's radiance into the film.
    WfAccumulate => WF_ACCUMULATE, "wavefront/accumulate.comp", [], "accumulate", 0, Render;
    /// Traversal alone: closest hit of a ray set (the bench, --cost).
    TraceClosest => TRACE_CLOSEST, "probe/trace_rays.comp", [("ANY_HIT", "0")], "trace closest", 1, Render;
    /// Traversal alone: any hit of a ray set.
    TraceAny => TRACE_ANY, "probe/trace_rays.comp", [("ANY_HIT", "1")], "trace any", 1, Render;
    /// TraceClosest with the geometric ray-sphere test.
    TraceClosestGeometric => TRACE_CLOSEST_GEOMETRIC, "probe/trace_rays.comp", [("ANY_HIT", "0"), ("SPHERE_GEOMETRIC", "1")], "trace closest (geometric sphere test)", 1, Render;
    /// Reads and writes the stats buffer right after a clear with no
    /// barrier: a hazard for the validation layers to catch (tests).
    MisuseProbe => MISUSE_PROBE, "probe/misuse.comp", [], "misuse probe", 0, Render;
    /// Evaluates and samples the BSDF for given directions (tests).
    BsdfProbe => BSDF_PROBE, "probe/bsdf.comp", [], "bsdf probe", 3, Render;
    /// The GGX albedo tables of the BSDF's energy compensation.
    GgxAlbedo => GGX_ALBEDO, "ggx_albedo.comp", [], "ggx albedo table", 0, Render;
    /// Caustic photons: traced from the lights, stored in the hash grid.
    Photon => PHOTON, "photon.comp", [], PHOTON_PASS, 3, Render;
    /// Adaptive sampling: which pixels go on taking samples.
    Adaptive => ADAPTIVE, "adaptive.comp", [], "adaptive", 0, Render;
    /// Guided upscaling of the illumination.
    Upscale => UPSCALE, "upscale.comp", [], upscale::UPSCALE_PASS, 0, Upscale;
    /// Radiosity: the patch with the most unshot power.
    RadiositySelect => RADIOSITY_SELECT, "radiosity/select.comp", [], radiosity::SELECT_PASS, 0, Render;
    /// Radiosity: one shot of it to every element.
    RadiosityShoot => RADIOSITY_SHOOT, "radiosity/shoot.comp", [], radiosity::SHOOT_PASS, 2, Render;
    /// Denoiser: demodulated illumination and variance.
    DenoisePrepare => DENOISE_PREPARE, "denoise/prepare.comp", [], denoise::PREPARE, 0, Denoise;
    /// Denoiser: the variance prefiltered.
    DenoisePrefilter => DENOISE_PREFILTER, "denoise/prefilter.comp", [], denoise::PREFILTER, 0, Denoise;
    /// Denoiser: one a-trous level.
    DenoiseAtrous => DENOISE_ATROUS, "denoise/atrous.comp", [], denoise::ATROUS, 0, Denoise;
    /// Denoiser: the albedo put back.
    DenoiseFinish => DENOISE_FINISH, "denoise/finish.comp", [], denoise::FINISH, 0, Denoise;
    /// Neural denoiser: the network's input features.
    NeuralInput => NEURAL_INPUT, "denoise/neural_input.comp", [], neural::INPUT, 0, Neural;
    /// Neural denoiser: one 3x3 convolution layer.
    NeuralConv => NEURAL_CONV, "denoise/neural_conv.comp", [], neural::CONV, 0, Neural;
    /// Neural denoiser: 2x2 max-pooling.
    NeuralPool => NEURAL_POOL, "denoise/neural_pool.comp", [], neural::POOL, 0, Neural;
    /// Neural denoiser: the colour from the log illumination.
    NeuralOutput => NEURAL_OUTPUT, "denoise/neural_output.comp", [], neural::OUTPUT, 0, Neural;
}
