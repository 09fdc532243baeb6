// Participating media: the fog, a homogeneous medium filling the scene
// (SCENE_HAS_FOG; frame.fog: extinction sigma_t per unit in rgb, the
// Henyey-Greenstein g in w; frame.fog_albedo: sigma_s / sigma_t), or a
// heterogeneous one in a box, its extinction sigma_t times a density grid
// (FOG_GRID: fog_density; rays tracked through it by delta and ratio
// tracking against the majorant frame.fog_albedo.w). Surfaces
// do not change the medium a ray is in: the fog is inside glass as well as
// outside it (as Mitsuba 3 has a medium attached to the sensor and shapes
// with no media of their own). And the media inside scattering solids
// (MAT_SCATTERING; GpuMaterial.medium), whose back face ends a ray that
// travelled inside (integrator.glsl: shade_path).
#ifndef VKWAVE_MEDIUM_GLSL
#define VKWAVE_MEDIUM_GLSL
#include "sampler.glsl"

// The Henyey-Greenstein phase function of cos_theta = dot(wo, wi), with wo
// pointing back along the ray that arrived (pbrt's convention): g > 0
// scatters forward, towards wi = -wo.
float hg_phase(float cos_theta, float g) {
    // 1 + g^2 + 2 g cos, written as a sum of terms of one sign: near
    // |g| = 1 the plain form cancels to 0 at the peak (an infinite sample).
    float denom = g >= 0.0 ? (1.0 - g) * (1.0 - g) + 2.0 * g * (1.0 + cos_theta)
                           : (1.0 + g) * (1.0 + g) - 2.0 * g * (1.0 - cos_theta);
    denom = max(denom, 1e-20);
    return 0.07957747154594767 * (1.0 - g * g) / (denom * sqrt(denom));
}

// A direction drawn with density hg_phase, in a frame whose z is wo; u in
// [0, 1)^2. The inverse of the phase function's cumulative distribution in
// cos_theta.
vec3 hg_sample(float g, vec2 u) {
    float c;
    if (abs(g) < 1e-3) {
        c = 1.0 - 2.0 * u.x;
    } else {
        float s = (1.0 - g * g) / (1.0 + g - 2.0 * g * u.x);
        c = -(1.0 + g * g - s * s) / (2.0 * g);
    }
    c = clamp(c, -1.0, 1.0);
    float sin_t = sqrt(max(0.0, 1.0 - c * c));
    float phi = 6.283185307179586 * u.y;
    return vec3(sin_t * cos(phi), sin_t * sin(phi), c);
}

// The part [x, y] of the ray o + t d, t in [0, tmax], inside the box the
// fog fills (all of it for a fog that fills all of space); empty when
// y <= x. t is in units of d.
vec2 fog_span(vec3 o, vec3 d, float tmax) {
    if (frame.fog_min.w == 0.0) return vec2(0.0, tmax);
    vec3 safe = mix(d, vec3(1e-30), lessThan(abs(d), vec3(1e-30)));
    vec3 ta = (frame.fog_min.xyz - o) / safe;
    vec3 tb = (frame.fog_max.xyz - o) / safe;
    vec3 lo = min(ta, tb), hi = max(ta, tb);
    return vec2(max(max(lo.x, lo.y), max(lo.z, 0.0)), min(min(hi.x, hi.y), min(hi.z, tmax)));
}

// The most tentative collisions one tracking loop takes through the
// density grid (a ray that would take more is ended: its light is lost,
// which no scene within the documented limits of docs/media.md comes near).
#define FOG_MAX_STEPS 4096u

#define FOG_GRID_VALUE(i) (uintBitsToFloat(WordsRef(frame.fog_grid_addr.xy).words[i]))

