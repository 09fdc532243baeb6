// The integrators, shared by both architectures: camera rays, and the shading
// of one ray of the ray tree, by the classic Whitted tracer or by the path
// tracer (specialization constant INTEGRATOR_PATH). Entry files supply three
// hooks, which is the only place their control flow differs:
//   on_radiance      adds to a pixel (megakernel: a local sum; wavefront: an atomic add)
//   on_shadow_ray    an occlusion test (megakernel: traced now; wavefront: shadow queue)
//   on_secondary_ray a reflected or refracted ray (megakernel: its stack; wavefront: queues)
#ifndef VKWAVE_INTEGRATOR_GLSL
#define VKWAVE_INTEGRATOR_GLSL
#include "camera.glsl"
#include "lights.glsl"
#include "principled.glsl"
#include "env.glsl"
#include "radiosity.glsl"
#include "medium.glsl"
#include "photons.glsl"
#include "spectral.glsl"

void on_radiance(uint pixel, vec3 value);
void on_secondary_ray(RayWorkItem item, uint kind);

// The ray's place in the tree without the caustic flag and the wavelength
// (types.glsl: RAY_TREE_MASK; without caustics and dispersion there are none).
uint ray_tree(uint id) { return (SCENE_HAS_CAUSTICS || MAT_DISPERSION) ? id & RAY_TREE_MASK : id; }

uint ray_depth(uint id) { return uint(findMSB(ray_tree(id))); }

uint ray_kind(uint id) {
    id = ray_tree(id);
    return id == 1u ? RAY_PRIMARY : ((id & 1u) == 0u ? RAY_REFLECT : RAY_REFRACT);
}

// The sampler state of a ray of the tree (sampler.glsl): one per (pixel, ray
// of the tree), the same in every sample pass, whose sample_index picks the
// point. Both architectures draw the same numbers for the same ray, so they
// make the same image.
uint ray_rng(uint global_pixel, uint id) {
    return pcg_hash(rng_init(global_pixel, 0x2545f491u, frame.film.w)
                    ^ pcg_hash(ray_tree(id) + 0x9e3779b9u));
}

// Image pixel index of a pixel of the current batch of rows.
uint global_pixel(uint batch_pixel) { return batch_pixel + pc.first_row * frame.film.x; }

// The camera ray of batch pixel `batch_pixel` for this sample pass.
RayWorkItem camera_ray(uint batch_pixel) {
    uint x = batch_pixel % frame.film.x;
    uint y = batch_pixel / frame.film.x + pc.first_row;
    uint rng = ray_rng(y * frame.film.x + x, 0u);
    vec2 jitter = sample_2d(rng);
    RayWorkItem r;
    camera_ray_at(vec2(x, y) + jitter, r.origin, r.dir);
    r.pixel = batch_pixel;
    thin_lens(r.origin, r.dir, rng);
    r.id = 1u;
    r.throughput = vec3(1.0);
    r.pdf = 0.0;
    return r;
}

// Queues the child of `parent` in direction dir, its throughput scaled by
// `weight`; pdf is the density dir was sampled with (0: delta or Whitted).
// The child keeps the parent's flags (the bits above RAY_TREE_MASK).
void spawn(RayWorkItem parent, vec3 origin, vec3 dir, vec3 weight, uint kind, float pdf) {
    if (max(weight.r, max(weight.g, weight.b)) <= 0.0) return;
    RayWorkItem c;
    c.origin = origin;
    c.pixel = parent.pixel;
    c.dir = dir;
    c.id = (ray_tree(parent.id) * 2u + (kind == RAY_REFRACT ? 1u : 0u)) | (parent.id ^ ray_tree(parent.id));
    c.throughput = parent.throughput * weight;
    c.pdf = pdf;
    on_secondary_ray(c, kind);
}

