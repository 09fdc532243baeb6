#version 460
// Megakernel: one dispatch per sample pass over a batch of pixel rows. Each
// invocation builds its camera ray, finds the closest hit and shades it with
// direct light (shadow rays inline). All the work lives in shaders/common.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "camera.glsl"
#include "lights.glsl"
#include "film.glsl"

void main() {
    uvec2 gid = gl_GlobalInvocationID.xy;
    bool in_batch = gid.x < frame.film.x && gid.y < pc.rows;
    uint primary_rays = 0u;
    uint shadow_rays = 0u;
    if (in_batch) {
        uint px_y = gid.y + pc.first_row;
        uint pixel = px_y * frame.film.x + gid.x;
        uint rng = rng_init(pixel, pc.sample_index, frame.film.w);
        vec2 jitter = stratified_jitter(pc.sample_index, frame.film.z, rng);
        vec3 o = frame.eye.xyz;
        vec3 d = camera_ray_dir(vec2(gid.x, px_y) + jitter);
        primary_rays = 1u;
        Hit h = trace(o, d, 0.0, 1e30, false);
        vec3 radiance = frame.background.rgb;
        if (h.prim != NO_HIT) {
            Surface s = surface_at(h, o, d);
            radiance = shade_hit(s, -d, rng, shadow_rays);
        }
        film_add(gid.y * frame.film.x + gid.x, radiance);
    }
    count_add(STAT_PRIMARY_RAYS, primary_rays);
    count_add(STAT_SHADOW_RAYS, shadow_rays);
}
