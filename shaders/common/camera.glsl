// Camera rays, the classic construction: eye, towards, up, right = towards x up,
// a vertical frustum half-angle, rays through pixel positions (jittered within
// the pixel for supersampling). src/scene/camera.rs: Camera::ray is the CPU twin.
#ifndef VKWAVE_CAMERA_GLSL
#define VKWAVE_CAMERA_GLSL
#include "bindings.glsl"
#include "rng.glsl"

// `film_pos` is in pixels from the top-left corner; (x + 0.5, y + 0.5) is a centre.
vec3 camera_ray_dir(vec2 film_pos) {
    vec2 size = vec2(frame.film.xy);
    float tan_half = frame.towards.w;
    float aspect = frame.right.w;
    float sx = (2.0 * film_pos.x / size.x - 1.0) * tan_half * aspect;
    float sy = (1.0 - 2.0 * film_pos.y / size.y) * tan_half;
    return normalize(frame.towards.xyz + sx * frame.right.xyz + sy * frame.up.xyz);
}

// Stratified jitter: sample s of spp falls in cell s of a ceil(sqrt(spp))-wide grid.
vec2 stratified_jitter(uint s, uint spp, inout uint rng) {
    uint nx = uint(ceil(sqrt(float(max(spp, 1u)))));
    uint ny = (max(spp, 1u) + nx - 1u) / nx;
    uint cx = s % nx;
    uint cy = (s / nx) % ny;
    return vec2((float(cx) + rng_next(rng)) / float(nx), (float(cy) + rng_next(rng)) / float(ny));
}

#endif
