// The path tracer's BSDF: the glTF 2.0 metallic-roughness model with its
// extensions (KHR_materials_specular, _transmission, _ior, _volume), built
// from three lobes in the shading frame (z = shading normal, on the side wo
// came from, so wo.z > 0):
//   reflection   GGX microfacets (Trowbridge-Reitz), height-correlated Smith
//                shadowing, Fresnel blended per the glTF spec: Schlick with
//                F0 = base colour for the metal, the specular layer's Schlick
//                for the opaque dielectric, exact Fresnel for transmissive ones
//   diffuse      Lambert under the dielectric layer, scaled by what the
//                layer does not reflect: (1 - E_l(mu_o)) (1 - E_l(mu_i)) /
//                (1 - E_l,avg), with E_l the layer's directional albedo
//                (albedo scaling, as Kulla & Conty 2017, Cycles' Principled
//                BSDF and OpenPBR do), so base 1 reflects exactly 1;
//                KHR_materials_diffuse_transmission sends the share dt of it
//                to the other side instead, a Lambertian transmission of its
//                own colour, scaled by the layer in the same way (the layer
//                on both faces of a thin translucent sheet), so a white
//                base and a white transmission colour scatter exactly 1
//   transmission rough dielectric (Walter et al. 2007) for solids, or a thin
//                sheet that lets light through unbent (glTF thin-walled)
//   sheen        KHR_materials_sheen: a Charlie lobe (Estevez & Kulla 2017)
//                with the glTF spec's Ashikhmin visibility, of colour c over
//                the lobes above, which it dims by (1 - s E_sh(mu_o))
//                (1 - s E_sh(mu_i)), s = max(c) (reciprocal, energy-bounded;
//                the Lambert base's share renormalised by 1 / (1 - s E_sh,avg))
//   clearcoat    KHR_materials_clearcoat: a GGX dielectric coat (F0 0.04) of
//                weight cc over all of the above, which it dims by
//                (1 - cc E_c(mu_o)) (1 - cc E_c(mu_i)) (reciprocal, energy-
//                bounded; the Lambert base's share is renormalised by
//                1 / (1 - cc E_c,avg), so a white Lambert base under a coat
//                still reflects exactly 1)
// Lobes are picked by an estimate of their albedo; sampling uses the GGX
// distribution of visible normals (Heitz 2018). Roughness below ~0.03 makes
// the reflection and transmission lobes ideal (delta) ones. Transmission
// carries radiance, so it is scaled by 1 / eta^2 (pbrt's convention).
// Every function here is also run by shaders/probe/bsdf.comp for the tests.
#ifndef VKWAVE_PRINCIPLED_GLSL
#define VKWAVE_PRINCIPLED_GLSL
#include "bsdf.glsl"

// alpha below this: reflection and transmission are ideal (delta) lobes.
#define ALPHA_DELTA 1e-3

struct Frame {
    vec3 t;
    vec3 b;
    vec3 n;
};

// Orthonormal basis around unit n (Duff et al. 2017, branchless).
Frame frame_from(vec3 n) {
    float sgn = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (sgn + n.z);
    float b = n.x * n.y * a;
    Frame f;
    f.t = vec3(1.0 + sgn * n.x * n.x * a, sgn * b, -sgn * n.x);
    f.b = vec3(b, sgn + n.y * n.y * a, -n.y);
    f.n = n;
    return f;
}

vec3 to_local(Frame f, vec3 v) { return vec3(dot(v, f.t), dot(v, f.b), dot(v, f.n)); }
vec3 to_world(Frame f, vec3 v) { return v.x * f.t + v.y * f.b + v.z * f.n; }

float sq(float x) { return x * x; }
float luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }
float max3(vec3 c) { return max(c.r, max(c.g, c.b)); }

// The GGX functions take a = (alpha_x, alpha_y), the roughness along the
// frame's tangent and bitangent (equal for an isotropic lobe; Heitz 2014,
// "Understanding the Masking-Shadowing Function").

// GGX normal distribution, h in the local frame.
float ggx_d(vec3 h, vec2 a) {
    vec3 st = vec3(h.x / a.x, h.y / a.y, h.z);
    float d = dot(st, st);
    return 1.0 / (PI * a.x * a.y * d * d);
}

// Smith's Lambda for GGX; works for directions below the surface too.
float ggx_lambda(vec3 w, vec2 a) {
    float c2 = w.z * w.z;
    if (c2 <= 0.0) return 1e30;
    float t2 = (a.x * a.x * w.x * w.x + a.y * a.y * w.y * w.y) / c2;
    return 0.5 * (sqrt(1.0 + t2) - 1.0);
}

float ggx_g1(vec3 w, vec2 a) { return 1.0 / (1.0 + ggx_lambda(w, a)); }

// Height-correlated masking-shadowing.
float ggx_g2(vec3 wo, vec3 wi, vec2 a) {
    return 1.0 / (1.0 + ggx_lambda(wo, a) + ggx_lambda(wi, a));
}

// Samples a visible normal for wo (Heitz 2018, "Sampling the GGX Distribution
// of Visible Normals"); its density is G1(wo) max(0, wo.h) D(h) / wo.z.
vec3 ggx_sample_vndf(vec3 wo, vec2 alpha, vec2 u) {
    vec3 vh = normalize(vec3(alpha.x * wo.x, alpha.y * wo.y, wo.z));
    float len2 = vh.x * vh.x + vh.y * vh.y;
    vec3 t1 = len2 > 0.0 ? vec3(-vh.y, vh.x, 0.0) * inversesqrt(len2) : vec3(1.0, 0.0, 0.0);
    vec3 t2 = cross(vh, t1);
    float r = sqrt(u.x);
    float phi = 2.0 * PI * u.y;
    float p1 = r * cos(phi);
    float p2 = r * sin(phi);
    float s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * sqrt(max(1.0 - p1 * p1, 0.0)) + s * p2;
    vec3 nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    return normalize(vec3(alpha.x * nh.x, alpha.y * nh.y, max(1e-6, nh.z)));
}

