#version 460
// Benchmark pass 2 of 2: shades the hit records of pass 1 with the same
// direct-light code as the megakernel (shadow rays, any-hit), into the film.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "lights.glsl"
#include "film.glsl"

void main() {
    uvec2 gid = gl_GlobalInvocationID.xy;
    bool in_batch = gid.x < frame.film.x && gid.y < pc.rows;
    uint shadow_rays = 0u;
    if (in_batch) {
        uint batch_pixel = gid.y * frame.film.x + gid.x;
        GpuHitRecord rec = hit_records[batch_pixel];
        uint rng = rng_init(rec.pixel, pc.sample_index, frame.film.w);
        // Same stream position as the megakernel after its jitter draws.
        rng_next(rng);
        rng_next(rng);
        vec3 radiance = frame.background.rgb;
        if (rec.prim != NO_HIT) {
            Hit h;
            h.t = rec.t;
            h.prim = rec.prim;
            h.u = rec.u;
            h.v = rec.v;
            Surface s = surface_at(h, rec.origin, rec.dir);
            radiance = shade_hit(s, -rec.dir, rng, shadow_rays);
        }
        film_add(batch_pixel, radiance);
    }
    count_add(STAT_SHADOW_RAYS, shadow_rays);
}
