// Surface scattering for the Whitted ray tracer: Lambert diffuse plus an
// energy-normalised Blinn-Phong highlight, parameterised by the glTF material
// model (base colour, metallic, roughness); Fresnel terms and refraction
// shared with the path tracer's BSDF (principled.glsl); procedural patterns.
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

// The Whitted tracer's diffuse albedo for colour c: what the metal and
// the 0.04 highlight leave of it.
vec3 phong_kd(GpuMaterial m, vec3 c) {
    return c * (1.0 - clamp(m.params.x, 0.0, 1.0)) * (1.0 - 0.04);
}

// The Whitted tracer's BRDF f(wo, wi) for unit vectors on the side of n,
// its diffuse term scaled by `diffuse` (1 - the diffuse transmission).
// Cosine not included. (The path tracer uses principled.glsl instead.)
vec3 phong_eval(GpuMaterial m, vec3 n, vec3 wo, vec3 wi, float diffuse) {
    float metallic = clamp(m.params.x, 0.0, 1.0);
    vec3 base = m.base_color.rgb;
    vec3 ks = mix(vec3(0.04), base, metallic);
    vec3 kd = phong_kd(m, base) * diffuse;
    float shininess = blinn_phong_exponent(m.params.y);
    vec3 h = normalize(wo + wi);
    float nh = max(dot(n, h), 0.0);
    float lobe = (shininess + 8.0) * (1.0 / (8.0 * PI)) * pow(max(nh, 1e-8), shininess);
    return kd * INV_PI + ks * lobe;
}

// Exact Fresnel reflectance of a dielectric interface for unpolarised light.
// cos_i > 0 is the cosine on the incident side, eta = n_transmitted / n_incident.
// Returns 1 under total internal reflection.
float fresnel_dielectric(float cos_i, float eta) {
    float sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.0) return 1.0;
    float cos_t = sqrt(1.0 - sin2_t);
    float rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    float rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

// Schlick's approximation for conductors, F0 = base colour.
vec3 fresnel_schlick(vec3 f0, float cos_i) {
    float m = clamp(1.0 - cos_i, 0.0, 1.0);
    float m2 = m * m;
    return f0 + (vec3(1.0) - f0) * (m2 * m2 * m);
}

// Refraction of the unit direction d through unit normal n (on d's incident
// side), eta = n_t / n_i. Call only when not totally internally reflected.
vec3 refract_dir(vec3 d, vec3 n, float eta) {
    float cos_i = -dot(d, n);
    float sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    float cos_t = sqrt(max(1.0 - sin2_t, 0.0));
    return normalize(d / eta + (cos_i / eta - cos_t) * n);
}

// Value noise in [0, 1] on the integer lattice, smoothly interpolated.
float lattice_hash(ivec3 c) {
    uint h = uint(c.x) * 73856093u ^ uint(c.y) * 19349663u ^ uint(c.z) * 83492791u;
    h = (h ^ (h >> 13u)) * 1274126177u;
    return float(h >> 8u) * (1.0 / 16777216.0);
}

float value_noise(vec3 p) {
    ivec3 i = ivec3(floor(p));
    vec3 f = fract(p);
    vec3 w = f * f * (3.0 - 2.0 * f);
    float x00 = mix(lattice_hash(i), lattice_hash(i + ivec3(1, 0, 0)), w.x);
    float x10 = mix(lattice_hash(i + ivec3(0, 1, 0)), lattice_hash(i + ivec3(1, 1, 0)), w.x);
    float x01 = mix(lattice_hash(i + ivec3(0, 0, 1)), lattice_hash(i + ivec3(1, 0, 1)), w.x);
    float x11 = mix(lattice_hash(i + ivec3(0, 1, 1)), lattice_hash(i + ivec3(1, 1, 1)), w.x);
    return mix(mix(x00, x10, w.y), mix(x01, x11, w.y), w.z);
}

float fbm(vec3 p, uint octaves) {
    float sum = 0.0;
    float amp = 0.5;
    for (uint o = 0u; o < octaves; ++o) {
        sum += amp * value_noise(p);
        p = p * 2.03 + vec3(17.1, 3.7, 9.2);
        amp *= 0.5;
    }
    return sum;
}

// The material at a shading point: procedural patterns modulate base colour.
GpuMaterial material_at(GpuMaterial m, vec3 p) {
    if (m.flags.y == 1u) {
        float n = fbm(p * 2.0, m.flags.z & 0xFFFFu);
        float veins = 0.5 + 0.5 * sin(6.0 * (p.x + p.y) + 12.0 * n);
        m.base_color.rgb = mix(m.base_color.rgb * 0.12, m.base_color.rgb, veins);
    }
    return m;
}

// A perfect mirror: metallic 1 and roughness 0, as glTF writes one.
bool is_mirror(GpuMaterial m) {
    return m.params.x >= 1.0 && m.params.y <= 1e-3;
}

#endif