// Bounded visible-normal sampling for reflections (Eto & Tokuyoshi 2023,
// "Bounded VNDF Sampling for Smith-GGX Reflections"): the visible normals are
// drawn from a spherical cap in the stretched space (Dupuy & Benyoub 2023)
// whose lower bound is raised from -z to -k z, which removes most of the
// normals whose reflection would fall below the horizon (a wasted, zero
// sample: 15% of them at roughness 0.8) and keeps the density analytic.
// k = 1 is plain VNDF sampling. Reflections only: refraction and the albedo
// tables use ggx_sample_vndf.
float vndf_bound(vec3 wo, vec2 a) {
    float am = min(min(a.x, a.y), 1.0);
    float s = 1.0 + length(wo.xy);
    float a2 = am * am;
    float s2 = s * s;
    return (1.0 - a2) * s2 / (s2 + a2 * wo.z * wo.z);
}

vec3 ggx_sample_reflection(vec3 wo, vec2 a, vec2 u) {
    vec3 vs = normalize(vec3(a * wo.xy, wo.z));
    float phi = 2.0 * PI * u.x;
    float b = vndf_bound(wo, a) * vs.z;
    float z = (1.0 - u.y) * (1.0 + b) - b;
    float st = sqrt(clamp(1.0 - z * z, 0.0, 1.0));
    vec3 m = vs + vec3(st * cos(phi), st * sin(phi), z);
    return normalize(vec3(a * m.xy, max(m.z, 1e-6)));
}

// Density of ggx_sample_reflection's h reflected about it, per solid angle
// of wi (wo.z > 0): D(h) / (2 (k wo.z + t)), t the length of the stretched
// wo; with k = 1 this is VNDF's G1(wo) D(h) / (4 wo.z).
float ggx_reflect_pdf(vec3 wo, vec3 h, vec2 a) {
    vec2 aw = a * wo.xy;
    float t = sqrt(dot(aw, aw) + wo.z * wo.z);
    return ggx_d(h, a) / (2.0 * (vndf_bound(wo, a) * wo.z + t));
}

vec3 cosine_hemisphere(vec2 u) {
    float r = sqrt(u.x);
    float phi = 2.0 * PI * u.y;
    return vec3(r * cos(phi), r * sin(phi), sqrt(max(0.0, 1.0 - u.x)));
}

vec3 schlick3(vec3 f0, vec3 f90, float c) {
    float m = clamp(1.0 - c, 0.0, 1.0);
    float m2 = m * m;
    return f0 + (f90 - f0) * (m2 * m2 * m);
}

// Directional albedos of a GGX reflector, tabulated once per renderer by
// shaders/ggx_albedo.comp, as half2 words (E, E_s): E(mu, alpha) with F = 1
// (for Kulla-Conty multiple scattering) and E_s(mu, alpha) with Schlick's f90
// weight F = (1 - wo.h)^5 (for the dielectric layer's albedo), at [j * N + i]
// for mu node i / (N - 1) and alpha node j / (N - 1); then their cosine-
// weighted averages (E_avg, E_s,avg)(alpha_j) at [N * N + j]. One word read
// per corner gives both (lavapipe pays per dword read).
#define GGX_TABLE_N 32

vec2 ggx_word(uint i) { return unpackHalf2x16(GGX_WORD(i)); }

// The lower corner of the N x N table cell holding (mu, y) for mu, y in
// [0, 1] (entry [j * N + i] at node (i, j)), and the weights within it.
uint table_cell(float mu, float y01, out vec2 f) {
    float x = clamp(mu, 0.0, 1.0) * float(GGX_TABLE_N - 1);
    float y = clamp(y01, 0.0, 1.0) * float(GGX_TABLE_N - 1);
    uint x0 = min(uint(x), uint(GGX_TABLE_N - 2));
    uint y0 = min(uint(y), uint(GGX_TABLE_N - 2));
    f = vec2(x - float(x0), y - float(y0));
    return y0 * uint(GGX_TABLE_N) + x0;
}

// (E, E_s)(mu, alpha), bilinear over the nodes.
vec2 ggx_e2(float mu, float alpha) {
    vec2 w;
    uint at = table_cell(mu, alpha, w);
    float fx = w.x;
    float fy = w.y;
    vec2 a = ggx_word(at);
    vec2 b = ggx_word(at + 1u);
    vec2 c = ggx_word(at + uint(GGX_TABLE_N));
    vec2 d = ggx_word(at + uint(GGX_TABLE_N) + 1u);
    return mix(mix(a, b, fx), mix(c, d, fx), fy);
}

// (E_avg, E_s,avg)(alpha), linear over the nodes.
vec2 ggx_e2_avg(float alpha) {
    float y = clamp(alpha, 0.0, 1.0) * float(GGX_TABLE_N - 1);
    uint y0 = min(uint(y), uint(GGX_TABLE_N - 2));
    uint at = uint(GGX_TABLE_N * GGX_TABLE_N) + y0;
    return mix(ggx_word(at), ggx_word(at + 1u), y - float(y0));
}

float ggx_e(float mu, float alpha) { return ggx_e2(mu, alpha).x; }

