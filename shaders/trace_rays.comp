#version 460
// Traces an explicit list of rays (binding 11) into hits (binding 12). Built twice:
// ANY_HIT=0 (closest hit) and ANY_HIT=1 (any hit), from the one traversal source.
// Used by the GPU-vs-CPU tests and the traversal benchmark; SPHERE_GEOMETRIC
// picks the ray-sphere method.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "surface.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) return;
    GpuRay r = rays[i];
    Hit h = trace(r.origin, r.dir, r.tmin, r.tmax, ANY_HIT != 0);
    GpuHit out_hit;
    out_hit.t = h.t;
    out_hit.prim = h.prim;
    out_hit.u = h.u;
    out_hit.v = h.v;
    hits[i] = out_hit;
    vec3 n = vec3(0.0);
    if (h.prim != NO_HIT) n = surface_at(h, r.origin, r.dir).ng;
    // w: the traversal's work, inner nodes fetched | primitives tested << 16.
    probe_io[i] = vec4(n, uintBitsToFloat(min(h.nodes, 0xFFFFu) | (min(h.prims, 0xFFFFu) << 16)));
}
