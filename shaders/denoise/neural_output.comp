#version 460
// Neural denoiser pass "neural output": the network's last layer (A: 3
// channels) plus the input's log colour (B: the features, at the same
// resolution here) is the log illumination; exp - 1 times the albedo it
// was divided by is the colour. Pixels the network does not filter keep
// their radiance; w: the sample count, as in the input.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 16, local_size_y = 4, local_size_z = 1) in;

#include "neural.glsl"

void main() {
    uint w = np.size & 0xffffu, h = np.size >> 16;
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= w || p.y >= h) return;
    uint n = w * h;
    uint i = p.y * w + p.x;
    vec4 c = nn_color_in[i];
    if (nn_filtered(i)) {
        NnFloatsIn a = NnFloatsIn(np.addr_src), b = NnFloatsIn(np.addr_aux);
        vec3 y = vec3(a.v[i], a.v[n + i], a.v[2u * n + i]) + vec3(b.v[i], b.v[n + i], b.v[2u * n + i]);
        c.rgb = (exp(max(y, vec3(0.0))) - vec3(1.0)) * nn_demod(i);
    }
    nn_color_out[i] = c;
}