// A material prepared for one shading point.
struct Principled {
    vec3 base;
    float alpha;         // isotropic alpha (with anisotropy: sqrt(a.x a.y)), for the tables
    vec2 a;              // (alpha_t, alpha_b) of the base's GGX lobes (KHR_materials_anisotropy)
    float w_metal;       // metallic
    float w_glass;       // (1 - metallic) transmission
    float w_plastic;     // (1 - metallic) (1 - transmission)
    vec3 layer_f0;       // opaque dielectric specular layer (KHR_materials_specular)
    float layer_f90;
    float eta;           // index on wi's transmitted side over wo's side (1 for thin)
    float ior;
    bool thin;
    float e_avg;         // GGX albedo average, for the metal's multiple scattering
    vec3 ms_fresnel;     // Kulla-Conty Fresnel term of the multiple-scattering lobe
    vec3 layer_e_avg;    // cosine average of the dielectric layer's albedo E_l
    // For the one wo the material was prepared for (eval and sample take it
    // again and must get the same one):
    vec3 layer_e_o;      // E_l(wo.z)
    vec4 probs;          // lobe_probs(wo), of the layers under the coat
    float cc;            // clearcoat weight (0: none)
    float cc_alpha;
    float cc_e_o;        // coat albedo E_c(wo.z)
    float cc_norm;       // 1 / (1 - cc E_c,avg): the Lambert base's renormalisation
    float cc_p;          // probability of sampling the coat
    vec3 sh_color;       // sheen colour (0: none)
    float sh_rough;
    float sh_e_o;        // s E_sh(wo.z), s = max3(sh_color)
    float sh_p;          // probability of sampling the sheen (under the coat)
    float sh_norm;       // 1 / (1 - s E_sh,avg): the Lambert base's renormalisation
    float irid;          // KHR_materials_iridescence factor (0: none)
    float irid_ior;      // the film's index
    float irid_nm;       // and thickness
    Frame cc_fr;         // the coat's shading frame, in the base's local frame
    vec3 cc_wo;          // wo in it
    float dt;            // KHR_materials_diffuse_transmission factor (0: none)
    vec3 dt_color;       // its colour
    float dt_p;          // probability that a diffuse sample transmits
};

float coat_albedo(Principled p, float mu);
float sheen_albedo(Principled p, float mu);
float sheen_albedo_avg(Principled p);

vec3 layer_albedo(Principled p, vec3 w);
vec4 lobe_probs(Principled p, vec3 wo);
bool principled_lambert(Principled p);

// Prepares material m, seen from wo (local frame) on its front or back side,
// with the coat's shading normal nc (local frame; +z when it has none of its
// own).
Principled principled_from(GpuMaterial m, bool front, vec3 wo, vec3 nc) {
    Principled p;
    p.base = m.base_color.rgb;
    float metallic = MAT_METAL ? clamp(m.params.x, 0.0, 1.0) : 0.0;
    float roughness = clamp(m.params.y, 0.0, 1.0);
    float transmission = MAT_GLASS ? clamp(m.params.w, 0.0, 1.0) : 0.0;
    p.alpha = roughness * roughness;
    // KHR_materials_anisotropy: alpha_t = mix(alpha, 1, strength^2) along the
    // frame's tangent, alpha across. The albedo tables are isotropic and are
    // read at the two's mean (white furnace of a rough metal: within -5% /
    // +2.5% at full strength; an anisotropic table would be exact).
    // (Their rows are read only by materials whose flags say they have one.)
    p.a = vec2(p.alpha);
    if (MAT_ANISOTROPY && (m.flags.w & MATERIAL_ANISOTROPIC) != 0u) {
        float aniso = clamp(uintBitsToFloat(m.aniso.x), 0.0, 1.0);
        p.a.x = mix(p.alpha, 1.0, aniso * aniso);
        if (aniso > 0.0 && p.a.x >= ALPHA_DELTA) {
            p.a = max(p.a, vec2(ALPHA_DELTA));
            p.alpha = 0.5 * (p.a.x + p.a.y);
        }
    }
    p.irid = 0.0;
    p.irid_ior = 1.0;
    p.irid_nm = 0.0;
    if (MAT_IRIDESCENCE && (m.flags.w & MATERIAL_IRIDESCENT) != 0u) {
        vec2 irid = unpackHalf2x16(m.irid.x);
        p.irid = clamp(irid.x, 0.0, 1.0);
        p.irid_ior = max(irid.y, 1.0);
        p.irid_nm = max(unpackHalf2x16(m.irid.y).y, 0.0);
    }
    p.dt = 0.0;
    p.dt_color = vec3(0.0);
    p.dt_p = 0.0;
    if (MAT_DIFFTRANS) {
        vec2 fr = unpackHalf2x16(m.dtrans.x);
        p.dt = clamp(fr.x, 0.0, 1.0);
        p.dt_color = clamp(vec3(fr.y, unpackHalf2x16(m.dtrans.y)), vec3(0.0), vec3(1.0));
        // The diffuse lobe's two sides in proportion to what each scatters.
        float back = p.dt * luminance(p.dt_color);
        float front = (1.0 - p.dt) * luminance(p.base);
        p.dt_p = back > 0.0 ? back / (back + front) : 0.0;
    }
    p.w_metal = metallic;
    p.w_glass = (1.0 - metallic) * transmission;
    p.w_plastic = (1.0 - metallic) * (1.0 - transmission);
    p.ior = max(m.params.z, 1.0);
    float r0 = (p.ior - 1.0) / (p.ior + 1.0);
    float spec = MAT_SPECULAR ? clamp(m.specular.w, 0.0, 1.0) : 0.0;
    p.layer_f0 = min(vec3(r0 * r0) * m.specular.rgb, vec3(1.0)) * spec;
    p.layer_f90 = spec;
    p.thin = (m.flags.w & MATERIAL_THIN) != 0u;
    p.eta = p.thin ? 1.0 : (front ? p.ior : 1.0 / p.ior);
    // Kulla & Conty 2017: the energy single scattering loses comes back as a
    // diffuse-like lobe, tinted by the average Schlick Fresnel of the metal.
    // (Only metals use it: other materials skip the table reads.)
    p.e_avg = metallic > 0.0 ? ggx_e2_avg(p.alpha).x : 0.0;
    vec3 f_avg = p.base * (20.0 / 21.0) + vec3(1.0 / 21.0);
    p.ms_fresnel = f_avg * f_avg * p.e_avg / (vec3(1.0) - f_avg * (1.0 - p.e_avg));
    // The dielectric layer's average albedo; Schlick is linear in f0 and f90.
    p.layer_e_avg = vec3(0.0);
    if (p.w_plastic > 0.0 && p.layer_f90 > 0.0) {
        vec2 avg = p.alpha < ALPHA_DELTA
            ? vec2(1.0, 1.0 / 21.0)  // 2 * integral of (1 - mu)^5 mu dmu = 1/21
            : ggx_e2_avg(p.alpha);
        p.layer_e_avg = p.layer_f0 * (avg.x - avg.y) + vec3(p.layer_f90 * avg.y);
    }
    p.cc = MAT_COAT ? clamp(uintBitsToFloat(m.coat.x), 0.0, 1.0) : 0.0;
    float cc_rough = clamp(uintBitsToFloat(m.coat.y), 0.0, 1.0);
    p.cc_alpha = cc_rough * cc_rough;
    p.cc_e_o = 0.0;
    p.cc_norm = 1.0;
    p.cc_p = 0.0;
    // The coat's frame: its normal, and a tangent as any (the coat is
    // isotropic); only a coated material reads it.
    p.cc_fr = Frame(vec3(1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0), vec3(0.0, 0.0, 1.0));
    p.cc_wo = wo;
    if (p.cc > 0.0) {
        if (nc.z < 1.0) {
            p.cc_fr = frame_from(nc);
            p.cc_wo = to_local(p.cc_fr, wo);
        }
        p.cc_e_o = p.cc_wo.z > 0.0 ? coat_albedo(p, p.cc_wo.z) : 0.0;
        float avg = p.cc_alpha < ALPHA_DELTA
            ? 0.04 + 0.96 / 21.0
            : dot(ggx_e2_avg(p.cc_alpha), vec2(0.04, 0.96));
        p.cc_norm = 1.0 / max(1.0 - p.cc * avg, 1e-4);
        float coat = p.cc * p.cc_e_o;
        float under = (1.0 - coat) * clamp(luminance(p.base), 0.1, 1.0);
        p.cc_p = clamp(coat / (coat + under), 0.02, 0.98);
    }
    vec2 sh_rg = unpackHalf2x16(m.sheen.x);
    vec2 sh_ba = unpackHalf2x16(m.sheen.y);
    p.sh_color = MAT_SHEEN ? clamp(vec3(sh_rg, sh_ba.x), vec3(0.0), vec3(1.0)) : vec3(0.0);
    p.sh_rough = clamp(sh_ba.y, 0.0, 1.0);
    p.sh_e_o = 0.0;
    p.sh_p = 0.0;
    p.sh_norm = 1.0;
    if (max3(p.sh_color) > 0.0) {
        p.sh_e_o = max3(p.sh_color) * sheen_albedo(p, wo.z);
        p.sh_norm = 1.0 / max(1.0 - max3(p.sh_color) * sheen_albedo_avg(p), 1e-4);
        float under = (1.0 - p.sh_e_o) * clamp(luminance(p.base), 0.1, 1.0);
        p.sh_p = clamp(p.sh_e_o / max(p.sh_e_o + under, 1e-6), 0.02, 0.98);
    }
    // The view-dependent terms, once per shading point (each table lookup is
    // four dword reads per lane on lavapipe).
    p.layer_e_o = vec3(0.0);
    p.probs = vec4(0.0);
    if (!principled_lambert(p)) {
        if (p.w_plastic > 0.0 && p.layer_f90 > 0.0) p.layer_e_o = layer_albedo(p, wo);
        p.probs = lobe_probs(p, wo);
    }
    return p;
}

