#version 460
// Tabulates the directional albedo E(mu, alpha) of a white GGX reflector (F = 1)
// for the Kulla-Conty multiple-scattering lobe in principled.glsl: entry
// [j * N + i] for mu node i / (N - 1) and alpha node j / (N - 1), integrated
// with 64 x 64 stratified visible-normal samples (estimator G2 / G1).
// Run once per renderer (src/render/mod.rs: ggx_albedo_table).
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"
#include "principled.glsl"

void main() {
    uint id = gl_GlobalInvocationID.x;
    if (id >= uint(GGX_TABLE_N * GGX_TABLE_N)) return;
    uint i = id % uint(GGX_TABLE_N);
    uint j = id / uint(GGX_TABLE_N);
    float mu = max(float(i) / float(GGX_TABLE_N - 1), 1e-3);
    float alpha = float(j) / float(GGX_TABLE_N - 1);
    if (alpha < ALPHA_DELTA) {
        ggx_albedo[id] = 1.0;
        return;
    }
    float a2 = alpha * alpha;
    vec3 wo = vec3(sqrt(1.0 - mu * mu), 0.0, mu);
    float sum = 0.0;
    const uint S = 64u;
    for (uint a = 0u; a < S; ++a) {
        for (uint b = 0u; b < S; ++b) {
            vec2 u = (vec2(a, b) + 0.5) / float(S);
            vec3 h = ggx_sample_vndf(wo, alpha, u);
            vec3 wi = reflect(-wo, h);
            if (wi.z > 0.0) sum += ggx_g2(wo, wi, a2) / ggx_g1(wo, a2);
        }
    }
    ggx_albedo[id] = sum / float(S * S);
}
