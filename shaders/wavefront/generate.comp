#version 460
// Wavefront pass "generate": one camera ray per batch pixel into input queue A;
// with adaptive sampling, one per live pixel (adaptive.comp's list), so every
// queue after it shrinks as pixels converge.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "queue.glsl"
#include "integrator.glsl"
#include "film.glsl"

// Unused hooks of the shared integrator (this pass only makes camera rays).
void on_radiance(uint pixel, vec3 value) {}
void on_shadow_ray(ShadowRayWorkItem item) {}
void on_secondary_ray(RayWorkItem item, uint kind) {}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= sampled_pixels()) return;
    queue_in_a_store(i, pc.capacity, camera_ray(sampled_pixel(i)));
}
