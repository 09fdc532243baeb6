// Participating media: the fog, a homogeneous medium filling the scene
// (SCENE_HAS_FOG; frame.fog: extinction sigma_t per unit in rgb, the
// Henyey-Greenstein g in w; frame.fog_albedo: sigma_s / sigma_t). Surfaces
// do not change the medium a ray is in: the fog is inside glass as well as
// outside it (as Mitsuba 3 has a medium attached to the sensor and shapes
// with no media of their own).
#ifndef VKWAVE_MEDIUM_GLSL
#define VKWAVE_MEDIUM_GLSL
#include "sampler.glsl"

// The Henyey-Greenstein phase function of cos_theta = dot(wo, wi), with wo
// pointing back along the ray that arrived (pbrt's convention): g > 0
// scatters forward, towards wi = -wo.
float hg_phase(float cos_theta, float g) {
    float denom = 1.0 + g * g + 2.0 * g * cos_theta;
    return 0.07957747154594767 * (1.0 - g * g) / (denom * sqrt(max(denom, 1e-12)));
}

// A direction drawn with density hg_phase, in a frame whose z is wo; u in
// [0, 1)^2. The inverse of the phase function's cumulative distribution in
// cos_theta.
vec3 hg_sample(float g, vec2 u) {
    float c;
    if (abs(g) < 1e-3) {
        c = 1.0 - 2.0 * u.x;
    } else {
        float s = (1.0 - g * g) / (1.0 + g - 2.0 * g * u.x);
        c = -(1.0 + g * g - s * s) / (2.0 * g);
    }
    c = clamp(c, -1.0, 1.0);
    float sin_t = sqrt(max(0.0, 1.0 - c * c));
    float phi = 6.283185307179586 * u.y;
    return vec3(sin_t * cos(phi), sin_t * sin(phi), c);
}

// The fog's transmittance over distance d (0 for d = 1e30, the distance
// to a directional light or the environment, where sigma_t > 0).
vec3 fog_transmittance(float d) {
    return exp(-frame.fog.rgb * d);
}

// Distance sampling along ray r up to its closest hit h (on a miss, to
// infinity). A channel is picked uniformly and the distance drawn from its
// exponential; the weight is the one-sample balance heuristic over the
// three channels' densities, so a coloured fog stays unbiased in every
// channel. Scattered (t_scatter >= 0): r's throughput takes
// sigma_s Tr / pdf; passed through to the hit (t_scatter < 0): Tr / P(pass).
// False when nothing more can come of r.
bool fog_sample(inout RayWorkItem r, Hit h, inout uint rng, out float t_scatter) {
    vec3 st = frame.fog.rgb;
    float seg = h.prim == NO_HIT ? 1e30 : h.t;
    vec2 u = sample_2d(rng);
    float sc = u.x < (1.0 / 3.0) ? st.r : (u.x < (2.0 / 3.0) ? st.g : st.b);
    float t = sc > 0.0 ? -log(1.0 - u.y) / sc : 1e30;
    t_scatter = -1.0;
    if (t < seg) {
        vec3 tr = exp(-st * t);
        float pdf = dot(st * tr, vec3(1.0 / 3.0));
        if (!(pdf > 0.0)) return false;
        r.throughput *= frame.fog_albedo.rgb * st * tr / pdf;
        t_scatter = t;
        return max(r.throughput.r, max(r.throughput.g, r.throughput.b)) > 0.0;
    }
    vec3 tr = exp(-st * seg);
    float pass = dot(tr, vec3(1.0 / 3.0));
    if (!(pass > 0.0)) return false;
    r.throughput *= tr / pass;
    return true;
}

#endif
