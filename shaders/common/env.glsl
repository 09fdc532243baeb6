// The environment: radiance arriving from directions that miss the scene, as
// a light the path tracer samples (next-event estimation) and hits (BSDF
// sampling), with densities for multiple importance sampling. A uniform
// background is sampled uniformly over the sphere.
#ifndef VKWAVE_ENV_GLSL
#define VKWAVE_ENV_GLSL
#include "bindings.glsl"
#include "bsdf.glsl"

bool env_active() {
    return max(frame.background.r, max(frame.background.g, frame.background.b)) > 0.0;
}

vec3 env_radiance(vec3 dir) {
    return frame.background.rgb;
}

float env_pdf(vec3 dir) {
    return env_active() ? 0.25 * INV_PI : 0.0;
}

// A direction towards the environment and its solid-angle density.
vec3 env_sample(vec2 u, out vec3 wi, out float pdf) {
    float z = 1.0 - 2.0 * u.x;
    float r = sqrt(max(0.0, 1.0 - z * z));
    float phi = 2.0 * PI * u.y;
    wi = vec3(r * cos(phi), r * sin(phi), z);
    pdf = 0.25 * INV_PI;
    return frame.background.rgb;
}

#endif