// The density grid's value at world point p (FOG_GRID): the grid spans the
// fog's box, a value at each cell's centre, interpolated trilinearly and
// clamped to the edge cells (src/scene/grid.rs: DensityGrid::lookup, and
// Mitsuba 3's gridvolume).
float fog_density(vec3 p) {
    uvec3 n = frame.fog_grid_size.xyz;
    vec3 x = (p - frame.fog_min.xyz) / (frame.fog_max.xyz - frame.fog_min.xyz) * vec3(n) - 0.5;
    vec3 f = floor(x);
    vec3 w = x - f;
    ivec3 top = ivec3(n) - 1;
    uvec3 a = uvec3(clamp(ivec3(f), ivec3(0), top));
    uvec3 b = uvec3(clamp(ivec3(f) + 1, ivec3(0), top));
    uint z0 = a.z * n.x * n.y, z1 = b.z * n.x * n.y, y0 = a.y * n.x, y1 = b.y * n.x;
    float c00 = mix(FOG_GRID_VALUE(z0 + y0 + a.x), FOG_GRID_VALUE(z0 + y0 + b.x), w.x);
    float c10 = mix(FOG_GRID_VALUE(z0 + y1 + a.x), FOG_GRID_VALUE(z0 + y1 + b.x), w.x);
    float c01 = mix(FOG_GRID_VALUE(z1 + y0 + a.x), FOG_GRID_VALUE(z1 + y0 + b.x), w.x);
    float c11 = mix(FOG_GRID_VALUE(z1 + y1 + a.x), FOG_GRID_VALUE(z1 + y1 + b.x), w.x);
    return mix(mix(c00, c10, w.y), mix(c01, c11, w.y), w.z);
}

// The fog's extinction at p (per channel).
vec3 fog_sigma_t(vec3 p) {
    return FOG_GRID ? frame.fog.rgb * fog_density(p) : frame.fog.rgb;
}

// A stream of uniform numbers for one tracking loop (rng_next), seeded by
// one draw of the path's sampler and by the sample pass: the loop takes as
// many numbers as it has tentative collisions, which no fixed set of
// sampler dimensions holds.
uint tracking_stream(inout uint rng) {
    return pcg_hash(sampler_draw_seed(rng) ^ pcg_hash(pc.sample_index ^ 0x5bd1e995u));
}

// The fog's transmittance along o + t dir (dir a unit vector) for t in
// [0, dist]: 0 for dist = 1e30 (a directional light, the environment)
// through a fog that fills all of space. Through a density grid, an
// unbiased estimate by ratio tracking (Novak et al. 2014): tentative
// collisions drawn against the majorant, each keeping 1 - sigma_t(x) /
// majorant of the light per channel.
vec3 fog_transmittance(vec3 o, vec3 dir, float dist, inout uint rng) {
    vec2 s = fog_span(o, dir, dist);
    if (!FOG_GRID) return exp(-frame.fog.rgb * max(s.y - s.x, 0.0));
    vec3 tr = vec3(1.0);
    if (!(s.y > s.x)) return tr;
    float mj = frame.fog_albedo.w;
    uint stream = tracking_stream(rng);
    float t = s.x;
    for (uint k = 0u; k < FOG_MAX_STEPS; ++k) {
        t -= log(1.0 - rng_next(stream)) / mj;
        if (t >= s.y) return tr;
        tr *= max(vec3(1.0) - fog_sigma_t(o + t * dir) / mj, vec3(0.0));
        if (max(tr.r, max(tr.g, tr.b)) <= 0.0) return tr;
    }
    return vec3(0.0);
}

