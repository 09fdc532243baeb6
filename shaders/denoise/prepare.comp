#version 460
// Denoise pass "denoise prepare": demodulates each pixel's mean radiance by
// its albedo (the filter smooths illumination, and texture comes back
// sharp), estimates the variance of the illumination's luminance from the
// samples' moments (of one-sample pixels: from the 3x3 neighbourhood), and
// writes the guide: normal, depth and its screen-space gradient.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "denoise.glsl"

vec3 illum_at(uint i) { return color_in[i].rgb / dn_demod_albedo(i); }

// One-sided depth difference towards the smoother side (the other side may
// be across an edge); 0 when neither neighbour is filtered.
float depth_slope(ivec2 p, ivec2 d, float z) {
    float best = 0.0;
    bool found = false;
    for (int s = -1; s <= 1; s += 2) {
        ivec2 q = p + s * d;
        if (!dn_inside(q) || !dn_filterable_input(dn_index(q))) continue;
        float dz = float(s) * (albedo_in[dn_index(q)].w - z);
        if (!found || abs(dz) < abs(best)) best = dz;
        found = true;
    }
    return best;
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (!dn_inside(p)) return;
    uint i = dn_index(p);
    bool ok = dn_filterable_input(i);
    float z = albedo_in[i].w;
    if (!ok) {
        illum_out[i] = vec4(0.0);
        guide[i] = vec4(0.0);
        grad[i] = vec4(0.0);
        return;
    }
    vec3 a = dn_demod_albedo(i);
    vec3 illum = color_in[i].rgb / a;
    float n = color_in[i].w;
    float la = max(dn_luminance(a), DENOISE_MIN_ALBEDO);
    float var;
    if (n >= 2.0) {
        // Unbiased per-sample variance of the radiance luminance, over n for
        // the mean's, demodulated by the albedo's luminance.
        // A difference within float rounding of the second moment is no
        // variance (a noise-free pixel must come back unchanged).
        vec2 m = moments_in[i].xy;
        float spread = m.y - m.x * m.x;
        if (spread <= 1e-6 * m.y) spread = 0.0;
        var = spread / (n - 1.0) / (la * la);
    } else {
        // One sample: the spread of the filtered 3x3 neighbourhood.
        float s1 = 0.0, s2 = 0.0, k = 0.0;
        for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
                ivec2 q = p + ivec2(dx, dy);
                if (!dn_inside(q) || !dn_filterable_input(dn_index(q))) continue;
                float l = dn_luminance(illum_at(dn_index(q)));
                s1 += l;
                s2 += l * l;
                k += 1.0;
            }
        }
        var = k > 1.0 ? max(s2 / k - (s1 / k) * (s1 / k), 0.0) * k / (k - 1.0) : 0.0;
    }
    illum_out[i] = vec4(illum, var);
    guide[i] = vec4(normalize(normal_in[i].xyz), z);
    grad[i] = vec4(depth_slope(p, ivec2(1, 0), z), depth_slope(p, ivec2(0, 1), z), la, 1.0);
}