// Sampling the metal's multiple-scattering lobe, whose cosine-weighted
// shape over mu_i is (1 - E(mu_i)) mu_i (largest towards grazing, where
// cosine sampling puts few samples): by the CDF of that over the N - 1 mu
// bins of the table, tabulated per alpha node after the sheen table
// (render/mod.rs: ms_cdfs), for the node nearest alpha; uniform within a
// bin and in azimuth. The density is piecewise constant in mu.
uint ms_row(Principled p) {
    uint j = uint(round(clamp(p.alpha, 0.0, 1.0) * float(GGX_TABLE_N - 1)));
    return uint(2 * (GGX_TABLE_N * GGX_TABLE_N + GGX_TABLE_N)) + j * uint(GGX_TABLE_N);
}

float ms_cdf(uint at) { return uintBitsToFloat(GGX_WORD(at)); }

vec3 ms_sample(Principled p, vec2 u) {
    uint row = ms_row(p);
    uint lo = 0u;
    uint hi = uint(GGX_TABLE_N - 1);
    while (hi - lo > 1u) {
        uint mid = (lo + hi) / 2u;
        if (ms_cdf(row + mid) <= u.x) lo = mid;
        else hi = mid;
    }
    float c0 = ms_cdf(row + lo);
    float c1 = ms_cdf(row + lo + 1u);
    float t = c1 > c0 ? clamp((u.x - c0) / (c1 - c0), 0.0, 1.0) : 0.5;
    float mu = (float(lo) + t) / float(GGX_TABLE_N - 1);
    float st = sqrt(max(1.0 - mu * mu, 0.0));
    float phi = 2.0 * PI * u.y;
    return vec3(st * cos(phi), st * sin(phi), mu);
}

// Its density per solid angle at wi (wi.z > 0).
float ms_pdf(Principled p, vec3 wi) {
    uint row = ms_row(p);
    uint k = min(uint(wi.z * float(GGX_TABLE_N - 1)), uint(GGX_TABLE_N - 2));
    return (ms_cdf(row + k + 1u) - ms_cdf(row + k)) * float(GGX_TABLE_N - 1) * (0.5 * INV_PI);
}

// The metal's multiple-scattering lobe f_ms(wo, wi) (no cosine).
vec3 metal_ms(Principled p, vec3 wo, vec3 wi) {
    if (p.w_metal <= 0.0 || p.alpha < ALPHA_DELTA) return vec3(0.0);
    float k = (1.0 - ggx_e(wo.z, p.alpha)) * (1.0 - ggx_e(wi.z, p.alpha)) / (PI * max(1.0 - p.e_avg, 1e-4));
    return p.w_metal * p.ms_fresnel * k;
}

