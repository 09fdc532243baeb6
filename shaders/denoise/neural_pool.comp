#version 460
// Neural denoiser pass "neural pool": 2x2 max-pooling of the source (the
// output is half its size, rounded up: the windows on an odd edge take the
// pixels they have). Workgroup z: the channel.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 16, local_size_y = 4, local_size_z = 1) in;

#include "neural.glsl"

void main() {
    uint w = np.size & 0xffffu, h = np.size >> 16;
    uint sw = np.src_size & 0xffffu, sh = np.src_size >> 16;
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= w || p.y >= h) return;
    uint c = gl_WorkGroupID.z;
    NnFloatsIn a = NnFloatsIn(np.addr_src);
    uint src = c * sw * sh;
    uint x0 = 2u * p.x, y0 = 2u * p.y;
    uint x1 = min(x0 + 1u, sw - 1u), y1 = min(y0 + 1u, sh - 1u);
    float m = max(max(a.v[src + y0 * sw + x0], a.v[src + y0 * sw + x1]),
                  max(a.v[src + y1 * sw + x0], a.v[src + y1 * sw + x1]));
    NnFloatsOut(np.addr_out).v[c * w * h + p.y * w + p.x] = m;
}
