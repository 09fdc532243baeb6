#version 460
// Tabulates the directional albedo of a GGX reflector for principled.glsl:
//   E(mu, alpha)    with F = 1 (white), at [j * N + i], for the metal's
//                   Kulla-Conty multiple-scattering lobe;
//   E_s(mu, alpha)  with F = (1 - wo.h)^5 (the f90 part of Schlick's Fresnel),
//                   at [N * N + j * N + i]; so a Schlick reflector of
//                   (f0, f90) has albedo f0 (E - E_s) + f90 E_s, which is what
//                   the dielectric layer's energy-conserving base needs;
//   E_sh(mu, r)     of the Charlie sheen lobe of roughness r (white), at
//                   [2 N * N + j * N + i], by cosine-weighted samples;
// for mu node i / (N - 1) and alpha (or r) node j / (N - 1), as f32 bits, integrated
// with 64 x 64 stratified visible-normal samples (estimator G2 / G1). The host
// adds the cosine-weighted averages and packs each (E, E_s) pair into one
// half2 word, the layout the BSDF reads (src/render/mod.rs: ggx_albedo_table).
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"
#include "principled.glsl"

void main() {
    uint id = gl_GlobalInvocationID.x;
    if (id >= uint(GGX_TABLE_N * GGX_TABLE_N)) return;
    uint i = id % uint(GGX_TABLE_N);
    uint j = id / uint(GGX_TABLE_N);
    uint schlick_at = uint(GGX_TABLE_N * GGX_TABLE_N) + id;
    float mu = max(float(i) / float(GGX_TABLE_N - 1), 1e-3);
    float alpha = float(j) / float(GGX_TABLE_N - 1);
    {
        vec3 wo = vec3(sqrt(1.0 - mu * mu), 0.0, mu);
        float sum = 0.0;
        const uint S = 64u;
        for (uint a = 0u; a < S; ++a) {
            for (uint b = 0u; b < S; ++b) {
                vec3 wi = cosine_hemisphere((vec2(a, b) + 0.5) / float(S));
                // f cos / pdf with pdf = cos / pi.
                sum += sheen_f(alpha, wo, wi) * PI;
            }
        }
        ggx_albedo[2u * uint(GGX_TABLE_N * GGX_TABLE_N) + id] = floatBitsToUint(sum / float(S * S));
    }
    if (alpha < ALPHA_DELTA) {
        // The ideal mirror: every sample has h = z.
        float m = 1.0 - mu;
        ggx_albedo[id] = floatBitsToUint(1.0);
        ggx_albedo[schlick_at] = floatBitsToUint(m * m * m * m * m);
        return;
    }
    vec2 a2 = vec2(alpha);
    vec3 wo = vec3(sqrt(1.0 - mu * mu), 0.0, mu);
    float sum = 0.0;
    float sum_s = 0.0;
    const uint S = 64u;
    for (uint a = 0u; a < S; ++a) {
        for (uint b = 0u; b < S; ++b) {
            vec2 u = (vec2(a, b) + 0.5) / float(S);
            vec3 h = ggx_sample_vndf(wo, a2, u);
            vec3 wi = reflect(-wo, h);
            if (wi.z > 0.0) {
                float w = ggx_g2(wo, wi, a2) / ggx_g1(wo, a2);
                float m = clamp(1.0 - dot(wo, h), 0.0, 1.0);
                sum += w;
                sum_s += w * (m * m * m * m * m);
            }
        }
    }
    ggx_albedo[id] = floatBitsToUint(sum / float(S * S));
    ggx_albedo[schlick_at] = floatBitsToUint(sum_s / float(S * S));
}
