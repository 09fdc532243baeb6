#version 460
// Caustic photons (photons.glsl), one invocation per photon of this sample
// pass: a light picked by its power (the emissive triangles and spheres as
// one, by their luminance x area; each punctual light by what it emits, a
// spot up to its outer cone, a directional light through the disc of the
// scene's bounding sphere), a point and direction on it, then the photon
// followed through delta scatterings only (smooth mirrors and glass, picked
// as the path tracer picks them, by the same principled_pick). Where it
// arrives after at least one it is stored; it ends at the first non-delta
// pick, where the path tracer's own paths take over. The same traversal,
// surfaces, textures and BSDF as the integrators'.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "integrator.glsl"
#include "photons.glsl"

void on_radiance(uint pixel, vec3 value) {}
void on_shadow_ray(ShadowRayWorkItem item) {}
void on_secondary_ray(RayWorkItem item, uint kind) {}

// What punctual light i emits, as a luminance (src/render/scene_upload.rs:
// photon_power sums the same).
float punctual_photon_weight(uint i) {
    GpuLight l = lights[i];
    float lum = luminance(l.intensity.rgb);
    if (l.kind.x == LIGHT_DIRECTIONAL) return lum * PI * sq(frame.scene_sphere.w);
    if (l.kind.x == LIGHT_SPOT) return lum * 2.0 * PI * (1.0 - l.direction.w);
    return lum * 4.0 * PI;
}

// Direction about axis n at cosine ct and azimuth 2 pi u.
vec3 around(vec3 n, float ct, float u) {
    Frame f = frame_from(n);
    float st = sqrt(max(0.0, 1.0 - ct * ct));
    float phi = 2.0 * PI * u;
    return to_world(f, vec3(st * cos(phi), st * sin(phi), ct));
}

// Emits photon i: origin, direction, its power over the lights' photon
// power W (frame.photon.y) and the range of a punctual light (0: none).
bool emit_photon(inout uint rng, out vec3 o, out vec3 d, out vec3 beta, out float range) {
    range = 0.0;
    uint punctual = frame.counts.x;
    float w_em = frame.counts.y > 0u ? PI * frame.lens.z : 0.0;
    float total = w_em;
    for (uint j = 0u; j < punctual; ++j) total += punctual_photon_weight(j);
    if (!(total > 0.0)) return false;
    vec3 u = sample_pick_2d(rng);
    vec2 ud = sample_2d(rng);
    float pick = u.x * total;
    if (pick < w_em) {
        // An emitter (pick_emitter's power-times-area pick), a point on it
        // by area and a cosine-weighted direction from the side it emits
        // on (a two-sided one: either, by a coin).
        GpuEmitter e = emitters[pick_emitter(pick / w_em, frame.counts.y)];
        vec3 lp, nl, tex;
        uint mat;
        float area;
        emitter_point(e, u.yz, lp, nl, tex, mat, area);
        GpuMaterial m = MATERIAL(mat);
        float sides = 1.0;
        if (m.flags.x != 0u) {
            sides = 2.0;
            if (sample_1d(rng) < 0.5) nl = -nl;
        }
        d = around(nl, sqrt(ud.x), ud.y);
        o = offset_ray(lp, nl);
        // Le cos / (P(light) P(e) / area * cos / pi / sides)
        beta = m.emission.rgb * tex * (PI * area * sides * total / (w_em * e.pdf));
    } else {
        pick -= w_em;
        uint j = 0u;
        float w = 0.0;
        for (; j < punctual; ++j) {
            w = punctual_photon_weight(j);
            if (pick < w || j + 1u == punctual) break;
            pick -= w;
        }
        if (!(w > 0.0)) return false;
        GpuLight l = lights[j];
        float p_light = w / total;
        if (l.kind.x == LIGHT_DIRECTIONAL) {
            // A point on the bounding sphere's disc across the light.
            float r = frame.scene_sphere.w;
            Frame f = frame_from(l.direction.xyz);
            float rr = r * sqrt(ud.x), phi = 2.0 * PI * ud.y;
            o = frame.scene_sphere.xyz + to_world(f, vec3(rr * cos(phi), rr * sin(phi), -1.001 * r));
            d = l.direction.xyz;
            beta = l.intensity.rgb * (PI * r * r / p_light);
        } else if (l.kind.x == LIGHT_SPOT) {
            float ct = 1.0 - ud.x * (1.0 - l.direction.w);
            d = around(l.direction.xyz, ct, ud.y);
            o = l.position.xyz;
            beta = l.intensity.rgb
                 * (smoothstep(l.direction.w, l.intensity.w, ct) * 2.0 * PI * (1.0 - l.direction.w) / p_light);
            range = l.position.w;
        } else {
            d = around(vec3(0.0, 0.0, 1.0), 1.0 - 2.0 * ud.x, ud.y);
            o = l.position.xyz;
            beta = l.intensity.rgb * (4.0 * PI / p_light);
            range = l.position.w;
        }
    }
    beta /= frame.photon.y;
    return max3(beta) > 0.0;
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= frame.photon_counts.x) return;
    // One stream per photon; the sample pass picks its point of it.
    uint rng = rng_init(i, 0x6a09e667u, frame.film.w);
    vec3 o, d, beta;
    float range;
    if (!emit_photon(rng, o, d, beta, range)) return;
    // The photon's wavelength once a dispersive dielectric gave it one
    // (spectral.glsl: in the bits of a ray id).
    uint spectral_id = 0u;
    // A photon stored after k delta scatterings serves a path-tracer vertex
    // whose caustic path (that vertex, k delta vertices, the light) fits in
    // --max-depth: k <= max_depth - 2.
    for (uint k = 0u; k + 2u <= pc.max_depth; ++k) {
        Hit h = trace(o, d, 0.0, 1e30, false);
        if (h.prim == NO_HIT) return;
        if (k == 0u) beta *= range_window(h.t, range);
        Surface s = surface_at(h, o, d);
        GpuMaterial m = material_at(MATERIAL(s.material), s.p);
        apply_textures(s, m);
        if ((m.flags.w & MATERIAL_UNLIT) != 0u) return;
        // Beer-Lambert inside a solid dielectric, as shade_path.
        if (!s.front && m.params.w > 0.0 && (m.flags.w & MATERIAL_THIN) == 0u) {
            beta *= exp(-m.volume.rgb * h.t);
        }
        if (MAT_DISPERSION) disperse(spectral_id, beta, m, rng);
        Frame fr = shading_frame(s);
        vec3 wo = to_local(fr, -d);
        Principled p = principled_from(m, s.front, wo, to_local(fr, s.nc));
        if (k > 0u && !principled_all_delta(p)) photon_store(s.p, s.ng, -d, beta, k);
        BsdfSample bs;
        bool eval;
        // A non-delta pick (eval, or the Lambertian path's density) ends it.
        if (!principled_pick(p, wo, sample_pick_2d(rng), bs, eval) || eval || bs.pdf > 0.0) return;
        vec3 wi = to_world(fr, bs.wi);
        bool below = dot(wi, s.ng) < 0.0;
        if (below != bs.transmit) return;
        // The path tracer's refraction weight carries radiance's 1 / eta^2;
        // power does not change across the interface.
        beta *= bs.weight * (bs.transmit && !p.thin ? p.eta * p.eta : 1.0);
        o = offset_ray(s.p, below ? -s.ng : s.ng);
        d = wi;
    }
}
