#version 460
// Upscale pass "upscale" (--upscale F, src/render/upscale.rs): rebuilds a
// full-resolution image from a render at 1/F of the width and height, guided
// by a full-resolution pass of first hits only (their AOVs, and the emission
// and background they see). Joint-bilateral upsampling of the illumination:
// each output pixel takes the demodulated illumination (radiance / albedo) of
// the 4x4 low-resolution pixels around it, weighted by distance, by normal
// and by depth against its own full-resolution guides, and multiplies its own
// albedo back, so texture and silhouettes come back at full resolution.
// Every buffer is one vec4 per pixel, row-major, top row first, in the
// upscaler's own descriptor layout (Rust: bindings::UpscaleBinding).
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// The low-resolution render: mean radiance and sample count; albedo and
// depth; normal and coverage; luminance moments and emitter fraction.
layout(set = 0, binding = 0, std430) readonly buffer LowColor { vec4 low_color[]; };
layout(set = 0, binding = 1, std430) readonly buffer LowAlbedo { vec4 low_albedo[]; };
layout(set = 0, binding = 2, std430) readonly buffer LowNormal { vec4 low_normal[]; };
layout(set = 0, binding = 3, std430) readonly buffer LowMoments { vec4 low_moments[]; };
// The full-resolution guide pass (colour, albedo, normal), and the output.
layout(set = 0, binding = 4, std430) readonly buffer GuideColor { vec4 guide_color[]; };
layout(set = 0, binding = 5, std430) readonly buffer GuideAlbedo { vec4 guide_albedo[]; };
layout(set = 0, binding = 6, std430) readonly buffer GuideNormal { vec4 guide_normal[]; };
layout(set = 0, binding = 7, std430) writeonly buffer ColorOut { vec4 color_out[]; };

// Rust: GpuUpscalePush (32 bytes).
layout(push_constant) uniform UpscalePush {
    uint low_width;
    uint low_height;
    uint width;
    uint height;
    uint factor;
    uint pad;
    float sigma_n;   // normal: exponent of the cosine
    float sigma_z;   // depth: relative tolerance
} up;

#define MIN_ALBEDO 1e-3

// A low-resolution pixel whose illumination can be borrowed: some sample
// hit a surface, and none saw an emitter.
bool usable(uint q) {
    return low_color[q].w > 0.0 && low_normal[q].w > 0.0 && low_moments[q].z <= 0.0;
}

vec3 illumination(uint q) {
    return low_color[q].rgb / max(low_albedo[q].rgb, vec3(MIN_ALBEDO));
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= int(up.width) || p.y >= int(up.height)) return;
    uint i = uint(p.y) * up.width + uint(p.x);
    // The pixel centre in low-resolution pixel coordinates.
    vec2 u = (vec2(p) + 0.5) / float(up.factor) - 0.5;
    ivec2 base = ivec2(floor(u));
    ivec2 near = clamp(ivec2(floor(u + 0.5)), ivec2(0), ivec2(up.low_width, up.low_height) - 1);
    float samples = low_color[uint(near.y) * up.low_width + uint(near.x)].w;

    vec4 g_albedo = guide_albedo[i];
    vec4 g_normal = guide_normal[i];
    // What the guide pass saw directly: emission and background, sharp.
    vec3 direct = guide_color[i].rgb;
    // What the pixel reflects: its albedo (over every sample; an emitter's
    // surface reflects too, with the illumination of the surface around it).
    vec3 albedo = g_albedo.rgb;
    if (g_normal.w <= 0.0 || max(albedo.r, max(albedo.g, albedo.b)) <= 0.0) {
        color_out[i] = vec4(direct, samples);
        return;
    }
    vec3 n = normalize(g_normal.xyz);
    float z = g_albedo.w;

    vec3 sum = vec3(0.0), sum_spatial = vec3(0.0);
    float wsum = 0.0, wsum_spatial = 0.0;
    for (int dy = -1; dy <= 2; ++dy) {
        for (int dx = -1; dx <= 2; ++dx) {
            ivec2 c = base + ivec2(dx, dy);
            if (c.x < 0 || c.y < 0 || c.x >= int(up.low_width) || c.y >= int(up.low_height)) continue;
            uint q = uint(c.y) * up.low_width + uint(c.x);
            if (!usable(q)) continue;
            vec2 d = vec2(c) - u;
            float ws = exp(-dot(d, d) / (2.0 * 0.5 * 0.5));
            vec3 nq = low_normal[q].xyz;
            float ln = length(nq);
            float wn = ln > 0.0 ? pow(max(dot(n, nq / ln), 0.0), up.sigma_n) : 0.0;
            float zq = low_albedo[q].w;
            float wz = exp(-abs(z - zq) / (up.sigma_z * max(z, 1e-4)));
            vec3 l = illumination(q);
            float w = ws * wn * wz;
            sum += w * l;
            wsum += w;
            sum_spatial += ws * l;
            wsum_spatial += ws;
        }
    }
    vec3 illum;
    if (wsum > 1e-6) {
        illum = sum / wsum;
    } else if (wsum_spatial > 0.0) {
        // No neighbour matches this surface (a thin feature the low
        // resolution missed): the nearest illumination by distance alone.
        illum = sum_spatial / wsum_spatial;
    } else {
        illum = vec3(0.0);
    }
    color_out[i] = vec4(direct + albedo * illum, samples);
}