// AOVs (when the frame asks for them), recorded at each sample's guide
// vertex: the camera ray's hit, or, when that is a surface the eye sees
// through to something else (aov_see_through), the first hit after the chain
// of such surfaces. What a denoiser filters there is what the chain shows,
// so it must be guided by that, not by the mirror or the pane (OIDN's rule
// for its albedo and normal inputs). Recorded: the base colour times the
// chain's throughput (averaged over samples, the specular colour times the
// albedo seen) and the segment's length; the shading normal and a hit
// count; whether the vertex emits. Plain adds are safe: each pixel has one
// ray in a chain per sample pass (the path tracer follows one path; Whitted
// chains go through mirrors only, which make one child).
//
// A ray is in the chain when it is the camera ray or when its pdf is
// AOV_CHAIN_PDF (a delta child of a see-through vertex of the chain:
// negative, so the MIS tests, which ask for pdf > 0, read it as delta).
#define AOV_CHAIN_PDF -1.0

bool aov_chain(RayWorkItem r) { return ray_tree(r.id) == 1u || r.pdf < 0.0; }

// Scattering that is all ideal reflection or transmission, for the integrator
// at hand: the path tracer's delta mirror or glass; Whitted's mirror (its
// glass makes two children, so its chains stop at glass).
bool aov_see_through(GpuMaterial m) {
    if (INTEGRATOR_PATH) {
        bool smooth_ = m.params.y * m.params.y < ALPHA_DELTA;
        return smooth_ && (m.params.x >= 1.0 || m.params.w >= 1.0);
    }
    return is_mirror(m);
}

// The albedo the AOV records (what a denoiser divides by and multiplies
// back): the base colour, and for the path tracer's opaque dielectrics what
// the surface reflects in all, seen from wo: the base under the specular
// layer plus the layer's own directional albedo (OIDN's convention). On dark
// texture the layer dominates, and dividing by the base colour alone would
// blow its reflection up.
vec3 aov_albedo(GpuMaterial m, Surface s, vec3 wo) {
    vec3 base = m.base_color.rgb;
    float metallic = clamp(m.params.x, 0.0, 1.0);
    if (!INTEGRATOR_PATH || metallic >= 1.0 || m.params.w > 0.0) return base;
    Principled p = principled_from(m, s.front, vec3(0.0, 0.0, 1.0), vec3(0.0, 0.0, 1.0));
    vec3 el = layer_albedo(p, vec3(0.0, 0.0, clamp(dot(s.ns, wo), 0.0, 1.0)));
    return mix(base * (1.0 - el) + el, base, metallic);
}

// True when r's children continue the AOV chain (their pdf is to be
// AOV_CHAIN_PDF). `children` says whether r may have any (depth limit): if
// not, r's own hit is the guide vertex.
// Whether ray r is to record AOVs.
bool aov_wanted(RayWorkItem r) {
    return RECORD_AOV && (frame.counts.w & FRAME_AOV) != 0u && aov_chain(r);
}

// Adds a guide vertex to pixel's AOVs: its albedo (times the chain's
// throughput), distance and shading normal, and a hit.
void aov_add_vertex(uint pixel, vec3 albedo, float t, vec3 n) {
    uint base = AOV_ROWS * pixel;
    aov[base] += vec4(albedo, t);
    aov[base + 1u] += vec4(n, 1.0);
}

bool record_aov(RayWorkItem r, float t, Surface s, GpuMaterial m, bool children) {
    if (!aov_wanted(r)) return false;
    if (children && aov_see_through(m)) return true;
    uint base = AOV_ROWS * r.pixel;
    aov_add_vertex(r.pixel, aov_albedo(m, s, -r.dir) * r.throughput, t, s.ns);
    if (max3(emitted(m, s.front)) > 0.0) aov[base + 2u].z += 1.0;
    return false;
}

// KHR_materials_unlit: the base colour is what the ray sees, and the path
// ends there (no light is reflected, none is sampled). True when it was.
bool shade_unlit(RayWorkItem r, GpuMaterial m) {
    if ((m.flags.w & MATERIAL_UNLIT) == 0u) return false;
    on_radiance(r.pixel, r.throughput * m.base_color.rgb);
    return true;
}

