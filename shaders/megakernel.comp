#version 460
// Megakernel: one dispatch per sample pass over a batch of pixel rows. Each
// invocation walks its pixel's whole ray tree depth first with a small stack of
// pending rays; shadow rays are traced the moment they are made. Everything but
// this control flow lives in shaders/common (the wavefront includes the same).
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "integrator.glsl"
#include "film.glsl"

vec3 g_radiance;
RayWorkItem g_stack[MAX_DEPTH_LIMIT + 1];
uint g_sp;
uint g_shadow_rays;

void on_radiance(uint pixel, vec3 value) {
    g_radiance += value;
}

void on_shadow_ray(ShadowRayWorkItem item) {
    g_shadow_rays += 1u;
    if (trace(item.origin, item.dir, 0.0, item.tmax, true).prim == NO_HIT) {
        g_radiance += item.contribution;
    }
}

void on_secondary_ray(RayWorkItem item, uint kind) {
    if (g_sp < uint(MAX_DEPTH_LIMIT + 1)) {
        g_stack[g_sp++] = item;
    } else {
        atomicAdd(stats[STAT_RAY_STACK_OVERFLOW], 1u);
    }
}

void main() {
    uvec2 gid = gl_GlobalInvocationID.xy;
    // A converged pixel (adaptive sampling) exits at once.
    bool in_batch = gid.x < frame.film.x && gid.y < pc.rows
        && pixel_takes_sample(gid.y * frame.film.x + gid.x);
    uint rays_by_kind[3] = uint[3](0u, 0u, 0u);
    g_shadow_rays = 0u;
    if (in_batch) {
        uint batch_pixel = gid.y * frame.film.x + gid.x;
        g_radiance = vec3(0.0);
        g_sp = 0u;
        RayWorkItem r = camera_ray(batch_pixel);
        while (true) {
            rays_by_kind[ray_kind(r.id)] += 1u;
            Hit h = trace(r.origin, r.dir, 0.0, 1e30, false);
            shade(r, h, pc.max_depth);
            if (g_sp == 0u) break;
            r = g_stack[--g_sp];
        }
        film_add(batch_pixel, g_radiance);
    }
    count_add(STAT_PRIMARY_RAYS, rays_by_kind[RAY_PRIMARY]);
    count_add(STAT_REFLECT_RAYS, rays_by_kind[RAY_REFLECT]);
    count_add(STAT_REFRACT_RAYS, rays_by_kind[RAY_REFRACT]);
    count_add(STAT_SHADOW_RAYS, g_shadow_rays);
}
