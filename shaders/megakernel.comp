#version 460
// Megakernel: one dispatch per sample pass over a batch of pixel rows. Each
// invocation walks its pixel's whole ray tree depth first with a small stack of
// pending rays; the shadow rays a hit's shading makes wait in SHADOW_SLOTS
// slots and are traced right after it, from the main loop. Everything but
// this control flow lives in shaders/common (the wavefront includes the same).
//
// Why not trace each shadow ray where it is made, inside shade()'s light
// loop: that inlines an any-hit traversal with the whole shading state live
// across it (surface, material, BSDF, the loop's own), which compilers pay
// for with spills, and SwiftShader's Subzero with minutes and gigabytes (the
// Whitted Cornell megakernel: 64 s there that way, 1 s without the inner
// traversal). From the main loop, only the ray stack is live across either
// traversal. lavapipe keeps the inline form (SHADOW_SLOTS 0: its compile
// times could not tell the two apart; GpuScene::deferred_shadows). The radiance adds in the same order (shade() makes its
// emission's before its shadow rays'), but for the caustic photons' sum,
// which comes after them in scatter(). SHADOW_SLOTS 0 (lavapipe, or a scene
// with more lights than the slots the Rust side allows) keeps the inline
// trace.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "integrator.glsl"
#include "film.glsl"

vec3 g_radiance;
RayWorkItem g_stack[MAX_DEPTH_LIMIT + 1];
uint g_sp;
uint g_shadow_rays;
const uint SHADOW_ARRAY = SHADOW_SLOTS + uint(SHADOW_SLOTS == 0u);
ShadowRayWorkItem g_shadow[SHADOW_ARRAY];
uint g_ns;

void on_radiance(uint pixel, vec3 value) {
    g_radiance += value;
}

void trace_shadow(ShadowRayWorkItem item) {
    if (trace(item.origin, item.dir, 0.0, item.tmax, true).prim == NO_HIT) {
        g_radiance += item.contribution;
    }
}

void on_shadow_ray(ShadowRayWorkItem item) {
    g_shadow_rays += 1u;
    if (SHADOW_SLOTS == 0u) {
        trace_shadow(item);
    } else if (g_ns < SHADOW_SLOTS) {
        g_shadow[g_ns++] = item;
    } else {
        // (Never, with the slots the Rust side picks; counted if it were.)
        atomicAdd(stats[STAT_RAY_STACK_OVERFLOW], 1u);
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
        g_ns = 0u;
        RayWorkItem r = camera_ray(batch_pixel);
        while (true) {
            rays_by_kind[ray_kind(r.id)] += 1u;
            Hit h = trace(r.origin, r.dir, 0.0, 1e30, false);
            shade(r, h, pc.max_depth);
            if (SHADOW_SLOTS > 0u) {
                for (uint k = 0u; k < g_ns; ++k) trace_shadow(g_shadow[k]);
                g_ns = 0u;
            }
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
