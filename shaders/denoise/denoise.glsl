// The denoiser's buffers and helpers (src/render/denoise.rs): an edge-avoiding
// a-trous wavelet filter (Dammertz et al. 2010) with the spatial weights of
// SVGF (Schied et al. 2017), over the whole image. Every buffer holds one
// vec4 per pixel, row-major, top row first, in the denoiser's own
// descriptor layout (Rust: bindings::DenoiseBinding, the same numbers).
#ifndef VKWAVE_DENOISE_GLSL
#define VKWAVE_DENOISE_GLSL

// Inputs: mean radiance and sample count; the AOVs (film.rs: Aovs).
layout(set = 0, binding = 0, std430) readonly buffer ColorIn { vec4 color_in[]; };
layout(set = 0, binding = 1, std430) readonly buffer AlbedoIn { vec4 albedo_in[]; };   // albedo, depth
layout(set = 0, binding = 2, std430) readonly buffer NormalIn { vec4 normal_in[]; };   // normal, coverage
layout(set = 0, binding = 3, std430) readonly buffer MomentsIn { vec4 moments_in[]; }; // m1, m2, emitter, 0
// Demodulated illumination (rgb) and the variance of its luminance (w):
// each a-trous pass reads one and writes the other (two descriptor sets).
layout(set = 0, binding = 4, std430) buffer IllumIn { vec4 illum_in[]; };
layout(set = 0, binding = 5, std430) buffer IllumOut { vec4 illum_out[]; };
// The filter's guide: shading normal and depth; depth gradient (per pixel,
// x and y), albedo used for demodulation's luminance, and 1 where the pixel
// is filtered (0: it keeps its radiance and no neighbour reads it).
layout(set = 0, binding = 6, std430) buffer GuideBuf { vec4 guide[]; };
layout(set = 0, binding = 7, std430) buffer GradBuf { vec4 grad[]; };
layout(set = 0, binding = 8, std430) buffer ColorOut { vec4 color_out[]; };
// Per level: 3x3 means of the luminance and the variance of illum_in
// (prefilter.comp).
layout(set = 0, binding = 9, std430) buffer Prefiltered { vec4 prefiltered[]; };

// Rust: GpuDenoisePush (32 bytes).
layout(push_constant) uniform DenoisePush {
    uint width;
    uint height;
    uint step;          // a-trous: tap spacing in pixels (1, 2, 4, ...)
    uint pad;
    float sigma_l;      // luminance: edge-stopping in standard deviations
    float sigma_n;      // normal: exponent of the cosine
    float sigma_z;      // depth: tolerance in gradient steps
    float level_scale;  // this level's factor on sigma_l
} dp;

// Smallest albedo demodulation divides by (per channel): a black channel
// then keeps its own radiance, since finish multiplies by the same value.
#define DENOISE_MIN_ALBEDO 1e-3

float dn_luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }

vec3 dn_demod_albedo(uint i) { return max(albedo_in[i].rgb, vec3(DENOISE_MIN_ALBEDO)); }

// A pixel is filtered when some sample had a guide vertex and none of them
// was an emitter: pixels that see only the environment, and every pixel
// that sees a light, keep their radiance, and no filtered pixel takes
// anything from them (no halo, no fringe). A pixel partly covered (an
// object's silhouette, glass whose reflection sees the sky) is filtered:
// what its misses add makes its illumination differ from its neighbours',
// which the luminance test keeps apart.
bool dn_filterable_input(uint i) {
    return color_in[i].w > 0.0 && normal_in[i].w > 0.0 && moments_in[i].z <= 0.0;
}

bool dn_inside(ivec2 p) {
    return p.x >= 0 && p.y >= 0 && p.x < int(dp.width) && p.y < int(dp.height);
}

uint dn_index(ivec2 p) { return uint(p.y) * dp.width + uint(p.x); }

#endif
