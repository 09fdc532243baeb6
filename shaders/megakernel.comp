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

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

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

// Persistent lanes (Aila & Laine 2009's dynamic fetch): the dispatch has
// fewer invocations than the batch has pixels (MEGAKERNEL_PIXELS_PER_LANE in
// src/render/megakernel.rs), and a lane whose path (or ray tree) has ended
// takes the batch's next pixel from the STAT_NEXT_PIXEL counter, one atomic
// per subgroup. The lanes of a subgroup so stay busy until the batch runs
// out, instead of waiting, as one pixel a lane would, for the subgroup's
// longest path. The pixels are those taking this pass's sample (with
// --adaptive, only the live ones: film.glsl's sampled_pixel). Each is still
// shaded once a pass with the same random numbers, so the image is the
// one-pixel-a-lane image bit for bit.
void main() {
    uint pixels = sampled_pixels();
    uint rays_by_kind[3] = uint[3](0u, 0u, 0u);
    g_shadow_rays = 0u;
    uint batch_pixel = 0u;
    bool live = false;
    while (true) {
        // Idle lanes wait until three quarters of the subgroup's are, then
        // take consecutive pixels together. (lavapipe, 8 lanes: a lane taking
        // one as soon as its path ended was as fast or up to 10% slower for
        // the path tracer, 10-15% slower for Whitted, whose camera rays then
        // went beside other pixels' reflections instead of beside each other.)
        uint idle = subgroupBallotBitCount(subgroupBallot(!live));
        uint lanes = subgroupBallotBitCount(subgroupBallot(true));
        bool want = !live && 4u * idle >= 3u * lanes;
        uint next = stats_take(STAT_NEXT_PIXEL, want);
        if (!live && !want) continue;
        if (!live) {
            if (next >= pixels) break;
            batch_pixel = sampled_pixel(next);
            g_radiance = vec3(0.0);
            g_ns = 0u;
            // The camera ray goes on the stack too, so that every ray the
            // loop traces comes from one place and none is carried around
            // the loop (the same speed; the cold compile 0-10% shorter).
            g_stack[0] = camera_ray(batch_pixel);
            g_sp = 1u;
            live = true;
        }
        RayWorkItem r = g_stack[--g_sp];
        rays_by_kind[ray_kind(r.id)] += 1u;
        Hit h = trace(r.origin, r.dir, 0.0, 1e30, false);
        shade(r, h, pc.max_depth);
        if (SHADOW_SLOTS > 0u) {
            for (uint k = 0u; k < g_ns; ++k) trace_shadow(g_shadow[k]);
            g_ns = 0u;
        }
        if (g_sp == 0u) {
            film_add(batch_pixel, g_radiance);
            live = false;
        }
    }
    count_add(STAT_PRIMARY_RAYS, rays_by_kind[RAY_PRIMARY]);
    count_add(STAT_REFLECT_RAYS, rays_by_kind[RAY_REFLECT]);
    count_add(STAT_REFRACT_RAYS, rays_by_kind[RAY_REFRACT]);
    count_add(STAT_SHADOW_RAYS, g_shadow_rays);
}
