#version 460
// Wavefront pass "extend": the closest hit of every ray of this depth.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "queue.glsl"
#include "integrator.glsl"
#include "counters.glsl"

void on_radiance(uint pixel, vec3 value) {}
void on_shadow_ray(ShadowRayWorkItem item) {}
void on_secondary_ray(RayWorkItem item, uint kind) {}

void main() {
    uint i = gl_GlobalInvocationID.x;
    uint n = counters[CTR_ACTIVE_IN_A] + counters[CTR_ACTIVE_IN_B];
    uint rays_by_kind[3] = uint[3](0u, 0u, 0u);
    if (i < n) {
        RayWorkItem r = input_ray(i);
        rays_by_kind[ray_kind(r.id)] = 1u;
        Hit h = trace(r.origin, r.dir, 0.0, 1e30, false);
        GpuHit out_hit;
        out_hit.t = h.t;
        out_hit.prim = h.prim;
        out_hit.u = h.u;
        out_hit.v = h.v;
        out_hit.inst = h.inst;
        hits[i] = out_hit;
    }
    count_add(STAT_PRIMARY_RAYS, rays_by_kind[RAY_PRIMARY]);
    count_add(STAT_REFLECT_RAYS, rays_by_kind[RAY_REFLECT]);
    count_add(STAT_REFRACT_RAYS, rays_by_kind[RAY_REFRACT]);
}
