#version 460
// Traces an explicit list of rays (binding 11) into hits (binding 12). Built twice:
// ANY_HIT=0 (closest hit) and ANY_HIT=1 (any hit), from the one traversal source.
// Used by the GPU-vs-CPU tests and the traversal benchmark; SPHERE_GEOMETRIC
// picks the ray-sphere method.
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "surface.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    // Lanes past the end trace nothing (and stay in the subgroup max).
    GpuRay r = rays[min(i, pc.count - 1u)];
    if (i >= pc.count) r.tmax = -1.0;
    Hit h = trace(r.origin, r.dir, r.tmin, r.tmax, ANY_HIT != 0);
    GpuHit out_hit;
    out_hit.t = h.t;
    out_hit.prim = h.prim;
    out_hit.u = h.u;
    out_hit.v = h.v;
    out_hit.inst = h.inst;
    if (i < pc.count) hits[i] = out_hit;
    vec3 n = vec3(0.0);
    if (h.prim != NO_HIT) n = surface_at(h, r.origin, r.dir).ng;
    // w: the traversal's work: inner nodes fetched (bits 0-10), primitives
    // tested (11-20), and the most nodes any lane of this subgroup fetched
    // (21-31), which is what the vector paid (SIMD use = nodes / that).
    uint nodes = min(h.nodes, 0x7FFu);
    uint worst = subgroupMax(nodes);
    if (i < pc.count) probe_io[i] = vec4(n, uintBitsToFloat(nodes | (min(h.prims, 0x3FFu) << 11) | (worst << 21)));
}
