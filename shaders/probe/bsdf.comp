#version 460
// Runs the path tracer's BSDF (principled.glsl) on explicit queries for the
// tests: evaluation f(wo, wi) with its pdf, and one sample for wo. Local
// frame (z = shading normal); material = materials[pc.sample_index]; the
// clearcoat's own normal from the query.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"
#include "principled.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) return;
    GpuBsdfProbe q;
    q.wo_u0 = probe_io[6u * i];
    q.wi_u1 = probe_io[6u * i + 1u];
    q.u2_front = probe_io[6u * i + 2u];
    vec3 wo = q.wo_u0.xyz;
    // The coat's normal at polar angle u2_front.z, azimuth u2_front.w.
    vec2 tilt = q.u2_front.zw;
    vec3 nc = vec3(sin(tilt.x) * cos(tilt.y), sin(tilt.x) * sin(tilt.y), cos(tilt.x));
    Principled p = principled_from(MATERIAL(pc.sample_index), q.u2_front.y != 0.0, wo, nc);
    float pdf;
    vec3 f = principled_eval(p, wo, q.wi_u1.xyz, pdf);
    q.f_pdf = vec4(f, pdf);
    BsdfSample s;
    bool ok = principled_sample(p, wo, vec3(q.wo_u0.w, q.wi_u1.w, q.u2_front.x), s);
    q.sample_wi_pdf = vec4(s.wi, ok ? s.pdf : -1.0);
    q.sample_weight = vec4(s.weight, s.transmit ? 1.0 : 0.0);
    probe_io[6u * i + 3u] = q.f_pdf;
    probe_io[6u * i + 4u] = q.sample_wi_pdf;
    probe_io[6u * i + 5u] = q.sample_weight;
}
