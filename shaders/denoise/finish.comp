#version 460
// Denoise pass "denoise finish": multiplies the filtered illumination back by
// the albedo it was divided by; pixels that were not filtered (misses,
// emitters) keep their radiance. w: the sample count, as in the input.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "denoise.glsl"

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (!dn_inside(p)) return;
    uint i = dn_index(p);
    vec4 c = color_in[i];
    if (grad[i].w > 0.0) c.rgb = illum_in[i].rgb * dn_demod_albedo(i);
    color_out[i] = c;
}