// The part [t0, t1] of the segment origin + t dir, t in [0, len), that is
// inside the cone of spot light `light` (its apex, the axis it shines along, the
// cosine of its outer angle); false when none is. Inside the forward nappe
// of the cone, (dot(v, a))^2 >= cos^2 |v|^2 with dot(v, a) >= 0 for
// v = origin + t dir - apex: a quadratic in t, and, the cone being convex
// (its half-angle is under 90 degrees), one interval of the line.
bool spot_clip(GpuLight light, vec3 origin, vec3 dir, inout float t0, inout float t1) {
    vec3 ax = light.direction.xyz;
    float c2 = light.direction.w * light.direction.w;
    vec3 v = origin - light.position.xyz;
    float da = dot(dir, ax), va = dot(v, ax);
    float qa = da * da - c2 * dot(dir, dir);
    float qb = 2.0 * (da * va - c2 * dot(dir, v));
    float qc = va * va - c2 * dot(v, v);
    // The forward half-space of the apex.
    if (abs(da) < 1e-12) {
        if (va < 0.0) return false;
    } else if (da > 0.0) {
        t0 = max(t0, -va / da);
    } else {
        t1 = min(t1, -va / da);
    }
    float disc = qb * qb - 4.0 * qa * qc;
    if (abs(qa) < 1e-12) {
        // The line is parallel to the cone's surface: one root.
        if (abs(qb) < 1e-30) return qc >= 0.0 && t1 > t0;
        float r = -qc / qb;
        if (qb > 0.0) t0 = max(t0, r); else t1 = min(t1, r);
        return t1 > t0;
    }
    if (disc < 0.0) return qa > 0.0 && t1 > t0;
    float sq = sqrt(disc);
    float q = -0.5 * (qb + (qb >= 0.0 ? sq : -sq));
    float r1 = q / qa, r2 = abs(q) > 0.0 ? qc / q : r1;
    if (r1 > r2) { float x = r1; r1 = r2; r2 = x; }
    if (qa < 0.0) {
        // Inside between the roots.
        t0 = max(t0, r1);
        t1 = min(t1, r2);
        return t1 > t0;
    }
    // Inside outside the roots: one side is the backward nappe, cut by the
    // half-space above; keep the side that is left.
    float a0 = t0, a1 = min(t1, r1), b0 = max(t0, r2), b1 = t1;
    if (a1 > a0 && !(b1 > b0)) { t1 = a1; return true; }
    if (b1 > b0 && !(a1 > a0)) { t0 = b0; return true; }
    if (a1 > a0 && b1 > b0) {
        // Both (rounding at the apex): the longer.
        if (a1 - a0 >= b1 - b0) t1 = a1; else t0 = b0;
        return true;
    }
    return false;
}

// Equiangular sampling (Kulla and Fajardo 2012) of a point on the segment
// origin + t dir, t in [0, len), for the light scattered towards the
// punctual light `light`: t with density proportional to 1 / (its distance to
// the light)^2, uniform in the angle the light sees it at, so the points
// near the light, whose 1 / d^2 distance sampling finds too rarely (the
// fireflies of a spot light in haze), come with their density. For a spot
// light only the part of the segment inside its cone is sampled. False for
// a directional light (no point of the fog sees it through an unbounded
// medium) or when the segment, or its part in the cone, is empty.
// `travelled`: how far the ray went in the fog before t.
bool fog_equiangular(GpuLight light, vec3 origin, vec3 dir, float len, float u, out float t, out float pdf,
                     out float travelled) {
    t = 0.0;
    pdf = 0.0;
    travelled = 0.0;
    uint kind = light.kind.x;
    if (kind == LIGHT_DIRECTIONAL) return false;
    vec2 span = fog_span(origin, dir, len);
    float t0 = span.x, t1 = span.y;
    if (!(t1 > t0)) return false;
    if (kind == LIGHT_SPOT && !spot_clip(light, origin, dir, t0, t1)) return false;
    vec3 to_light = light.position.xyz - origin;
    float delta = dot(to_light, dir);
    float d = length(to_light - delta * dir);
    if (!(d > 1e-7)) return false;
    float a = atan((t0 - delta) / d);
    float b = atan((t1 - delta) / d);
    if (!(b > a)) return false;
    float y = d * tan(mix(a, b, u));
    t = delta + y;
    pdf = d / ((b - a) * (d * d + y * y));
    travelled = t - span.x;
    return t > 0.0 && t < len && pdf > 0.0;
}

