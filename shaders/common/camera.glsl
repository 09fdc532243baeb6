// Camera rays, the classic construction: eye, towards, up, right = towards x up,
// a vertical frustum half-angle, rays through pixel positions (jittered within
// the pixel for supersampling). src/scene/camera.rs: Camera::ray is the CPU twin.
#ifndef VKWAVE_CAMERA_GLSL
#define VKWAVE_CAMERA_GLSL
#include "bindings.glsl"
#include "sampler.glsl"

// The camera ray through `film_pos`, in pixels from the top-left corner;
// (x + 0.5, y + 0.5) is a centre. Perspective from the eye; orthographic
// (frame.up.w = half height > 0) parallel to towards, from the film rectangle.
void camera_ray_at(vec2 film_pos, out vec3 origin, out vec3 dir) {
    vec2 size = vec2(frame.film.xy);
    float aspect = frame.right.w;
    float nx = 2.0 * film_pos.x / size.x - 1.0;
    float ny = 1.0 - 2.0 * film_pos.y / size.y;
    float ortho = frame.up.w;
    if (ortho > 0.0) {
        origin = frame.eye.xyz + (nx * ortho * aspect) * frame.right.xyz + (ny * ortho) * frame.up.xyz;
        dir = frame.towards.xyz;
        return;
    }
    float tan_half = frame.towards.w;
    origin = frame.eye.xyz;
    dir = normalize(frame.towards.xyz + (nx * tan_half * aspect) * frame.right.xyz + (ny * tan_half) * frame.up.xyz);
}

// Thin lens: moves the ray origin across the aperture and aims it at the
// point on the focal plane that the pinhole ray reaches. Pinhole when the lens
// radius is 0 (no random numbers drawn then) and for orthographic cameras.
void thin_lens(inout vec3 origin, inout vec3 dir, inout uint rng) {
    float radius = frame.lens.x;
    if (radius <= 0.0 || frame.up.w > 0.0) return;
    float focus = frame.lens.y / max(dot(dir, frame.towards.xyz), 1e-6);
    vec3 focal_point = origin + dir * focus;
    // Concentric disk sample (Shirley-Chiu).
    vec2 u = 2.0 * sample_2d(rng) - 1.0;
    vec2 dxy = vec2(0.0);
    if (u.x != 0.0 || u.y != 0.0) {
        float r, theta;
        if (abs(u.x) > abs(u.y)) { r = u.x; theta = 0.785398163 * (u.y / u.x); }
        else { r = u.y; theta = 1.570796327 - 0.785398163 * (u.x / u.y); }
        dxy = r * vec2(cos(theta), sin(theta));
    }
    origin += radius * (dxy.x * frame.right.xyz + dxy.y * frame.up.xyz);
    dir = normalize(focal_point - origin);
}

#endif