// Directional albedo E_l(mu) of the opaque dielectric's specular layer (its
// GGX lobe with Schlick's Fresnel of layer_f0, layer_f90).
vec3 layer_albedo(Principled p, vec3 w) {
    float mu = abs(w.z);
    if (p.alpha < ALPHA_DELTA) return schlick3(p.layer_f0, vec3(p.layer_f90), mu);
    vec2 e = ggx_e2(mu, p.alpha);
    return p.layer_f0 * (e.x - e.y) + vec3(p.layer_f90 * e.y);
}

// The diffuse base under the layer, f_d(wo, wi) / base (no cosine): energy the
// layer does not reflect at wo enters the base, and leaves towards wi in
// proportion to what the layer lets through there; dividing by 1 - E_l,avg
// makes a white base's albedo exactly 1 - E_l(mu_o), so layer plus base
// reflect all the light. Symmetric in wo and wi (reciprocal).
vec3 layer_base_scale(Principled p, vec3 wi) {
    return (vec3(1.0) - p.layer_e_o) * (vec3(1.0) - layer_albedo(p, wi))
         / max(vec3(1.0) - p.layer_e_avg, vec3(1e-4));
}

bool principled_delta(Principled p) { return p.alpha < ALPHA_DELTA; }

// Every lobe of the material is a delta (a smooth mirror, smooth glass,
// with no diffuse base, sheen or rough coat): principled_eval is zero for
// every pair of directions (photons.glsl: nothing to gather there).
bool principled_all_delta(Principled p) {
    return principled_delta(p) && p.w_plastic <= 0.0 && p.sh_e_o <= 0.0
        && (p.cc <= 0.0 || p.cc_alpha < ALPHA_DELTA);
}

// The Charlie sheen lobe f(wo, wi) / colour (no cosine) of roughness r:
// D = (2 + 1/a) sin(theta_h)^(1/a) / (2 pi), a = r^2 (at least 0.01, where
// the distribution is already a grazing spike), with the glTF spec's
// visibility 1 / (4 (mu_i + mu_o - mu_i mu_o)).
float sheen_f(float r, vec3 wo, vec3 wi) {
    if (wo.z <= 0.0 || wi.z <= 0.0) return 0.0;
    float a = max(r * r, 0.01);
    vec3 h = normalize(wo + wi);
    float sin2 = max(1.0 - h.z * h.z, 0.0);
    float d = (2.0 + 1.0 / a) * pow(sin2, 0.5 / a) * (0.5 * INV_PI);
    return d / (4.0 * (wi.z + wo.z - wi.z * wo.z));
}

// E_sh(mu, r), tabulated after the GGX words as f32 bits.
float sheen_albedo(Principled p, float mu) {
    vec2 w;
    uint at = uint(GGX_TABLE_N * GGX_TABLE_N + GGX_TABLE_N) + table_cell(mu, p.sh_rough, w);
    float fx = w.x;
    float fy = w.y;
    float a = uintBitsToFloat(GGX_WORD(at));
    float b = uintBitsToFloat(GGX_WORD(at + 1u));
    float c = uintBitsToFloat(GGX_WORD(at + uint(GGX_TABLE_N)));
    float d = uintBitsToFloat(GGX_WORD(at + uint(GGX_TABLE_N) + 1u));
    return mix(mix(a, b, fx), mix(c, d, fx), fy);
}

// Its cosine average E_sh,avg(r), after the table.
float sheen_albedo_avg(Principled p) {
    float y = p.sh_rough * float(GGX_TABLE_N - 1);
    uint y0 = min(uint(y), uint(GGX_TABLE_N - 2));
    uint at = uint(2 * GGX_TABLE_N * GGX_TABLE_N + GGX_TABLE_N) + y0;
    return mix(uintBitsToFloat(GGX_WORD(at)), uintBitsToFloat(GGX_WORD(at + 1u)), y - float(y0));
}

// What the sheen lets through to the lobes under it and back towards wi.
float sheen_through(Principled p, float mu_i) {
    if (p.sh_e_o <= 0.0) return 1.0;
    return (1.0 - p.sh_e_o) * (1.0 - max3(p.sh_color) * sheen_albedo(p, mu_i));
}

// The coat's directional albedo (GGX with Schlick F0 = 0.04, f90 = 1).
float coat_albedo(Principled p, float mu) {
    if (p.cc_alpha < ALPHA_DELTA) return schlick3(vec3(0.04), vec3(1.0), mu).x;
    return dot(ggx_e2(mu, p.cc_alpha), vec2(0.04, 0.96));
}

// What the coat lets through to the layers under it and back out towards
// wi (1 without a coat), by the cosines with the coat's normal.
float coat_through(Principled p, vec3 wi) {
    if (p.cc <= 0.0) return 1.0;
    float mu_i = abs(dot(wi, p.cc_fr.n));
    return (1.0 - p.cc * p.cc_e_o) * (1.0 - p.cc * coat_albedo(p, mu_i));
}

// The coat's lobe f(wo, wi) (no cosine) for wi in the base's local frame:
// its GGX reflection about its own normal, scaled by cos_c(wi) / cos(wi) so
// that the cosine the integrator applies (the base's) becomes the coat's
// own; the two are one without a coat normal map.
float coat_f(Principled p, vec3 wi, out float pdf) {
    pdf = 0.0;
    vec3 wic = to_local(p.cc_fr, wi);
    vec3 woc = p.cc_wo;
    if (p.cc_alpha < ALPHA_DELTA || wic.z <= 1e-7 || woc.z <= 1e-7 || wi.z <= 1e-7) return 0.0;
    vec3 h = normalize(woc + wic);
    vec2 a = vec2(p.cc_alpha);
    float fr = schlick3(vec3(0.04), vec3(1.0), dot(woc, h)).x;
    pdf = ggx_reflect_pdf(woc, h, a);
    return p.cc * fr * ggx_d(h, a) * ggx_g2(woc, wic, a) / (4.0 * woc.z * wi.z);
}

