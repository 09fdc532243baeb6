#version 460
// Wavefront pass "shade": the shared integrator on every hit of this depth.
// Radiance goes to the per-pixel radiance buffer; shadow rays to the shadow
// queue; reflected and refracted rays to the next depth's queues. Built twice:
// subgroup-aggregated appends, and QUEUE_APPEND_NAIVE=1 (one atomic per item).
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "queue.glsl"
#include "integrator.glsl"

void on_radiance(uint pixel, vec3 value) {
    radiance_add(pixel, value, shade_exclusive());
}

void on_shadow_ray(ShadowRayWorkItem item) {
    uint slot = queue_append(CTR_SHADOW, true);
    if (slot < pc.shadow_capacity) shadow_store(slot, item);
}

void on_secondary_ray(RayWorkItem item, uint kind) {
    uint out_pair = pc.depth % 2u;
    if (kind == RAY_REFLECT) {
        uint slot = queue_append(CTR_REFLECT0 + 2u * out_pair, true);
        if (slot < pc.capacity) reflect_queue_store(slot, pc.capacity, item);
    } else {
        uint slot = queue_append(CTR_REFRACT0 + 2u * out_pair, true);
        if (slot < pc.capacity) refract_queue_store(slot, pc.capacity, item);
    }
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    uint n = counters[CTR_ACTIVE_IN_A] + counters[CTR_ACTIVE_IN_B];
    if (i >= n) return;
    GpuHit g = hits[i];
    Hit h;
    h.t = g.t;
    h.prim = g.prim;
    h.u = g.u;
    h.v = g.v;
    h.inst = g.inst;
    shade(input_ray(i), h, pc.max_depth);
}
