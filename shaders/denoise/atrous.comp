#version 460
// Denoise pass "denoise a-trous": one level of the edge-avoiding a-trous
// wavelet (5x5 B3-spline taps spaced `step` pixels apart), each tap weighted
// by normal, depth and luminance as in SVGF: the luminance weight is scaled
// by the standard deviation of the illumination, so noise is smoothed and
// edges of real contrast stay. The variance is filtered along (by the
// squared weights). Two departures from SVGF, each measured on the Cornell
// box against the reference (docs/denoising.md): the luminances compared
// are 3x3 means of centre and tap, and the deviation is that of both
// (sqrt(var_p + var_q)), not the centre's alone.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "denoise.glsl"

const float H[3] = float[3](3.0 / 8.0, 1.0 / 4.0, 1.0 / 16.0);

bool filtered(ivec2 q) { return dn_inside(q) && grad[dn_index(q)].w > 0.0; }

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (!dn_inside(p)) return;
    uint i = dn_index(p);
    vec4 c = illum_in[i];
    if (grad[i].w <= 0.0) {
        illum_out[i] = c;
        return;
    }
    // The luminance test compares 3x3 means (prefilter.comp), so that a
    // centre far off its mean by noise (a firefly) is not kept as an edge,
    // in units of the standard deviation of both.
    vec2 pre = prefiltered[i].xy;
    float sigma_l = dp.sigma_l * dp.level_scale;
    vec4 g = guide[i];
    vec2 dz = grad[i].xy;
    float k0 = H[0] * H[0];
    vec3 sum = k0 * c.rgb;
    float sum_w = k0;
    float sum_var = k0 * k0 * c.w;
    int s = int(dp.step);
    for (int dy = -2; dy <= 2; ++dy) {
        for (int dx = -2; dx <= 2; ++dx) {
            if (dx == 0 && dy == 0) continue;
            ivec2 q = p + s * ivec2(dx, dy);
            if (!filtered(q)) continue;
            uint j = dn_index(q);
            vec4 cq = illum_in[j];
            vec4 gq = guide[j];
            float w_n = pow(max(dot(g.xyz, gq.xyz), 0.0), dp.sigma_n);
            float expect = abs(dot(dz, vec2(s * dx, s * dy)));
            float w_z = exp(-abs(g.w - gq.w) / (dp.sigma_z * expect + 1e-3 * g.w + 1e-6));
            // No variance: both pixels are exact, nothing to smooth.
            vec2 pq = prefiltered[j].xy;
            if (pre.y + pq.y <= 0.0) continue;
            float w_l = exp(-abs(pre.x - pq.x) / (sigma_l * sqrt(pre.y + pq.y)));
            float w = H[abs(dx)] * H[abs(dy)] * w_n * w_z * w_l;
            sum += w * cq.rgb;
            sum_w += w;
            sum_var += w * w * cq.w;
        }
    }
    illum_out[i] = vec4(sum / sum_w, sum_var / (sum_w * sum_w));
}