// Distance sampling over a segment of length `seg` in a homogeneous medium
// of extinction st and single-scattering albedo `albedo`, u in [0, 1)^2. A
// channel is picked uniformly and the distance drawn from its exponential;
// the weight is the one-sample balance heuristic over the three channels'
// densities, so a coloured medium stays unbiased in every channel.
// Scattered (t >= 0): the throughput takes albedo sigma_t Tr / pdf; passed
// through (t < 0): Tr / P(pass). False when nothing more can come of it.
bool medium_distance(inout vec3 throughput, vec3 st, vec3 albedo, float seg, vec2 u, out float t) {
    float sc = u.x < (1.0 / 3.0) ? st.r : (u.x < (2.0 / 3.0) ? st.g : st.b);
    t = sc > 0.0 ? -log(1.0 - u.y) / sc : 1e30;
    if (t < seg) {
        vec3 tr = exp(-st * t);
        float pdf = dot(st * tr, vec3(1.0 / 3.0));
        if (!(pdf > 0.0)) return false;
        throughput *= albedo * st * tr / pdf;
        return max(throughput.r, max(throughput.g, throughput.b)) > 0.0;
    }
    t = -1.0;
    vec3 tr = exp(-st * seg);
    float pass = dot(tr, vec3(1.0 / 3.0));
    if (!(pass > 0.0)) return false;
    throughput *= tr / pass;
    return true;
}

// Distance sampling through the density grid over [t0, t1] of ray r: delta
// tracking against the majorant with the history-aware probabilities of
// Kutz et al. 2017's spectral tracking, so a coloured extinction stays
// unbiased in every channel. At each tentative collision the real one is
// taken with probability P = <thr, sigma_t> / <thr, majorant> (thr the
// throughput; P = sigma_t / majorant for a grey one), its weight
// sigma_s / (majorant P), else the null one with sigma_n / (majorant
// (1 - P)), sigma_n = majorant - sigma_t: both 1 and the albedo for a grey
// extinction. t_scatter >= 0 where a real collision scatters; false when
// nothing more can come of the ray.
bool fog_track(inout RayWorkItem r, float t0, float t1, inout uint rng, out float t_scatter) {
    t_scatter = -1.0;
    float mj = frame.fog_albedo.w;
    uint stream = tracking_stream(rng);
    float t = t0;
    for (uint k = 0u; k < FOG_MAX_STEPS; ++k) {
        t -= log(1.0 - rng_next(stream)) / mj;
        if (t >= t1) return true;
        vec3 st = fog_sigma_t(r.origin + t * r.dir);
        float real = dot(r.throughput, st);
        float all = dot(r.throughput, vec3(mj));
        if (!(all > 0.0)) return false;
        float p = real / all;
        if (rng_next(stream) < p) {
            r.throughput *= frame.fog_albedo.rgb * st / (mj * p);
            t_scatter = t;
            return max(r.throughput.r, max(r.throughput.g, r.throughput.b)) > 0.0;
        }
        r.throughput *= (vec3(mj) - st) / (mj * (1.0 - p));
    }
    return false;
}

// Distance sampling in the fog along ray r up to its closest hit h (on a
// miss, to infinity): medium_distance over the part of the segment in the
// fog's box (fog_track through a density grid). t_scatter >= 0 where it
// scattered.
bool fog_sample(inout RayWorkItem r, Hit h, inout uint rng, out float t_scatter) {
    // The part of the segment in the fog's box.
    vec2 span = fog_span(r.origin, r.dir, h.prim == NO_HIT ? 1e30 : h.t);
    if (FOG_GRID) {
        t_scatter = -1.0;
        return span.y > span.x ? fog_track(r, span.x, span.y, rng, t_scatter) : true;
    }
    vec2 u = sample_2d(rng);
    t_scatter = -1.0;
    if (!(span.y > span.x)) return true;
    float t;
    if (!medium_distance(r.throughput, frame.fog.rgb, frame.fog_albedo.rgb, span.y - span.x, u, t)) return false;
    if (t >= 0.0) t_scatter = span.x + t;
    return true;
}

#endif