// Thin-film interference (KHR_materials_iridescence, after Belcour & Barla
// 2017, "A Practical Extension to Microfacet Theory for the Modeling of
// Varying Iridescence", in the extension's unpolarised Schlick form): the
// reflectance at cos theta = c of a film of index p.irid_ior and thickness
// p.irid_nm over a base of normal-incidence reflectance f0, from air. The
// Airy series of the film's inner reflections is summed in closed form for
// its mean, and its first two oscillating terms are integrated against the
// CIE XYZ matching functions in Fourier space (their Gaussian fits from the
// paper), then taken to linear Rec. 709.
vec3 film_spectral(float opd_nm, vec3 phase) {
    // Phase per nm of optical path at the Gaussians' means, their variances
    // and weights (Belcour & Barla's fit of x-bar, y-bar, z-bar; x-bar has a
    // second, small lobe).
    float k = 2.0 * PI * opd_nm * 1e-9;
    const vec3 mean = vec3(1.6810e6, 1.7953e6, 2.2084e6);
    const vec3 var = vec3(4.3278e9, 9.3046e9, 6.6121e9);
    const vec3 weight = vec3(5.4856e-13, 4.4201e-13, 5.2481e-13);
    vec3 xyz = weight * sqrt(2.0 * PI * var) * cos(mean * k + phase) * exp(-k * k * var);
    xyz.x += 9.7470e-14 * sqrt(2.0 * PI * 4.5282e9) * cos(2.2399e6 * k + phase.x)
           * exp(-4.5282e9 * k * k);
    xyz /= 1.0685e-7;
    const mat3 xyz_to_rec709 = mat3(
        3.2404542, -0.9692660, 0.0556434,
        -1.5371385, 1.8760108, -0.2040259,
        -0.4985314, 0.0415560, 1.0572252);
    return xyz_to_rec709 * xyz;
}

vec3 thin_film(Principled p, float c, vec3 f0) {
    // The film fades to nothing below 30 nm (its index towards air's).
    float n2 = mix(1.0, p.irid_ior, smoothstep(0.0, 30.0, p.irid_nm));
    float sin2_t = (1.0 - c * c) / (n2 * n2);
    if (sin2_t >= 1.0) return vec3(1.0);
    float c2 = sqrt(1.0 - sin2_t);
    // Air to film, and film to base (the base's index from its f0).
    float r12 = schlick3(vec3(sq((n2 - 1.0) / (n2 + 1.0))), vec3(1.0), c).x;
    float t121 = 1.0 - r12;
    vec3 sf0 = sqrt(clamp(f0, vec3(0.0), vec3(0.9999)));
    vec3 n3 = (1.0 + sf0) / (1.0 - sf0);
    vec3 r23 = schlick3((n3 - n2) * (n3 - n2) / ((n3 + n2) * (n3 + n2)), vec3(1.0), c2);
    // Reflection phase shifts: pi inside the film when its index exceeds
    // air's; pi at the base where the base's index is below the film's.
    float phi21 = n2 > 1.0 ? PI : 0.0;
    vec3 phi = vec3(phi21) + PI * vec3(lessThan(n3, vec3(n2)));
    float opd = 2.0 * n2 * p.irid_nm * c2;
    vec3 r123 = clamp(r12 * r23, vec3(1e-5), vec3(0.9999));
    vec3 rs = t121 * t121 * r23 / (vec3(1.0) - r123);
    vec3 i = vec3(r12) + rs;
    vec3 cm = (rs - vec3(t121)) * sqrt(r123);
    // The first two orders, through one film_spectral call site.
    [[dont_unroll]] for (uint order = 1u; order <= 2u; ++order) {
        if (order == 2u) cm *= sqrt(r123);
        i += cm * 2.0 * film_spectral(float(order) * opd, float(order) * phi);
    }
    return max(i, vec3(0.0));
}

// A pure Lambertian material (no metal, no transmission, specularFactor 0):
// the general code below reduces to base / pi with cosine sampling, so eval
// and sample take that branch and skip the GGX terms whose weights are zero.
bool principled_lambert(Principled p) {
    return p.w_plastic >= 1.0 && p.layer_f90 <= 0.0 && p.cc <= 0.0 && p.sh_e_o <= 0.0
        && p.dt <= 0.0;
}

// Fresnel of the glass interface (exact; a thin sheet reflects like its surface).
float glass_fresnel(Principled p, float c) {
    return fresnel_dielectric(c, p.thin ? p.ior : p.eta);
}

// Fresnel-weighted reflectance of all three parts at cos(wo, h) = c.
// KHR_materials_iridescence blends the metal's and the opaque dielectric's
// Fresnel towards the thin film's over the same base reflectance.
vec3 reflect_fresnel(Principled p, float c) {
    vec3 fm = schlick3(p.base, vec3(1.0), c);
    vec3 fl = schlick3(p.layer_f0, vec3(p.layer_f90), c);
    if (p.irid > 0.0) {
        // The metal's film, then the dielectric layer's: one thin_film call
        // site (it is inlined wherever it is called).
        [[dont_unroll]] for (uint k = 0u; k < 2u; ++k) {
            bool metal = k == 0u;
            if (metal ? !(p.w_metal > 0.0) : !(p.w_plastic > 0.0 && p.layer_f90 > 0.0)) continue;
            vec3 film = thin_film(p, c, metal ? p.base : p.layer_f0 / p.layer_f90);
            if (metal) fm = mix(fm, film, p.irid);
            else fl = mix(fl, film * p.layer_f90, p.irid);
        }
    }
    return p.w_metal * fm + p.w_plastic * fl + vec3(p.w_glass * glass_fresnel(p, c));
}

// Lobe selection probabilities (reflection, diffuse, transmission, metal
// multiple scattering) from wo alone (principled_from: p.probs).
vec4 lobe_probs(Principled p, vec3 wo) {
    float c = wo.z;
    float fl = max3(p.layer_e_o);
    float fg = glass_fresnel(p, c);
    // The metal's single-scattering lobe reflects E(mu) F of the light; the
    // rest is its multiple-scattering lobe's (picked in that proportion).
    float e_metal = p.w_metal > 0.0 && p.alpha >= ALPHA_DELTA ? ggx_e(c, p.alpha) : 1.0;
    float pr = p.w_metal * max(luminance(schlick3(p.base, vec3(1.0), c)) * e_metal, 0.02)
             + p.w_plastic * fl + p.w_glass * max(fg, 0.02);
    float pd = p.w_plastic * (1.0 - fl)
             * ((1.0 - p.dt) * luminance(p.base) + p.dt * luminance(p.dt_color));
    float pt = p.w_glass * (1.0 - fg) * luminance(p.base);
    float pm = p.alpha < ALPHA_DELTA ? 0.0
             : p.w_metal * (1.0 - e_metal) * max(luminance(p.ms_fresnel), 0.02);
    float sum = pr + pd + pt + pm;
    return sum > 0.0 ? vec4(pr, pd, pt, pm) / sum : vec4(0.0);
}

