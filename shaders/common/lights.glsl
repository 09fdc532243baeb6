// Light emission and direct illumination: punctual lights (point, spot,
// directional) and emissive triangles sampled by power, each with a shadow ray.
#ifndef VKWAVE_LIGHTS_GLSL
#define VKWAVE_LIGHTS_GLSL
#include "surface.glsl"
#include "bsdf.glsl"
#include "sampler.glsl"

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
// megakernel keeps it for its main loop's trace, the wavefront appends it to
// the shadow queue).
void on_shadow_ray(ShadowRayWorkItem item);

void emit_shadow_ray(vec3 origin, vec3 dir, float tmax, vec3 contribution, uint pixel) {
    ShadowRayWorkItem item;
    item.origin = origin;
    item.pixel = pixel;
    item.dir = dir;
    item.tmax = tmax;
    item.contribution = contribution;
    item.pad0 = 0u;
    on_shadow_ray(item);
}

// Punctual light i seen from p: unit direction wi towards it, the shadow
// ray's tmax, and the radiance-like term li (intensity / distance^2 with the
// range window and spot cone, or a directional light's irradiance). False
// when it adds nothing.
bool punctual_light_of(GpuLight l, vec3 p, out vec3 wi, out float tmax, out vec3 li) {
    li = l.intensity.rgb;
    if (l.kind.x == LIGHT_DIRECTIONAL) {
        wi = -l.direction.xyz;
        tmax = 1e30;
    } else {
        vec3 to_light = l.position.xyz - p;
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
    return max(li.r, max(li.g, li.b)) > 0.0;
}

// The same for lights[i] (the caller that has the light already passes it:
// every storage-buffer read site is a loop over the lanes on lavapipe).
bool punctual_light(uint i, vec3 p, out vec3 wi, out float tmax, out vec3 li) {
    return punctual_light_of(lights[i], p, wi, tmax, li);
}

// The canonical ellipsoid's, cylinder's and cone's surface areas (shapes.glsl:
// the unit sphere; radius 1, y in [-1, 1] with both caps; apex at y = 1,
// base radius 1 at y = -1 with its cap, slant sqrt(5)).
float curved_shape_area(uint kind) {
    return kind == SHAPE_ELLIPSOID ? 4.0 * PI : (kind == SHAPE_CYLINDER ? 6.0 * PI : PI * (1.0 + sqrt(5.0)));
}

// How much shape sh's object-to-world map stretches areas at a point whose
// object-space unit normal is n_obj: |det M| |M^-T n_obj|, with M^-T the
// world-to-object rows' transpose.
float shape_area_scale(GpuShape sh, vec3 n_obj) {
    mat3 rows_t = mat3(sh.w2o0.xyz, sh.w2o1.xyz, sh.w2o2.xyz);
    return length(rows_t * n_obj) / abs(determinant(rows_t));
}

// The same from the world normal n_world at the point: |det M| / |M^T n_world|.
float shape_area_scale_world(GpuShape sh, vec3 n_world) {
    mat3 rows_t = mat3(sh.w2o0.xyz, sh.w2o1.xyz, sh.w2o2.xyz);
    return 1.0 / (abs(determinant(rows_t)) * length(inverse(rows_t) * n_world));
}

// A point on emitter e, uniform by area (u): its position, the geometric
// normal (a triangle's front side, a sphere's or a box's outside, a disk's
// +y), the emissive texture's scale there, the emitter's material and
// `area`: the emitter's pick probability over the point's density per unit
// area is e.pdf / area (e.area, but for an ellipsoid, cylinder or cone,
// whose transform stretches their areas unevenly: they are sampled
// uniformly in object space, and area is the canonical area times the
// stretch at the point).
void emitter_point(GpuEmitter e, vec2 u, out vec3 lp, out vec3 nl, out vec3 tex, out uint light_material,
                   out float area) {
    uint eindex = e.prim & PRIM_INDEX_MASK;
    uint ekind = e.prim >> PRIM_KIND_SHIFT;
    tex = vec3(1.0);
    area = e.area;
    // (Emitters are triangles, spheres and every shape but polygons:
    // without spheres and shapes, triangles only.)
    if (SCENE_HAS_SHAPES && ekind == PRIM_SHAPE) {
        // Uniform in object space, which the affine object-to-world map
        // keeps uniform by area within a plane (a disk; the box's faces are
        // picked by their world areas); curved shapes take their stretch
        // at the point into `area`.
        GpuShape sh = shapes[eindex];
        mat3 o2w = inverse(transpose(mat3(sh.w2o0.xyz, sh.w2o1.xyz, sh.w2o2.xyz)));
        vec3 po, no;
        uint kind = sh.info.x;
        if (SCENE_HAS_CURVED_EMITTERS && (kind == SHAPE_ELLIPSOID || kind == SHAPE_CYLINDER || kind == SHAPE_CONE)) {
            float total = curved_shape_area(kind);
            float t = u.x * total;
            float phi = 2.0 * PI * u.y;
            vec2 cs = vec2(cos(phi), sin(phi));
            if (kind == SHAPE_ELLIPSOID) {
                float z = 1.0 - 2.0 * u.x;
                float rxy = sqrt(max(0.0, 1.0 - z * z));
                no = vec3(rxy * cs.x, z, rxy * cs.y);
                po = no;
            } else if (kind == SHAPE_CYLINDER) {
                // The side (4 pi), then the caps (pi each), by u.x.
                if (t < 4.0 * PI) {
                    no = vec3(cs.x, 0.0, cs.y);
                    po = vec3(cs.x, t / (2.0 * PI) - 1.0, cs.y);
                } else {
                    float f = (t - 4.0 * PI) / PI;
                    float side = f < 1.0 ? -1.0 : 1.0;
                    float r = sqrt(clamp(fract(f), 0.0, 1.0));
                    no = vec3(0.0, side, 0.0);
                    po = vec3(r * cs.x, side, r * cs.y);
                }
            } else {
                // The side (pi sqrt 5: uniform by area, the radius grows
                // with the distance from the apex as sqrt of the share),
                // then the base (pi).
                float side_area = PI * sqrt(5.0);
                if (t < side_area) {
                    float s = sqrt(t / side_area);
                    po = vec3(s * cs.x, 1.0 - 2.0 * s, s * cs.y);
                    no = normalize(vec3(2.0 * cs.x, 1.0, 2.0 * cs.y));
                } else {
                    float r = sqrt(clamp((t - side_area) / PI, 0.0, 1.0));
                    po = vec3(r * cs.x, -1.0, r * cs.y);
                    no = vec3(0.0, -1.0, 0.0);
                }
            }
            area = total * shape_area_scale(sh, no);
        } else if (kind == SHAPE_DISK) {
            // The unit disk with its hole.
            float inner = sh.params.x;
            float r = sqrt(mix(inner * inner, 1.0, u.x));
            float phi = 2.0 * PI * u.y;
            po = vec3(r * cos(phi), 0.0, r * sin(phi));
            no = vec3(0.0, 1.0, 0.0);
        } else {
            // [-1, 1]^3: the pair of faces across axis k by their areas,
            // then the side and the point within it, from u.x's rest.
            vec3 w = vec3(length(cross(o2w[1], o2w[2])), length(cross(o2w[2], o2w[0])),
                          length(cross(o2w[0], o2w[1])));
            float t = u.x * (w.x + w.y + w.z);
            uint k = t < w.x ? 0u : (t < w.x + w.y ? 1u : 2u);
            float lo = k == 0u ? 0.0 : (k == 1u ? w.x : w.x + w.y);
            float f = clamp((t - lo) / w[k], 0.0, 0.99999994) * 2.0;
            float side = f < 1.0 ? -1.0 : 1.0;
            float a = fract(f) * 2.0 - 1.0;
            float b = u.y * 2.0 - 1.0;
            po = k == 0u ? vec3(side, a, b) : (k == 1u ? vec3(b, side, a) : vec3(a, b, side));
            no = k == 0u ? vec3(side, 0.0, 0.0) : (k == 1u ? vec3(0.0, side, 0.0) : vec3(0.0, 0.0, side));
        }
        lp = o2w * (po - vec3(sh.w2o0.w, sh.w2o1.w, sh.w2o2.w));
        nl = shape_normal_to_world(sh, no);
        light_material = sh.info.y;
    } else if (!SCENE_HAS_SPHERES || ekind == PRIM_TRIANGLE) {
        GpuTriangle tri = TRIANGLE(eindex);
        float su = sqrt(u.x);
        float b1 = su * (1.0 - u.y);
        float b2 = su * u.y;
        lp = tri.v0 + tri.e1.xyz * b1 + tri.e2.xyz * b2;
        nl = normalize(cross(tri.e1.xyz, tri.e2.xyz));
        light_material = tri.material;
        // An emissive texture scales what the sampled point emits.
        uint etex = MATERIAL(light_material).textures.w;
        if (SCENE_HAS_TEXTURES && etex != NO_TEXTURE) tex = sample_view(etex, triangle_uv(eindex, b1, b2)).rgb;
    } else {
        // Uniform point on the sphere's surface (area measure).
        GpuSphere sp = spheres[eindex];
        float z = 1.0 - 2.0 * u.x;
        float rxy = sqrt(max(0.0, 1.0 - z * z));
        float phi = 2.0 * PI * u.y;
        nl = vec3(rxy * cos(phi), rxy * sin(phi), z);
        lp = sp.center + sp.radius * nl;
        light_material = sp.material;
    }
}

// A point on the emissive triangles, spheres, disks and boxes, picked by power (u.x) and
// uniformly by area (u.yz), seen from p: direction wi, the emitted radiance le
// towards p, the solid-angle density, and `target`, the point just off the
// emitter that the shadow ray ends at. False when it adds nothing.
bool sample_emitter(vec3 p, vec3 u, out vec3 wi, out vec3 le, out float pdf_solid, out vec3 target) {
    GpuEmitter e = emitters[pick_emitter(u.x, frame.counts.y)];
    vec3 lp, nl, tex;
    uint light_material;
    float area;
    emitter_point(e, u.yz, lp, nl, tex, light_material, area);
    vec3 to_light = lp - p;
    float dist2 = dot(to_light, to_light);
    wi = to_light * inversesqrt(dist2);
    float cos_l = dot(nl, -wi);
    le = emitted(MATERIAL(light_material), cos_l > 0.0) * tex;
    target = offset_ray(lp, cos_l > 0.0 ? nl : -nl);
    cos_l = abs(cos_l);
    pdf_solid = e.pdf / area * dist2 / max(cos_l, 1e-30);
    return cos_l > 1e-7 && max(le.r, max(le.g, le.b)) > 0.0;
}

// Whitted direct light reflected towards wo at s, weighted by `weight`: one
// shadow ray per punctual light, plus one power-sampled point on the emissive
// triangles, spheres, disks and boxes, with the Blinn-Phong BRDF. A material with diffuse
// transmission (KHR_materials_diffuse_transmission, factor dt) also lets
// the light from behind through, Lambertian, its diffuse part split as the
// path tracer's is: (1 - dt) reflected, dt transmitted in its own colour.
void direct_light(Surface s, GpuMaterial m, vec3 wo, vec3 weight, uint pixel, inout uint rng) {
    float dt = 0.0;
    vec3 kt = vec3(0.0);
    if (MAT_DIFFTRANS) {
        vec2 fr = unpackHalf2x16(m.dtrans.x);
        dt = clamp(fr.x, 0.0, 1.0);
        vec3 color = clamp(vec3(fr.y, unpackHalf2x16(m.dtrans.y)), vec3(0.0), vec3(1.0));
        // phong_eval's diffuse term, on the far side.
        kt = phong_kd(m, color) * (dt * INV_PI);
    }
    vec3 o_front = offset_ray(s.p, s.ng);
    uint light_count = frame.counts.x;
    // One loop over the punctual lights and then the emitter sample, with
    // one emit_shadow_ray call (one inlined copy of what it calls).
    uint samples = light_count + (frame.counts.y > 0u ? 1u : 0u);
    for (uint i = 0u; i < samples; ++i) {
        vec3 wi, li, dir;
        float tmax;
        bool emitter = i >= light_count;
        float pdf_solid = 1.0;
        vec3 target = vec3(0.0);
        if (!emitter) {
            if (!punctual_light(i, s.p, wi, tmax, li)) continue;
            dir = wi;
        } else {
            vec3 u = sample_pick_2d(rng);
            if (!sample_emitter(s.p, u, wi, li, pdf_solid, target)) continue;
        }
        float cos_s = dot(s.ns, wi);
        bool back = MAT_DIFFTRANS && dt > 0.0 && cos_s < 0.0 && dot(s.ng, wi) < 0.0;
        if (!back && (cos_s <= 0.0 || dot(s.ng, wi) <= 0.0)) continue;
        vec3 o = back ? offset_ray(s.p, -s.ng) : o_front;
        if (emitter) {
            // Shadow ray to just short of the sampled point (parameter 1 - eps of target - o).
            dir = target - o;
            tmax = 1.0 - 1e-4;
        }
        vec3 f = back ? kt : phong_eval(m, s.ns, wo, wi, 1.0 - dt);
        vec3 c = weight * f * li * abs(cos_s);
        if (emitter) c = c / pdf_solid;
        emit_shadow_ray(o, dir, tmax, c, pixel);
    }
}

#endif