// ---- Radiosity display -----------------------------------------------------
// The radiosity integrator is Whitted's ray tree with the solved radiosity
// in place of direct light (the classic two-pass method: radiosity for the
// diffuse transport, rays for the view-dependent specular part, so mirrors
// and glass, which the solve treats by their diffuse albedo, show what they
// reflect and transmit). A hit shows radiance B / pi: the welded vertices'
// values of the element it is in, interpolated with the barycentrics there
// (Gouraud), or the element's own with FRAME_RADIOSITY_FLAT. What radiosity
// did not mesh (planes, holed polygons) is black.
vec3 radiosity_at(Hit h) {
    if ((h.prim >> PRIM_KIND_SHIFT) != PRIM_TRIANGLE) return vec3(0.0);
    uint base = 4u * (h.prim & PRIM_INDEX_MASK);
    uvec3 t = uvec3(RADIOSITY_MAP(base), RADIOSITY_MAP(base + 1u), RADIOSITY_MAP(base + 2u));
    if (t.x == 0u) return vec3(0.0);
    uvec3 corners;
    vec3 w;
    uint local = rad_locate(t.x, h.u, h.v, corners, w);
    if ((frame.counts.w & FRAME_RADIOSITY_FLAT) != 0u) {
        return RADIOSITY_VALUE(RADIOSITY_MAP(t.z + local)).rgb;
    }
    return w.x * RADIOSITY_VALUE(RADIOSITY_MAP(t.y + corners.x)).rgb
         + w.y * RADIOSITY_VALUE(RADIOSITY_MAP(t.y + corners.y)).rgb
         + w.z * RADIOSITY_VALUE(RADIOSITY_MAP(t.y + corners.z)).rgb;
}

// The ideal specular part of Whitted's shading, shared with the radiosity
// display: a dielectric's exact Fresnel split into a reflected and a
// refracted ray, a mirror's reflection (children only while the tree is
// shallower than the limit). Returns the weight left for the surface's own
// shading: 1 - transmission, 0 for a mirror.
float spawn_ideal_specular(RayWorkItem r, Surface s, GpuMaterial m, bool children, float child_pdf) {
    float cos_i = max(dot(s.ns, -r.dir), 0.0);
    float transmission = clamp(m.params.w, 0.0, 1.0);
    if (transmission > 0.0) {
        float ior = max(m.params.z, 1.0001);
        float eta = s.front ? ior : 1.0 / ior;
        float f = fresnel_dielectric(cos_i, eta);
        if (children) {
            spawn(r, offset_ray(s.p, s.ng), reflect(r.dir, s.ns), vec3(transmission * f), RAY_REFLECT, 0.0);
            if (f < 1.0) {
                vec3 tint = m.base_color.rgb;
                spawn(r, offset_ray(s.p, -s.ng), refract_dir(r.dir, s.ns, eta),
                      tint * (transmission * (1.0 - f)), RAY_REFRACT, 0.0);
            }
        }
        return 1.0 - transmission;
    }
    if (is_mirror(m)) {
        if (children) {
            spawn(r, offset_ray(s.p, s.ng), reflect(r.dir, s.ns), fresnel_schlick(m.base_color.rgb, cos_i), RAY_REFLECT, child_pdf);
        }
        return 0.0;
    }
    return 1.0;
}

// Whitted: shades ray r with its closest hit h: background on a miss;
// otherwise the emission, direct light through shadow rays for the opaque
// part (the radiosity integrator: the solution instead of both), and the
// mirror / dielectric children while the tree is shallower than max_depth.
void shade_whitted(RayWorkItem r, Hit h, uint max_depth) {
    if (h.prim == NO_HIT) {
        on_radiance(r.pixel, r.throughput * env_radiance(r.dir));
        return;
    }
    Surface s = surface_at(h, r.origin, r.dir);
    GpuMaterial m = material_at(MATERIAL(s.material), s.p);
    apply_textures(s, m);
    bool children = ray_depth(r.id) + 1u < max_depth;
    float child_pdf = record_aov(r, h.t, s, m, children) ? AOV_CHAIN_PDF : 0.0;
    if (shade_unlit(r, m)) return;
    // Radiosity's solution holds what a surface emits (B = pi Le + ...).
    vec3 le = emitted(m, s.front);
    if (!INTEGRATOR_RADIOSITY && max(le.r, max(le.g, le.b)) > 0.0) on_radiance(r.pixel, r.throughput * le);
    if ((frame.counts.w & FRAME_GUIDE_ONLY) != 0u && child_pdf == 0.0) return;
    float rest = spawn_ideal_specular(r, s, m, children, child_pdf);
    if (rest <= 0.0) return;
    if (INTEGRATOR_RADIOSITY) {
        on_radiance(r.pixel, r.throughput * (rest / 3.14159265358979) * radiosity_at(h));
        return;
    }
    uint rng = ray_rng(global_pixel(r.pixel), r.id);
    direct_light(s, m, -r.dir, r.throughput * rest, r.pixel, rng);
}