// Half vector of a refraction from wo into wi (wi.z < 0), facing +z; zero when
// the pair cannot be a refraction.
vec3 refraction_half(vec3 wo, vec3 wi, float eta) {
    vec3 h = wo + eta * wi;
    float l2 = dot(h, h);
    if (l2 <= 1e-12) return vec3(0.0);
    h *= inversesqrt(l2);
    if (h.z < 0.0) h = -h;
    if (dot(wo, h) <= 0.0 || dot(wi, h) >= 0.0) return vec3(0.0);
    return h;
}

// f(wo, wi) of the non-delta lobes under the coat (no cosine; the Lambert
// base already renormalised for the coat) and the density with which
// principled_sample produces wi when it does not pick the coat.
vec3 layers_eval(Principled p, vec3 wo, vec3 wi, out float pdf) {
    pdf = 0.0;
    if (wo.z <= 1e-7 || abs(wi.z) <= 1e-7) return vec3(0.0);
    if (principled_lambert(p)) {
        if (wi.z <= 0.0) return vec3(0.0);
        // A black base has no lobe to sample (lobe_probs: all zero).
        pdf = luminance(p.base) > 0.0 ? wi.z * INV_PI : 0.0;
        return p.base * INV_PI;
    }
    vec4 probs = p.probs;
    bool delta = principled_delta(p);
    vec2 a2 = max(p.a, vec2(1e-6));
    vec3 f = vec3(0.0);
    if (wi.z > 0.0) {
        vec3 h = normalize(wo + wi);
        float c = dot(wo, h);
        if (p.w_plastic > 0.0) {
            f += p.w_plastic * p.cc_norm * p.sh_norm * layer_base_scale(p, wi) * p.base
                 * ((1.0 - p.dt) * INV_PI);
            pdf += probs.y * (1.0 - p.dt_p) * wi.z * INV_PI;
        }
        if (probs.w > 0.0) {
            f += metal_ms(p, wo, wi);
            pdf += probs.w * ms_pdf(p, wi);
        }
        if (!delta) {
            f += reflect_fresnel(p, c) * (ggx_d(h, a2) * ggx_g2(wo, wi, a2) / (4.0 * wo.z * wi.z));
            pdf += probs.x * ggx_reflect_pdf(wo, h, a2);
        }
    } else {
        if (MAT_DIFFTRANS && p.w_plastic > 0.0 && p.dt > 0.0) {
            // The diffuse transmission, out of the far side.
            f += p.w_plastic * p.cc_norm * p.sh_norm * layer_base_scale(p, wi) * p.dt_color
                 * (p.dt * INV_PI);
            pdf += probs.y * p.dt_p * -wi.z * INV_PI;
        }
        if (delta || !(p.w_glass > 0.0)) return f;
        if (p.thin) {
            vec3 wr = vec3(wi.xy, -wi.z);
            vec3 h = normalize(wo + wr);
            float c = dot(wo, h);
            f += p.base * (p.w_glass * (1.0 - glass_fresnel(p, c)))
                 * (ggx_d(h, a2) * ggx_g2(wo, wr, a2) / (4.0 * wo.z * wr.z));
            pdf += probs.z * ggx_reflect_pdf(wo, h, a2);
        } else {
            vec3 h = refraction_half(wo, wi, p.eta);
            if (h != vec3(0.0)) {
                float oh = dot(wo, h);
                float ih = dot(wi, h);
                float denom = oh + p.eta * ih;
                float d = ggx_d(h, a2);
                float g = ggx_g2(wo, wi, a2);
                float fr = fresnel_dielectric(oh, p.eta);
                f += p.base * (p.w_glass * (1.0 - fr) * d * g * abs(ih) * oh
                               / (abs(wi.z) * wo.z * denom * denom));
                float vis = ggx_g1(wo, a2) * oh * d / wo.z;
                pdf += probs.z * vis * p.eta * p.eta * abs(ih) / (denom * denom);
            }
        }
    }
    return f;
}

// f(wo, wi) of the non-delta lobes (no cosine) and the density with which
// principled_sample produces wi, both in the local frame.
vec3 principled_eval(Principled p, vec3 wo, vec3 wi, out float pdf) {
    vec3 f = layers_eval(p, wo, wi, pdf);
    if (wo.z <= 1e-7 || abs(wi.z) <= 1e-7) return f;
    if (p.sh_e_o > 0.0) {
        f *= sheen_through(p, abs(wi.z));
        pdf *= 1.0 - p.sh_p;
        if (wi.z > 0.0) {
            f += p.sh_color * sheen_f(p.sh_rough, wo, wi);
            pdf += p.sh_p * wi.z * INV_PI;
        }
    }
    if (p.cc <= 0.0) return f;
    f *= coat_through(p, wi);
    pdf *= 1.0 - p.cc_p;
    float pdf_c;
    f += vec3(coat_f(p, wi, pdf_c));
    pdf += p.cc_p * pdf_c;
    return f;
}

struct BsdfSample {
    vec3 wi;        // local frame
    vec3 weight;    // f |cos| / pdf (for delta lobes: the lobe's weight / its probability)
    float pdf;      // solid-angle density; 0 for a delta lobe
    bool transmit;  // wi went through the surface
};

