// The environment: radiance arriving from directions that miss the scene, as
// a light the path tracer samples (next-event estimation) and hits (BSDF
// sampling), with densities for multiple importance sampling. Either a
// uniform background (sampled uniformly over the sphere) or an
// equirectangular map (--env), importance-sampled by luminance x sin(theta)
// through the marginal and conditional CDFs src/scene/env.rs builds.
// Mapping (y up): u = 0.5 + atan(d.x, -d.z) / 2 pi, v = acos(d.y) / pi.
#ifndef VKWAVE_ENV_GLSL
#define VKWAVE_ENV_GLSL
#include "bindings.glsl"
#include "bsdf.glsl"
#include "textures.glsl"

bool env_has_map() { return SCENE_HAS_ENV_MAP && frame.env.z != 0u; }

bool env_active() {
    return env_has_map() || max(frame.background.r, max(frame.background.g, frame.background.b)) > 0.0;
}

// Whether next-event estimation samples the environment: only a map. A
// uniform background is reached by BSDF sampling alone: its radiance is
// constant, so the integrand follows f cos, which BSDF sampling already
// draws; uniform-sphere light samples (half of them below the surface) only
// add variance through the MIS weights. (Cycles does the same for a world
// without a texture.)
bool env_sampled() { return env_has_map(); }

vec2 env_uv(vec3 d) {
    float u = 0.5 + atan(d.x, -d.z) * (0.5 * INV_PI);
    float v = acos(clamp(d.y, -1.0, 1.0)) * INV_PI;
    return vec2(fract(u), v);
}

vec3 env_dir(vec2 uv) {
    float theta = PI * uv.y;
    float phi = 2.0 * PI * (uv.x - 0.5);
    float st = sin(theta);
    return vec3(st * sin(phi), cos(theta), -st * cos(phi));
}

vec3 env_texel(int x, int y) {
    int w = int(frame.env.x);
    int h = int(frame.env.y);
    // The textures' wrap (textures.glsl): repeat in u, clamp in v.
    x = wrap_coord(x, w, WRAP_REPEAT);
    y = wrap_coord(y, h, WRAP_CLAMP);
    uint i = 4u * uint(y * w + x);
    return vec3(ENV_DATA(i), ENV_DATA(i + 1u), ENV_DATA(i + 2u));
}

// Entry k of the sampling distribution, stored after the texels.
float env_dist(uint k) { return ENV_DATA(4u * frame.env.x * frame.env.y + k); }

// Bilinear between texel centres, wrapping in u and clamped in v.
vec3 env_radiance(vec3 dir) {
    if (!env_has_map()) return frame.background.rgb;
    vec2 uv = env_uv(dir);
    float x = uv.x * float(frame.env.x) - 0.5;
    float y = clamp(uv.y * float(frame.env.y) - 0.5, 0.0, float(frame.env.y) - 1.0);
    int x0 = int(floor(x));
    int y0 = int(floor(y));
    float fx = x - float(x0);
    float fy = y - float(y0);
    // One texel fetch site (textures.glsl: sample_view_of does the same):
    // mix(mix(a, b, fx), mix(c, d, fx), fy) over the four corners in turn.
    vec3 left = vec3(0.0), top = vec3(0.0), texel = vec3(0.0);
    [[dont_unroll]] for (uint k = 0u; k < 4u; ++k) {
        texel = env_texel(x0 + int(k & 1u), y0 + int(k >> 1u));
        if ((k & 1u) == 0u) {
            left = texel;
        } else {
            vec3 row = mix(left, texel, fx);
            if (k == 1u) top = row;
            else texel = mix(top, row, fy);
        }
    }
    return texel;
}

uint env_density_base() { return frame.env.y + 1u + frame.env.y * (frame.env.x + 1u); }

// Largest i in [0, n) with cdf[base + i] <= x (cdf[base] = 0).
uint env_find(uint base, uint n, float x) {
    uint lo = 0u, hi = n - 1u;
    while (lo < hi) {
        uint mid = (lo + hi + 1u) / 2u;
        if (env_dist(base + mid) <= x) lo = mid; else hi = mid - 1u;
    }
    return lo;
}

// Density per unit square of texel (x, y) to solid angle at polar angle theta.
float env_solid_angle_pdf(float density, float sin_theta) {
    return sin_theta > 1e-7 ? density / (2.0 * PI * PI * sin_theta) : 0.0;
}

// The density with which env_sample draws dir (0 when the environment is
// not sampled: env_sampled).
float env_pdf(vec3 dir) {
    if (!env_sampled()) return 0.0;
    vec2 uv = env_uv(dir);
    uint x = min(uint(uv.x * float(frame.env.x)), frame.env.x - 1u);
    uint y = min(uint(uv.y * float(frame.env.y)), frame.env.y - 1u);
    float density = env_dist(env_density_base() + y * frame.env.x + x);
    return env_solid_angle_pdf(density, sqrt(max(0.0, 1.0 - dir.y * dir.y)));
}

// A direction towards the environment map, its solid-angle density, and
// the radiance arriving from it (pdf 0 when it is not sampled).
vec3 env_sample(vec2 u, out vec3 wi, out float pdf) {
    if (!env_sampled()) {
        wi = vec3(0.0, 0.0, 1.0);
        pdf = 0.0;
        return vec3(0.0);
    }
    uint w = frame.env.x;
    uint h = frame.env.y;
    uint row = env_find(0u, h, u.x);
    float c0 = env_dist(row);
    float c1 = env_dist(row + 1u);
    float v = (float(row) + clamp((u.x - c0) / max(c1 - c0, 1e-30), 0.0, 1.0)) / float(h);
    uint cbase = h + 1u + row * (w + 1u);
    uint col = env_find(cbase, w, u.y);
    float d0 = env_dist(cbase + col);
    float d1 = env_dist(cbase + col + 1u);
    float uu = (float(col) + clamp((u.y - d0) / max(d1 - d0, 1e-30), 0.0, 1.0)) / float(w);
    wi = env_dir(vec2(uu, v));
    float density = env_dist(env_density_base() + row * w + col);
    pdf = env_solid_angle_pdf(density, sin(PI * v));
    return pdf > 0.0 ? env_radiance(wi) : vec3(0.0);
}

#endif
