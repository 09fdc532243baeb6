#version 460
// Wavefront pass "shade": the shared integrator on every hit of this depth.
// Radiance goes to the per-pixel radiance buffer; shadow rays to the shadow
// queue; reflected and refracted rays to the next depth's queues. Built twice:
// subgroup-aggregated appends, and QUEUE_APPEND_NAIVE=1 (one atomic per item).
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "queue.glsl"
#include "integrator.glsl"

// The shaded ray's radiance, added to its pixel once at the end of main:
// radiance_add is large (an atomic and a plain form per channel), and the
// integrators have several on_radiance sites. A shaded ray adds radiance at
// most once (a miss, an unlit or emitting surface; light comes back through
// shadow rays), so this sums nothing and the pixel gets the same bits
// (radiance_add writes nothing for a zero sum).
vec3 g_radiance;

void on_radiance(uint pixel, vec3 value) {
    g_radiance += value;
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
    RayWorkItem r = input_ray(i);
    g_radiance = vec3(0.0);
    shade(r, h, pc.max_depth);
    radiance_add(r.pixel, g_radiance, shade_exclusive());
}
