// Caustic photons (--caustics, SCENE_HAS_CAUSTICS): the light paths that a
// path tracer samples badly -- light through one or more delta (smooth
// mirror or glass) scatterings onto a surface that scatters diffusely or
// glossily, L S+ D in Heckbert's notation -- are traced from the lights
// (photon.comp) and stored where they land, in a hash grid built on the
// device every sample pass; the path tracer gathers them at its vertices
// and does not count the paths they stand for (integrator.glsl). Each pass
// is one independent density estimate with a radius that shrinks as
// r_n^2 = r_1^2 n^(alpha - 1), alpha = 2/3 (Knaus & Zwicker 2011,
// probabilistic progressive photon mapping), so the average of the passes
// converges to the path tracer's expectation: bias and variance both go to
// zero with the number of samples.
//
// A record is two uvec4 rows: the position and the next record of its
// grid cell (index + 1; 0 ends the list); the photon's power as half
// floats (relative to frame.photon.y / photons traced), the number of
// delta scatterings it made since the light, the direction it came from
// and the surface's geometric normal (octahedral, snorm16).
#ifndef VKWAVE_PHOTONS_GLSL
#define VKWAVE_PHOTONS_GLSL
#include "bindings.glsl"

layout(buffer_reference, std430, buffer_reference_align = 16) buffer PhotonRef { uvec4 photon_rows[]; };
layout(buffer_reference, std430, buffer_reference_align = 4) buffer PhotonHeadRef { uint photon_heads[]; };
#define PHOTON_ROWS (PhotonRef(frame.photon_addr.xy).photon_rows)
#define PHOTON_HEADS (PhotonHeadRef(frame.photon_addr.zw).photon_heads)

// The gather radius of this sample pass, squared.
float photon_radius2() {
    return frame.photon.x * pow(float(pc.sample_index + 1u), -1.0 / 3.0);
}

// The hash grid's cells are 2r wide, so a disc of radius r about any point
// lies in the 2 x 2 x 2 cells from photon_cell(p - r).
ivec3 photon_cell(vec3 p, float inv_cell) {
    return ivec3(floor(p * inv_cell));
}

uint photon_bucket(ivec3 c) {
    uvec3 u = uvec3(c);
    return ((u.x * 73856093u) ^ (u.y * 19349663u) ^ (u.z * 83492791u)) & frame.photon_counts.z;
}

vec2 oct_encode(vec3 n) {
    n /= abs(n.x) + abs(n.y) + abs(n.z);
    vec2 e = n.xy;
    if (n.z < 0.0) e = (1.0 - abs(n.yx)) * vec2(n.x >= 0.0 ? 1.0 : -1.0, n.y >= 0.0 ? 1.0 : -1.0);
    return e;
}

vec3 oct_decode(vec2 e) {
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    float t = max(-n.z, 0.0);
    n.x += n.x >= 0.0 ? -t : t;
    n.y += n.y >= 0.0 ? -t : t;
    return normalize(n);
}

// Stores a photon arriving at p (geometric normal ng, from direction wi)
// with power beta after `bounces` delta scatterings. False when the records
// are full (counted: the render reports the loss).
bool photon_store(vec3 p, vec3 ng, vec3 wi, vec3 beta, uint bounces) {
    uint slot = atomicAdd(stats[STAT_PHOTONS], 1u);
    if (slot >= frame.photon_counts.y) return false;
    float inv_cell = 0.5 * inversesqrt(photon_radius2());
    uint bucket = photon_bucket(photon_cell(p, inv_cell));
    uvec4 b = uvec4(packHalf2x16(beta.rg), packHalf2x16(vec2(beta.b, 0.0)) | (bounces << 16u),
                    packSnorm2x16(oct_encode(wi)), packSnorm2x16(oct_encode(ng)));
    PHOTON_ROWS[2u * slot + 1u] = b;
    uint next = atomicExchange(PHOTON_HEADS[bucket], slot + 1u);
    PHOTON_ROWS[2u * slot] = uvec4(floatBitsToUint(p), next);
    return true;
}