// Picks wi for wo with u in [0,1)^3: principled_sample without its closing
// evaluation. True with `eval` false when s is complete (a delta lobe, or
// the Lambertian fast path); true with `eval` true when s.wi is picked and
// its weight and density are principled_eval's at s.wi (finish with
// principled_sample_finish); false when no direction results.
bool principled_pick(Principled p, vec3 wo, vec3 u, out BsdfSample s, out bool eval) {
    eval = false;
    s.wi = vec3(0.0, 0.0, 1.0);
    s.weight = vec3(0.0);
    s.pdf = 0.0;
    s.transmit = false;
    if (wo.z <= 1e-7) return false;
    vec3 wi;
    bool coat_pick = false;
    if (p.cc > 0.0) {
        if (u.x < p.cc_p) {
            // The coat's lobe, about its own normal.
            vec3 woc = p.cc_wo;
            if (woc.z <= 1e-7) return false;
            if (p.cc_alpha < ALPHA_DELTA) {
                s.wi = to_world(p.cc_fr, vec3(-woc.x, -woc.y, woc.z));
                if (s.wi.z <= 1e-7) return false;
                s.weight = vec3(p.cc * schlick3(vec3(0.04), vec3(1.0), woc.z).x / p.cc_p);
                return true;
            }
            vec3 h = ggx_sample_reflection(woc, vec2(p.cc_alpha), u.yz);
            vec3 wic = reflect(-woc, h);
            if (wic.z <= 0.0) return false;
            wi = to_world(p.cc_fr, wic);
            if (wi.z <= 1e-7) return false;
            coat_pick = true;
        } else {
            // The layers under it, with u.x reused.
            u.x = (u.x - p.cc_p) / (1.0 - p.cc_p);
        }
    }
    // Every non-delta pick ends in the one evaluation (each call site of
    // principled_eval is a whole inlined copy of the BSDF).
    if (!coat_pick) {
        // The sheen's lobe, by cosine sampling; else the layers under it.
        bool sheen_pick = false;
        if (p.sh_e_o > 0.0) {
            if (u.x < p.sh_p) sheen_pick = true;
            else u.x = (u.x - p.sh_p) / (1.0 - p.sh_p);
        }
        // A delta lobe under the coat and the sheen passes through them twice.
        float coat_delta = (p.cc > 0.0 ? 1.0 / (1.0 - p.cc_p) : 1.0)
                         * (p.sh_e_o > 0.0 ? 1.0 / (1.0 - p.sh_p) : 1.0);
        if (principled_lambert(p)) {
            wi = cosine_hemisphere(u.yz);
            if (wi.z <= 1e-7 || luminance(p.base) <= 0.0) return false;
            s.wi = wi;
            s.pdf = wi.z * INV_PI;
            s.weight = p.base;  // f cos / pdf = (base / pi) cos / (cos / pi)
            return true;
        }
        vec4 probs = p.probs;
        bool delta = principled_delta(p);
        if (sheen_pick) {
            wi = cosine_hemisphere(u.yz);
            if (wi.z <= 1e-7) return false;
        } else if (u.x < probs.x) {
            if (delta) {
                s.wi = vec3(-wo.x, -wo.y, wo.z);
                s.weight = reflect_fresnel(p, wo.z)
                         * (coat_delta * coat_through(p, s.wi) * sheen_through(p, wo.z) / probs.x);
                return true;
            }
            vec3 h = ggx_sample_reflection(wo, p.a, u.yz);
            wi = reflect(-wo, h);
            if (wi.z <= 0.0) return false;
        } else if (u.x < probs.x + probs.y) {
            // The diffuse base: cosine, on the far side for its transmitted
            // share (u.x within the lobe's interval picks the side).
            wi = cosine_hemisphere(u.yz);
            if (MAT_DIFFTRANS && (u.x - probs.x) < p.dt_p * probs.y) wi.z = -wi.z;
        } else if (u.x >= probs.x + probs.y + probs.z) {
            // The metal's multiple scattering.
            wi = ms_sample(p, u.yz);
        } else {
            if (probs.z <= 0.0) return false;
            s.transmit = true;
            if (delta) {
                float fr = glass_fresnel(p, wo.z);
                if (p.thin) {
                    s.wi = -wo;
                    s.weight = p.base * (p.w_glass * (1.0 - fr) / probs.z);
                } else {
                    if (fr >= 1.0) return false;
                    s.wi = refract_dir(-wo, vec3(0.0, 0.0, 1.0), p.eta);
                    s.weight = p.base * (p.w_glass * (1.0 - fr) / (probs.z * p.eta * p.eta));
                }
                s.weight *= coat_delta * coat_through(p, s.wi) * sheen_through(p, abs(s.wi.z));
                return true;
            }
            if (p.thin) {
                vec3 wr = reflect(-wo, ggx_sample_reflection(wo, p.a, u.yz));
                if (wr.z <= 0.0) return false;
                wi = vec3(wr.xy, -wr.z);
            } else {
                vec3 h = ggx_sample_vndf(wo, p.a, u.yz);
                float oh = dot(wo, h);
                if (fresnel_dielectric(oh, p.eta) >= 1.0) return false;
                wi = refract_dir(-wo, h, p.eta);
                if (wi.z >= 0.0) return false;
            }
        }
    }
    s.wi = wi;
    eval = true;
    return true;
}

// Completes a picked sample from f and pdf, principled_eval at s.wi; false
// when the density is zero.
bool principled_sample_finish(inout BsdfSample s, vec3 f, float pdf) {
    if (pdf <= 0.0) return false;
    s.pdf = pdf;
    s.weight = f * (abs(s.wi.z) / pdf);
    s.transmit = s.wi.z < 0.0;
    return true;
}

// Samples wi for wo with u in [0,1)^3; false when no direction results (the
// path ends). The estimator stays unbiased: a failed draw is a zero sample.
bool principled_sample(Principled p, vec3 wo, vec3 u, out BsdfSample s) {
    bool eval;
    if (!principled_pick(p, wo, u, s, eval)) return false;
    if (!eval) return true;
    float pdf;
    vec3 f = principled_eval(p, wo, s.wi, pdf);
    return principled_sample_finish(s, f, pdf);
}

#endif