// ---- Path tracing ----------------------------------------------------------
// Unidirectional, with next-event estimation to every light (punctual lights,
// emissive triangles and spheres, the environment) combined with BSDF
// sampling by multiple importance sampling (power heuristic), and Russian
// roulette from depth RR_DEPTH. A path ray whose continuation would pass
// max_depth is not traced, so next-event estimation at that vertex takes the
// full weight (no BSDF strategy exists there to share it with).
#define RR_DEPTH 3u

float power_heuristic(float a, float b) {
    float a2 = a * a;
    float b2 = b * b;
    return a2 + b2 > 0.0 ? a2 / (a2 + b2) : 0.0;
}

// The density with which next-event estimation samples the point where a ray
// from the previous vertex hit emissive primitive `prim` (solid angle, at
// distance t, cosine cos_l at the emitter): the same power-times-area pick as
// src/render/scene_upload.rs: emitters. 0 for primitives that are not emitters.
// n_l: the emitter's world normal there (the curved shapes' density
// varies with it).
float emitter_hit_pdf(uint prim, GpuMaterial m, float t, float cos_l, vec3 n_l) {
    uint kind = prim >> PRIM_KIND_SHIFT;
    // (Every shape but polygons is an emitter: src/render/scene_upload.rs.)
    GpuShape sh;
    uint shape_kind = ~0u;
    if (SCENE_HAS_SHAPES && kind == PRIM_SHAPE) {
        sh = shapes[prim & PRIM_INDEX_MASK];
        shape_kind = sh.info.x;
    }
    bool sampled_shape = shape_kind != ~0u && shape_kind != SHAPE_POLYGON;
    if ((kind != PRIM_TRIANGLE && kind != PRIM_SPHERE && !sampled_shape) || frame.lens.z <= 0.0) return 0.0;
    float sides = m.flags.x != 0u ? 2.0 : 1.0;
    float pick_per_area = luminance(m.emission.rgb) * sides / frame.lens.z;
    if (SCENE_HAS_CURVED_EMITTERS
        && (shape_kind == SHAPE_ELLIPSOID || shape_kind == SHAPE_CYLINDER || shape_kind == SHAPE_CONE)) {
        // Picked with the canonical area times |det M|^(2/3) for its area
        // (scene_upload.rs: emitters) and sampled uniformly in object
        // space: per world area, |det M|^(2/3) over the stretch here.
        float det = 1.0 / abs(determinant(mat3(sh.w2o0.xyz, sh.w2o1.xyz, sh.w2o2.xyz)));
        pick_per_area *= pow(det, 2.0 / 3.0) / shape_area_scale_world(sh, n_l);
    }
    return pick_per_area * t * t / max(cos_l, 1e-30);
}

// One next-event estimate from a path vertex: f cos L / pdf, MIS-weighted,
// queued as a shadow ray. wi_world must leave on the side (geometric and
// shading) its local z says.
// The shading frame at s: z the shading normal, x the anisotropy direction
// made orthogonal to it (any tangent without one).
Frame shading_frame(Surface s) {
    vec3 t = s.aniso - s.ns * dot(s.ns, s.aniso);
    if (dot(t, t) < 1e-12) return frame_from(s.ns);
    Frame f;
    f.n = s.ns;
    f.t = normalize(t);
    f.b = cross(f.n, f.t);
    return f;
}