// A gather about p: the photons within the pass's radius on a surface of
// the same orientation (|n . ng| > 0.9, either side: what went through a
// thin surface is the transmission lobes' to take) that made at most
// max_bounces delta scatterings.
struct PhotonQuery {
    vec3 p;
    vec3 n;
    float r2;
    float inv_cell;
    ivec3 c0;
    uint cell;    // the next of the 8 cells to open
    uint node;    // the next record of the open cell (index + 1; 0: none)
    uint max_bounces;
};

PhotonQuery photon_query(vec3 p, vec3 n, uint max_bounces) {
    PhotonQuery q;
    q.p = p;
    q.n = n;
    q.r2 = photon_radius2();
    q.inv_cell = 0.5 * inversesqrt(q.r2);
    q.c0 = photon_cell(p - vec3(sqrt(q.r2)), q.inv_cell);
    q.cell = 0u;
    q.node = 0u;
    q.max_bounces = max_bounces;
    return q;
}

// The next photon of the query: the direction it came from and its power
// (relative). False when there are no more.
bool photon_next(inout PhotonQuery q, out vec3 wi, out vec3 beta) {
    wi = vec3(0.0);
    beta = vec3(0.0);
    while (true) {
        ivec3 c = q.c0 + ivec3(uvec3(q.cell - 1u, (q.cell - 1u) >> 1u, (q.cell - 1u) >> 2u) & 1u);
        while (q.node == 0u) {
            if (q.cell >= 8u) return false;
            c = q.c0 + ivec3(uvec3(q.cell, q.cell >> 1u, q.cell >> 2u) & 1u);
            q.cell++;
            q.node = PHOTON_HEADS[photon_bucket(c)];
        }
        uvec4 a = PHOTON_ROWS[2u * (q.node - 1u)];
        uvec4 b = PHOTON_ROWS[2u * (q.node - 1u) + 1u];
        q.node = a.w;
        vec3 pp = uintBitsToFloat(a.xyz);
        vec3 d = pp - q.p;
        // Cells that share a bucket share its list: a photon counts in its
        // own cell only.
        if (dot(d, d) > q.r2 || (b.y >> 16u) > q.max_bounces
            || photon_cell(pp, q.inv_cell) != c) continue;
        if (abs(dot(oct_decode(unpackSnorm2x16(b.w)), q.n)) < 0.9) continue;
        wi = oct_decode(unpackSnorm2x16(b.z));
        beta = vec3(unpackHalf2x16(b.x), unpackHalf2x16(b.y & 0xFFFFu).x);
        return true;
    }
    return false;
}

// A sum of a gather's terms that does not depend on their order: the order
// of a cell's list is the order the photons were stored in, which the
// scheduling of the photon pass decides, and float additions in another
// order round differently. In 32.32 fixed point per channel (as the
// wavefront's radiance_add: terms clamped to [0, 2^31]), so a render, its
// batches and its farm tiles are the same bits however the passes ran; a
// non-finite term makes the sum NaN.
struct PhotonSum {
    uvec3 lo;
    uvec3 hi;
    bool bad;
};

PhotonSum photon_sum_zero() {
    PhotonSum s;
    s.lo = uvec3(0u);
    s.hi = uvec3(0u);
    s.bad = false;
    return s;
}

void photon_sum_add(inout PhotonSum s, vec3 v) {
    if (any(isnan(v)) || any(isinf(v))) s.bad = true;
    for (uint c = 0u; c < 3u; ++c) {
        float x = clamp(v[c], 0.0, 2147483648.0);
        float whole = floor(x);
        uint lo = uint((x - whole) * 4294967296.0);
        uint sum = s.lo[c] + lo;
        s.hi[c] += uint(whole) + (sum < s.lo[c] ? 1u : 0u);
        s.lo[c] = sum;
    }
}

vec3 photon_sum_value(PhotonSum s) {
    if (s.bad) return vec3(uintBitsToFloat(0x7fc00000u));
    return vec3(s.hi) + vec3(s.lo) * (1.0 / 4294967296.0);
}

#endif
