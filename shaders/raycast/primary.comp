#version 460
// Benchmark pass 1 of 2: camera rays and closest hit only, one GpuHitRecord per
// pixel of the batch, so primary-ray throughput is timed on its own. Same
// camera and traversal code as the megakernel.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

#include "camera.glsl"
#include "traverse.glsl"
#include "counters.glsl"

void main() {
    uvec2 gid = gl_GlobalInvocationID.xy;
    bool in_batch = gid.x < frame.film.x && gid.y < pc.rows;
    uint primary_rays = 0u;
    if (in_batch) {
        uint px_y = gid.y + pc.first_row;
        uint pixel = px_y * frame.film.x + gid.x;
        uint rng = rng_init(pixel, pc.sample_index, frame.film.w);
        vec2 jitter = stratified_jitter(pc.sample_index, frame.film.z, rng);
        vec3 o = frame.eye.xyz;
        vec3 d = camera_ray_dir(vec2(gid.x, px_y) + jitter);
        primary_rays = 1u;
        Hit h = trace(o, d, 0.0, 1e30, false);
        GpuHitRecord rec;
        rec.origin = o;
        rec.dir = d;
        rec.prim = h.prim;
        rec.t = h.t;
        rec.u = h.u;
        rec.v = h.v;
        rec.pixel = pixel;
        rec.pad0 = 0u;
        hit_records[gid.y * frame.film.x + gid.x] = rec;
    }
    count_add(STAT_PRIMARY_RAYS, primary_rays);
}
