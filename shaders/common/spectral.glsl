// Dispersion (KHR_materials_dispersion): a path refracted by a dispersive
// solid dielectric is traced at one wavelength from there on. It takes the
// wavelength at its first such vertex, uniformly in [380, 780) nm, and its
// throughput takes that wavelength's sensor weight per RGB channel; every
// dispersive interface it meets after refracts it with that wavelength's
// IOR. (Hero-wavelength sampling would carry four wavelengths, but at a
// smooth dispersive interface all but one end: this is that case.) A path
// that meets no dispersive material keeps RGB transport, and its numbers,
// unchanged; MAT_DISPERSION leaves all of this out of other scenes.
//
// The CPU twin, and the test that the weights average to one: src/render/spectral.rs.
#ifndef VKWAVE_SPECTRAL_GLSL
#define VKWAVE_SPECTRAL_GLSL

#include "bindings.glsl"
#include "sampler.glsl"

// The wavelength's place in a ray id (types.glsl: above the ray tree's 17
// bits, below RAY_DIFFUSED): 0 none yet, else k in 1..4095 for the k-th of
// 4095 equal steps of the range.
#define RAY_WAVELENGTH_SHIFT 17
#define RAY_WAVELENGTH_STEPS 4095u
#define SPECTRAL_MIN_NM 380.0
#define SPECTRAL_RANGE_NM 400.0

float wavelength_nm(uint k) {
    return SPECTRAL_MIN_NM + SPECTRAL_RANGE_NM * (float(k) - 0.5) / float(RAY_WAVELENGTH_STEPS);
}

float cie_lobe(float l, float mu, float below, float above) {
    float t = (l - mu) / (l < mu ? below : above);
    return exp(-0.5 * t * t);
}

// The CIE 1931 2-degree colour matching functions, Wyman, Sloan and
// Shirley's multi-lobe fit (JCGT 2013).
vec3 cie_xyz(float l) {
    return vec3(1.056 * cie_lobe(l, 599.8, 37.9, 31.0) + 0.362 * cie_lobe(l, 442.0, 16.0, 26.7)
                    - 0.065 * cie_lobe(l, 501.1, 20.4, 26.2),
                0.821 * cie_lobe(l, 568.8, 46.9, 40.5) + 0.286 * cie_lobe(l, 530.9, 16.3, 31.1),
                1.217 * cie_lobe(l, 437.0, 11.8, 36.0) + 0.681 * cie_lobe(l, 459.0, 26.0, 13.8));
}

// Each RGB channel's weight of wavelength l drawn uniformly over the range:
// the positive part of the linear sRGB (D65) colour matching function,
// divided by its mean over the range, so that every channel's expected
// weight is 1 and white light stays white.
vec3 wavelength_weight(float l) {
    vec3 c = cie_xyz(l);
    vec3 rgb = vec3(3.2406 * c.x - 1.5372 * c.y - 0.4986 * c.z,
                    -0.9689 * c.x + 1.8758 * c.y + 0.0415 * c.z,
                    0.0557 * c.x - 0.2040 * c.y + 1.0570 * c.z);
    return max(rgb, vec3(0.0)) / vec3(0.44045667, 0.28846619, 0.27324039);
}

// KHR_materials_dispersion's IOR at l nm: n_d at 587.6 nm and its Abbe
// number V_d = 20 / dispersion, through Cauchy's two-term formula.
float dispersive_ior(float ior, float dispersion, float l) {
    return ior + (ior - 1.0) * (dispersion / 20.0) * (523655.0 / (l * l) - 1.5168);
}

// At a vertex of material m: if m disperses, the path (its id and
// throughput) takes a wavelength unless it has one (the next dimension of
// the ray's sampler `state`), and m's IOR becomes that wavelength's.
void disperse(inout uint id, inout vec3 throughput, inout GpuMaterial m, inout uint state) {
    float dispersion = unpackHalf2x16(m.flags.z).y;
    if (!MAT_DISPERSION || !(dispersion > 0.0)) return;
    uint k = (id >> RAY_WAVELENGTH_SHIFT) & RAY_WAVELENGTH_STEPS;
    if (k == 0u) {
        float u = sample_1d(state);
        k = 1u + min(uint(u * float(RAY_WAVELENGTH_STEPS)), RAY_WAVELENGTH_STEPS - 1u);
        id |= k << RAY_WAVELENGTH_SHIFT;
        throughput *= wavelength_weight(wavelength_nm(k));
    }
    m.params.z = dispersive_ior(m.params.z, dispersion, wavelength_nm(k));
}

#endif
