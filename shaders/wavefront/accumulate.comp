#version 460
// Wavefront pass "accumulate": this sample pass's radiance into the film, and
// the radiance buffer cleared for the next pass.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "film.glsl"
#include "queue.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.rows * frame.film.x) return;
    // A converged pixel (adaptive sampling) took no sample in this pass.
    if (!pixel_takes_sample(i)) return;
    film_add(i, radiance_take(i));
}
