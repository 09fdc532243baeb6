// The Whitted integrator, shared by both architectures: camera rays, and the
// shading of one ray of the ray tree. Entry files supply three hooks, which is
// the only place their control flow differs:
//   on_radiance      adds to a pixel (megakernel: a local sum; wavefront: an atomic add)
//   on_shadow_ray    an occlusion test (megakernel: traced now; wavefront: shadow queue)
//   on_secondary_ray a reflected or refracted ray (megakernel: its stack; wavefront: queues)
#ifndef VKWAVE_INTEGRATOR_GLSL
#define VKWAVE_INTEGRATOR_GLSL
#include "camera.glsl"
#include "lights.glsl"

void on_radiance(uint pixel, vec3 value);
void on_secondary_ray(RayWorkItem item, uint kind);

uint ray_depth(uint id) { return uint(findMSB(id)); }

uint ray_kind(uint id) {
    return id == 1u ? RAY_PRIMARY : ((id & 1u) == 0u ? RAY_REFLECT : RAY_REFRACT);
}

// One random stream per (pixel, sample, ray of the tree): both architectures
// draw the same numbers for the same ray, so they make the same image.
uint ray_rng(uint global_pixel, uint id) {
    return pcg_hash(rng_init(global_pixel, pc.sample_index, frame.film.w) ^ pcg_hash(id + 0x9e3779b9u));
}

// The camera ray of batch pixel `batch_pixel` for this sample pass.
RayWorkItem camera_ray(uint batch_pixel) {
    uint x = batch_pixel % frame.film.x;
    uint y = batch_pixel / frame.film.x + pc.first_row;
    uint rng = ray_rng(y * frame.film.x + x, 0u);
    vec2 jitter = stratified_jitter(pc.sample_index, frame.film.z, rng);
    RayWorkItem r;
    r.origin = frame.eye.xyz;
    r.pixel = batch_pixel;
    r.dir = camera_ray_dir(vec2(x, y) + jitter);
    thin_lens(r.origin, r.dir, rng);
    r.id = 1u;
    r.throughput = vec3(1.0);
    r.pad0 = 0u;
    return r;
}

void spawn(RayWorkItem parent, vec3 origin, vec3 dir, vec3 throughput, uint kind) {
    if (max(throughput.r, max(throughput.g, throughput.b)) <= 0.0) return;
    RayWorkItem c;
    c.origin = origin;
    c.pixel = parent.pixel;
    c.dir = dir;
    c.id = parent.id * 2u + (kind == RAY_REFRACT ? 1u : 0u);
    c.throughput = parent.throughput * throughput;
    c.pad0 = 0u;
    on_secondary_ray(c, kind);
}

// Shades ray r with its closest hit h: background on a miss; otherwise the
// emission, direct light through shadow rays for the opaque part, and the
// mirror / dielectric children while the tree is shallower than max_depth.
void shade(RayWorkItem r, Hit h, uint max_depth) {
    if (h.prim == NO_HIT) {
        on_radiance(r.pixel, r.throughput * frame.background.rgb);
        return;
    }
    Surface s = surface_at(h, r.origin, r.dir);
    GpuMaterial m = material_at(materials[s.material], s.p);
    vec3 le = emitted(m, s.front);
    if (max(le.r, max(le.g, le.b)) > 0.0) on_radiance(r.pixel, r.throughput * le);
    uint x = r.pixel % frame.film.x;
    uint y = r.pixel / frame.film.x + pc.first_row;
    uint rng = ray_rng(y * frame.film.x + x, r.id);
    bool children = ray_depth(r.id) + 1u < max_depth;
    vec3 wo = -r.dir;
    float cos_i = max(dot(s.ns, wo), 0.0);
    float transmission = clamp(m.params.w, 0.0, 1.0);
    if (transmission > 0.0) {
        // Dielectric: exact Fresnel split into a reflected and a refracted ray.
        float ior = max(m.params.z, 1.0001);
        float eta = s.front ? ior : 1.0 / ior;
        float f = fresnel_dielectric(cos_i, eta);
        if (children) {
            spawn(r, offset_ray(s.p, s.ng), reflect(r.dir, s.ns), vec3(transmission * f), RAY_REFLECT);
            if (f < 1.0) {
                vec3 tint = m.base_color.rgb;
                spawn(r, offset_ray(s.p, -s.ng), refract_dir(r.dir, s.ns, eta),
                      tint * (transmission * (1.0 - f)), RAY_REFRACT);
            }
        }
        if (transmission >= 1.0) return;
    } else if (is_mirror(m)) {
        if (children) {
            spawn(r, offset_ray(s.p, s.ng), reflect(r.dir, s.ns), fresnel_schlick(m.base_color.rgb, cos_i), RAY_REFLECT);
        }
        return;
    }
    direct_light(s, m, wo, r.throughput * (1.0 - transmission), r.pixel, rng);
}

#endif