// Next-event estimation and the path's continuation at a path vertex, in
// this order (the random numbers are drawn in it too): one shadow ray per
// punctual light, one to a power-sampled point on the emitters, one to the
// environment when it is sampled, each f cos L / pdf, MIS-weighted; then,
// unless this vertex is the last, the continuation by BSDF sampling with
// Russian roulette. One loop with one principled_eval call for all of them
// (each call site is a whole inlined copy of the BSDF, and in the
// megakernel each shadow-ray site one of the any-hit traversal). A shadow
// direction must leave on the side (geometric and shading) its local z
// says. `medium`: the vertex is a scattering point in the fog (s.p and s.ng
// only; fr's z is wo): the phase function takes the BSDF's place, with no
// cosine and no side to leave on. With fog, every shadow ray carries the
// fog's transmittance over its length.
//
// With fog, the light that the fog along r's segment (origin to its hit,
// length seg_len; seg_tp the throughput r entered it with) scatters from
// the punctual lights is estimated here by one equiangular sample per light
// (fog_equiangular), at every segment, in place of next-event estimation to
// them from the scattering points that distance sampling picks (those skip
// the punctual lights). `segment_only`: r ended (a miss, an unlit surface)
// and only its segment's samples are taken.
//
// With caustic photons (SCENE_HAS_CAUSTICS), `caustic_bounces` > 0 at a
// vertex that gathers them (photons.glsl; those of at most that many delta
// scatterings): the photons found come first, one iteration each through the
// same BSDF evaluation, their sum added once. A non-delta continuation
// marks the path RAY_DIFFUSED.
void scatter(RayWorkItem r, Surface s, Principled p, Frame fr, vec3 wo, bool last, bool chain,
             bool medium, float phase_g, bool enclosed, bool segment_only, vec3 seg_tp, float seg_len,
             uint caustic_bounces, inout uint rng) {
    bool phase = (SCENE_HAS_FOG || MAT_SCATTERING) && medium;
    // A medium vertex inside a scattering solid (`enclosed`) samples no
    // light: every shadow ray would end on the solid's own boundary. Its
    // continuation then counts what it reaches fully (pdf 0, as a delta
    // ray's), which keeps the estimate whole.
    bool no_nee = MAT_SCATTERING && enclosed;
    uint punctual = frame.counts.x;
    uint nee = punctual + 2u;
    // The equiangular samples' iterations, then the continuation's.
    uint cont = SCENE_HAS_FOG ? nee + punctual : nee;
    bool mis = !last;
    BsdfSample bs = BsdfSample(vec3(0.0), vec3(0.0), 0.0, false);
    bool continued = false;
    bool gathering = SCENE_HAS_CAUSTICS && caustic_bounces > 0u;
    PhotonQuery q;
    if (gathering) q = photon_query(s.p, s.ng, caustic_bounces);
    PhotonSum gathered = photon_sum_zero();
    // Photon iterations so far: iteration k is light sample k - g after them.
    uint g = 0u;
    for (uint k = 0u; k < cont + (last || segment_only ? 0u : 1u) + g; ++k) {
        vec3 wi_world, li, wi, target = vec3(0.0);
        float tmax = 1e30, pdf_l = 0.0;
        bool to_point = false, use_mis = false;
        bool photon = false;
        if (SCENE_HAS_CAUSTICS && gathering) {
            photon = photon_next(q, wi_world, li);
            if (photon) g++; else gathering = false;
        }
        uint i = photon ? 0u : k - g;
        if (no_nee && i < cont) continue;
        // A medium vertex leaves the punctual lights to the segments' samples;
        // a segment-only call takes nothing but those.
        // (Directional lights have no equiangular samples: a medium vertex
        // takes them, through a fog with bounds.)
        if (SCENE_HAS_FOG
            && (segment_only ? i < nee
                             : phase && i < punctual && lights[i].kind.x != LIGHT_DIRECTIONAL)) continue;
        // An equiangular sample of the segment's fog towards punctual light
        // i - nee: the same light evaluation as a vertex's, from the point
        // drawn on the segment, through the phase function.
        bool eq = SCENE_HAS_FOG && i >= nee && i < cont;
        // The punctual light of a light sample or an equiangular one, read
        // once for both uses.
        GpuLight light = GpuLight(vec4(0.0), vec4(0.0), vec4(0.0), uvec4(0u));
        if (!photon && (i < punctual || eq)) light = lights[eq ? i - nee : i];
        vec3 from = s.p;
        vec3 base = r.throughput;
        if (photon) {
            // (wi_world and li from photon_next.)
        } else if (eq) {
            float t, pdf_t, travelled;
            float u = sample_1d(rng);
            if (!fog_equiangular(light, r.origin, r.dir, seg_len, u, t, pdf_t, travelled)) continue;
            from = r.origin + t * r.dir;
            // sigma_s there and the transmittance up to it (through a
            // density grid, the value there and ratio tracking).
            base = FOG_GRID ? seg_tp * frame.fog_albedo.rgb * fog_sigma_t(from)
                                  * fog_transmittance(r.origin, r.dir, t, rng)
                            : seg_tp * frame.fog_albedo.rgb * frame.fog.rgb * exp(-frame.fog.rgb * travelled);
            pdf_l = pdf_t;
        }
        if (photon) {
        } else if (i < punctual || eq) {
            if (!punctual_light_of(light, from, wi_world, tmax, li)) continue;
        } else if (i == punctual) {
            if (frame.counts.y == 0u) continue;
            vec3 u = sample_pick_2d(rng);
            if (!sample_emitter(s.p, u, wi_world, li, pdf_l, target)) continue;
            to_point = true;
            use_mis = mis;
        } else if (i < nee) {
            if (!env_sampled()) continue;
            vec2 u = sample_2d(rng);
            li = env_sample(u, wi_world, pdf_l);
            if (!(pdf_l > 0.0 && max3(li) > 0.0)) continue;
            use_mis = mis;
        } else {
            vec3 u = sample_pick_2d(rng);
            bool eval;
            if (phase) {
                bs.wi = hg_sample(phase_g, u.yz);
                eval = true;
            } else if (!principled_pick(p, wo, u, bs, eval)) {
                break;
            }
            continued = !eval;
            if (!eval) break;
        }
        bool by_phase = phase || eq;
        if (i < cont) {
            wi = to_local(fr, wi_world);
            if (!by_phase && (wi.z < 0.0) != (dot(wi_world, s.ng) < 0.0)) continue;
        } else {
            wi = bs.wi;
        }
        float pdf_bsdf;
        vec3 f;
        if (by_phase) {
            // cos = dot(wo, wi) with wo = -r.dir (a medium vertex's frame
            // has z = wo).
            pdf_bsdf = hg_phase(i < cont ? dot(-r.dir, wi_world) : wi.z, phase_g);
            f = vec3(pdf_bsdf);
        } else {
            f = principled_eval(p, wo, wi, pdf_bsdf);
        }
        if (i == cont) {
            if (phase) {
                // Sampled exactly by its density: weight 1.
                bs.pdf = no_nee ? 0.0 : pdf_bsdf;
                bs.weight = vec3(1.0);
                bs.transmit = bs.wi.z < 0.0;
                continued = pdf_bsdf > 0.0;
            } else {
                continued = principled_sample_finish(bs, f, pdf_bsdf);
            }
            break;
        }
        if (max3(f) <= 0.0) continue;
        if (photon) {
            // A photon's power already holds its cosine at the surface.
            photon_sum_add(gathered, f * li);
            continue;
        }
        bool below = dot(wi_world, s.ng) < 0.0;
        float w = use_mis ? power_heuristic(pdf_l, pdf_bsdf) : 1.0;
        vec3 c = base * f * li * ((by_phase ? 1.0 : abs(wi.z)) * w / (pdf_l > 0.0 ? pdf_l : 1.0));
        vec3 o = eq ? from : (phase ? s.p : offset_ray(s.p, below ? -s.ng : s.ng));
        if (SCENE_HAS_FOG) {
            float dist = to_point ? length(target - o) : tmax;
            c *= fog_transmittance(o, to_point ? (target - o) / dist : wi_world, dist, rng);
            if (max3(c) <= 0.0) continue;
        }
        // One call site (the megakernel's on_shadow_ray only stores the item).
        emit_shadow_ray(o, to_point ? target - o : wi_world, to_point ? 1.0 - 1e-4 : tmax, c, r.pixel);
    }
    if (SCENE_HAS_CAUSTICS && g > 0u) {
        // The density estimate: sum f beta over the disc's area, times the
        // lights' photon power over the photons traced.
        float scale = frame.photon.y / (float(frame.photon_counts.x) * PI * q.r2);
        on_radiance(r.pixel, r.throughput * photon_sum_value(gathered) * scale);
    }
    if (!continued) return;
    vec3 wi = to_world(fr, bs.wi);
    bool below = dot(wi, s.ng) < 0.0;
    if (!phase && below != bs.transmit) return;
    if (SCENE_HAS_CAUSTICS && bs.pdf > 0.0) r.id |= RAY_DIFFUSED;
    vec3 weight = bs.weight;
    if (ray_depth(r.id) + 1u >= RR_DEPTH) {
        float survive = min(max3(r.throughput * weight), 1.0);
        if (sample_1d(rng) >= survive) return;
        weight /= survive;
    }
    spawn(r, phase ? s.p : offset_ray(s.p, below ? -s.ng : s.ng), wi, weight,
          bs.transmit ? RAY_REFRACT : RAY_REFLECT, chain && bs.pdf == 0.0 ? AOV_CHAIN_PDF : bs.pdf);
}

