#version 460
// Denoise pass "denoise prefilter": before each a-trous level, the 3x3
// Gaussian mean of every filtered pixel's illumination luminance and of its
// variance (over filtered neighbours). The level's luminance test compares
// these, not single noisy pixels, and scales by this variance (SVGF's
// variance prefilter).
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "denoise.glsl"

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (!dn_inside(p)) return;
    uint i = dn_index(p);
    if (grad[i].w <= 0.0) {
        prefiltered[i] = vec4(0.0);
        return;
    }
    float vs = 0.0, ls = 0.0, k_sum = 0.0;
    for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
            ivec2 q = p + ivec2(dx, dy);
            if (!dn_inside(q) || grad[dn_index(q)].w <= 0.0) continue;
            float k = (dx == 0 ? 0.5 : 0.25) * (dy == 0 ? 0.5 : 0.25);
            vec4 c = illum_in[dn_index(q)];
            vs += k * c.w;
            ls += k * dn_luminance(c.rgb);
            k_sum += k;
        }
    }
    prefiltered[i] = vec4(ls / k_sum, max(vs / k_sum, 0.0), 0.0, 0.0);
}
