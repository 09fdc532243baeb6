// Light emission and direct illumination: punctual lights (point, spot,
// directional) and emissive triangles sampled by power, each with a shadow ray.
#ifndef VKWAVE_LIGHTS_GLSL
#define VKWAVE_LIGHTS_GLSL
#include "surface.glsl"
#include "bsdf.glsl"
#include "rng.glsl"

// Radiance leaving an emitter towards the ray (single-sided unless double_sided).
vec3 emitted(GpuMaterial m, bool front) {
    return (front || m.flags.x != 0u) ? m.emission.rgb : vec3(0.0);
}

// glTF KHR_lights_punctual's recommended range window (smooth cut-off to 0 at range).
float range_window(float dist, float range) {
    if (range <= 0.0) return 1.0;
    float r = dist / range;
    float w = clamp(1.0 - r * r * r * r, 0.0, 1.0);
    return w * w;
}

// Picks an emitter with probability pdf (binary search over the inclusive CDF).
uint pick_emitter(float u, uint count) {
    uint lo = 0u, hi = count - 1u;
    while (lo < hi) {
        uint mid = (lo + hi) / 2u;
        if (emitters[mid].cdf < u) lo = mid + 1u; else hi = mid;
    }
    return lo;
}

// Called once per candidate light sample; defined by each entry file (the
// megakernel traces it at once, the wavefront appends it to the shadow queue).
void on_shadow_ray(ShadowRayWorkItem item);

// Direct light reflected towards wo at s, weighted by `weight`: one shadow ray
// per punctual light, plus one power-sampled point on the emissive triangles.
// Each becomes a ShadowRayWorkItem carrying what it adds when unoccluded.
void direct_light(Surface s, GpuMaterial m, vec3 wo, vec3 weight, uint pixel, inout uint rng) {
    vec3 o = offset_ray(s.p, s.ng);
    ShadowRayWorkItem item;
    item.origin = o;
    item.pixel = pixel;
    item.pad0 = 0u;
    uint light_count = frame.counts.x;
    for (uint i = 0u; i < light_count; ++i) {
        GpuLight l = lights[i];
        vec3 wi;
        float tmax;
        vec3 li = l.intensity.rgb;
        if (l.kind.x == LIGHT_DIRECTIONAL) {
            wi = -l.direction.xyz;
            tmax = 1e30;
        } else {
            vec3 to_light = l.position.xyz - s.p;
            float dist2 = dot(to_light, to_light);
            float dist = sqrt(dist2);
            wi = to_light / dist;
            tmax = dist;
            li *= range_window(dist, l.position.w) / dist2;
            if (l.kind.x == LIGHT_SPOT) {
                float cd = dot(-wi, l.direction.xyz);
                li *= smoothstep(l.direction.w, l.intensity.w, cd);
            }
        }
        float cos_s = dot(s.ns, wi);
        if (cos_s <= 0.0 || dot(s.ng, wi) <= 0.0 || max(li.r, max(li.g, li.b)) <= 0.0) continue;
        item.dir = wi;
        item.tmax = tmax;
        item.contribution = weight * bsdf_eval(m, s.ns, wo, wi) * li * cos_s;
        on_shadow_ray(item);
    }
    uint emitter_count = frame.counts.y;
    if (emitter_count > 0u) {
        float u0 = rng_next(rng);
        float u1 = rng_next(rng);
        float u2 = rng_next(rng);
        GpuEmitter e = emitters[pick_emitter(u0, emitter_count)];
        vec3 lp, nl;
        uint light_material;
        uint eindex = e.prim & PRIM_INDEX_MASK;
        if ((e.prim >> PRIM_KIND_SHIFT) == PRIM_TRIANGLE) {
            GpuTriangle tri = triangles[eindex];
            float su = sqrt(u1);
            lp = tri.v0 + tri.e1.xyz * (su * (1.0 - u2)) + tri.e2.xyz * (su * u2);
            nl = normalize(cross(tri.e1.xyz, tri.e2.xyz));
            light_material = tri.material;
        } else {
            // Uniform point on the sphere's surface (area measure).
            GpuSphere sp = spheres[eindex];
            float z = 1.0 - 2.0 * u1;
            float rxy = sqrt(max(0.0, 1.0 - z * z));
            float phi = 2.0 * PI * u2;
            nl = vec3(rxy * cos(phi), rxy * sin(phi), z);
            lp = sp.center + sp.radius * nl;
            light_material = sp.material;
        }
        vec3 to_light = lp - s.p;
        float dist2 = dot(to_light, to_light);
        vec3 wi = to_light * inversesqrt(dist2);
        float cos_l = dot(nl, -wi);
        GpuMaterial lm = materials[light_material];
        vec3 le = emitted(lm, cos_l > 0.0);
        vec3 nl_facing = cos_l > 0.0 ? nl : -nl;
        cos_l = abs(cos_l);
        float cos_s = dot(s.ns, wi);
        if (cos_s > 0.0 && dot(s.ng, wi) > 0.0 && cos_l > 1e-7 && max(le.r, max(le.g, le.b)) > 0.0) {
            // Shadow ray to just short of the sampled point (parameter 1 - eps of lp - o).
            vec3 lo = offset_ray(lp, nl_facing);
            float pdf_solid = e.pdf / e.area * dist2 / cos_l;
            item.dir = lo - o;
            item.tmax = 1.0 - 1e-4;
            item.contribution = weight * bsdf_eval(m, s.ns, wo, wi) * le * cos_s / pdf_solid;
            on_shadow_ray(item);
        }
    }
}

#endif