void shade_path(RayWorkItem r, Hit h, uint max_depth) {
    bool last = ray_depth(r.id) + 1u >= max_depth;
    uint rng = ray_rng(global_pixel(r.pixel), r.id);
    // With fog, the ray may scatter before it reaches h: a medium vertex,
    // which goes through the same scatter() as a surface's (one call site).
    // Whatever r does, its segment's in-scattering from the punctual lights
    // is sampled there too (segment_only where r goes no further).
    vec3 seg_tp = r.throughput;
    float seg_len = h.prim == NO_HIT ? 1e30 : h.t;
    float t_fog = -1.0;
    if (SCENE_HAS_FOG && !fog_sample(r, h, rng, t_fog)) return;
    bool in_fog = SCENE_HAS_FOG && t_fog >= 0.0;
    bool fog_lights = SCENE_HAS_FOG && frame.counts.x > 0u;
    bool segment_only = false;
    // Every path defines s, fr, wo and the material, and one principled_from
    // call below makes p from them on all of them. (Left undefined on the
    // paths that do not use them, they were carried over from the previous
    // ray of the megakernel's loop: then the BSDF's fields that a variant's
    // material parts fold to constants (no iridescence, no glass, ...) were
    // phis in NIR, and every lobe was compiled into the fog's kernels, 2.3x
    // the megakernel's IR.)
    Surface s = surface_none(r.origin, -r.dir);
    Frame fr = frame_from(-r.dir);
    vec3 wo = vec3(0.0, 0.0, 1.0);
    GpuMaterial m = material_none();
    bool lit = false;
    bool chain = false;
    uint caustic_bounces = 0u;
    // A medium vertex inside a scattering solid, and its phase function.
    bool enclosed = false;
    float phase_g = SCENE_HAS_FOG ? frame.fog.w : 0.0;
    if (in_fog) {
        s.p = r.origin + t_fog * r.dir;
        // The guide vertex of a sample that scatters in the fog is the
        // scattering point: the fog's albedo, a normal facing the eye, its
        // distance (so the denoisers filter the fog as they filter a
        // surface, instead of keeping it as background).
        if (aov_wanted(r)) aov_add_vertex(r.pixel, frame.fog_albedo.rgb * seg_tp, t_fog, -r.dir);
    } else if (h.prim == NO_HIT) {
        vec3 le = env_radiance(r.dir);
        if (max3(le) > 0.0) {
            float w = r.pdf > 0.0 ? power_heuristic(r.pdf, env_pdf(r.dir)) : 1.0;
            on_radiance(r.pixel, r.throughput * le * w);
        }
        if (!fog_lights) return;
        segment_only = true;
    } else {
        s = surface_at(h, r.origin, r.dir);
        GpuMaterial m0 = MATERIAL(s.material);
        m = material_at(m0, s.p);
        apply_textures(s, m);
        // A ray that reaches a scattering solid's back face travelled inside
        // its medium: it may scatter there first (a medium vertex, as the
        // fog's), else it passes with the medium's transmittance in place
        // of the Beer-Lambert absorption below.
        bool passed = false;
        if (MAT_SCATTERING && !s.front && m.params.w > 0.0 && (m.flags.w & MATERIAL_THIN) == 0u
            && (m.medium.x | m.medium.y) != 0u) {
            vec4 med = vec4(unpackHalf2x16(m.medium.x), unpackHalf2x16(m.medium.y));
            float t_med;
            if (!medium_distance(r.throughput, m.volume.rgb, med.rgb, h.t, sample_2d(rng), t_med)) return;
            enclosed = t_med >= 0.0;
            passed = !enclosed;
            if (enclosed) {
                phase_g = med.w;
                s.p = r.origin + t_med * r.dir;
                s.ng = -r.dir;
                s.ns = -r.dir;
                if (aov_wanted(r)) aov_add_vertex(r.pixel, med.rgb * seg_tp, t_med, -r.dir);
            }
        }
        if (!enclosed) chain = record_aov(r, h.t, s, m, !last);
        if (enclosed) {
            // (The medium vertex above.)
        } else if (shade_unlit(r, m)) {
            if (!fog_lights) return;
            segment_only = true;
        } else {
            // A ray that leaves a solid dielectric through its back face
            // travelled h.t inside it: Beer-Lambert absorption. (A
            // translucent solid's diffusely transmitted rays as well.)
            bool inside_solid = m.params.w > 0.0
                || (MAT_DIFFTRANS && unpackHalf2x16(m.dtrans.x).x > 0.0);
            if (!s.front && inside_solid && (m.flags.w & MATERIAL_THIN) == 0u && !passed) {
                r.throughput *= exp(-m.volume.rgb * h.t);
            }
            vec3 le = emitted(m, s.front);
            // A delta ray after a non-delta scattering: the light it reaches
            // is a caustic (the last non-delta vertex, delta ones, the
            // light), which the photons gathered at that vertex count.
            if (SCENE_HAS_CAUSTICS && (r.id & RAY_DIFFUSED) != 0u && r.pdf <= 0.0) le = vec3(0.0);
            if (max3(le) > 0.0) {
                float w = 1.0;
                if (r.pdf > 0.0) {
                    float pl = emitter_hit_pdf(h.prim, m0, h.t, abs(dot(s.ng, r.dir)), s.ng);
                    if (pl > 0.0) w = power_heuristic(r.pdf, pl);
                }
                on_radiance(r.pixel, r.throughput * le * w);
            }
            if ((frame.counts.w & FRAME_GUIDE_ONLY) != 0u && !chain) return;
            // (After the emission, which the path's wavelength does not weight.)
            if (MAT_DISPERSION) disperse(r.id, r.throughput, m, rng);
            fr = shading_frame(s);
            wo = to_local(fr, -r.dir);
            lit = true;
        }
    }
    Principled p = principled_from(m, s.front, wo, to_local(fr, s.nc));
    // Caustic photons are gathered at every vertex with a non-delta lobe:
    // those whose caustic path (this vertex, k delta ones, the light) fits
    // in max_depth.
    uint depth = ray_depth(r.id);
    if (SCENE_HAS_CAUSTICS && lit && depth + 3u <= max_depth && !principled_all_delta(p)) {
        caustic_bounces = max_depth - 2u - depth;
    }
    scatter(r, s, p, fr, wo, last, chain, in_fog || enclosed, phase_g, enclosed, segment_only, seg_tp,
            seg_len, caustic_bounces, rng);
}

void shade(RayWorkItem r, Hit h, uint max_depth) {
    if (INTEGRATOR_PATH) shade_path(r, h, max_depth);
    else shade_whitted(r, h, max_depth);
}

#endif
