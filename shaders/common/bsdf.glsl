// Surface scattering for the ray caster: Lambert diffuse plus an energy-
// normalised Blinn-Phong highlight, parameterised by the glTF material model
// (base colour, metallic, roughness). The path tracer replaces the lobe with GGX.
#ifndef VKWAVE_BSDF_GLSL
#define VKWAVE_BSDF_GLSL
#include "types.glsl"

#define PI 3.14159265358979
#define INV_PI 0.31830988618379

// Blinn-Phong exponent matching a GGX-style roughness (alpha = roughness^2).
float blinn_phong_exponent(float roughness) {
    float a = max(roughness * roughness, 1e-3);
    return clamp(2.0 / (a * a) - 2.0, 0.0, 1.0e4);
}

// f(wo, wi) for unit vectors on the side of n. Cosine not included.
vec3 bsdf_eval(GpuMaterial m, vec3 n, vec3 wo, vec3 wi) {
    float metallic = clamp(m.params.x, 0.0, 1.0);
    vec3 base = m.base_color.rgb;
    vec3 ks = mix(vec3(0.04), base, metallic);
    vec3 kd = base * (1.0 - metallic) * (1.0 - 0.04);
    float shininess = blinn_phong_exponent(m.params.y);
    vec3 h = normalize(wo + wi);
    float nh = max(dot(n, h), 0.0);
    float lobe = (shininess + 8.0) * (1.0 / (8.0 * PI)) * pow(max(nh, 1e-8), shininess);
    return kd * INV_PI + ks * lobe;
}

#endif
