#version 460
// Neural denoiser pass "neural input": the network's 11 input features per
// pixel (tests/denoiser/train.py: features): log(1 + colour / albedo), the
// albedo, the normal, log(1 + the standard deviation of the pixel's mean
// luminance / the albedo's luminance), the emitter fraction.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 16, local_size_y = 4, local_size_z = 1) in;

#include "neural.glsl"

void main() {
    uint w = np.size & 0xffffu, h = np.size >> 16;
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= w || p.y >= h) return;
    uint n = w * h;
    uint i = p.y * w + p.x;
    NnFloatsOut o = NnFloatsOut(np.addr_out);
    vec4 c = nn_color_in[i];
    vec3 albedo = nn_albedo_in[i].rgb;
    vec3 ad = nn_demod(i);
    vec3 lc = log(vec3(1.0) + max(c.rgb, vec3(0.0)) / ad);
    vec3 nrm = nn_normal_in[i].xyz;
    vec4 m = nn_moments_in[i];
    float var = max(m.y - m.x * m.x, 0.0);
    float la = max(nn_luminance(albedo), NN_MIN_ALBEDO);
    float noise = log(1.0 + sqrt(var / max(c.w, 1.0)) / la);
    o.v[i] = lc.r;
    o.v[n + i] = lc.g;
    o.v[2u * n + i] = lc.b;
    o.v[3u * n + i] = albedo.r;
    o.v[4u * n + i] = albedo.g;
    o.v[5u * n + i] = albedo.b;
    o.v[6u * n + i] = nrm.x;
    o.v[7u * n + i] = nrm.y;
    o.v[8u * n + i] = nrm.z;
    o.v[9u * n + i] = noise;
    o.v[10u * n + i] = m.z;
}
