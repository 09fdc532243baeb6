// Wavefront queues: SoA storage of the work items (row r of item i lives at
// [r * capacity + i], so neighbouring invocations touch neighbouring vec4s)
// and appends with one atomic per subgroup (QUEUE_APPEND_NAIVE=1: one per item).
#ifndef VKWAVE_QUEUE_GLSL
#define VKWAVE_QUEUE_GLSL
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_ballot : require
#include "counters.glsl"

#ifndef QUEUE_APPEND_NAIVE
#define QUEUE_APPEND_NAIVE 0
#endif

DEFINE_SUBGROUP_TAKE(counters_take, counters)

// Slot for one item in the queue counted by counters[slot]; all active
// invocations call it, those with want == false take no slot.
uint queue_append(uint slot, bool want) {
#if QUEUE_APPEND_NAIVE
    return want ? atomicAdd(counters[slot], 1u) : 0u;
#else
    return counters_take(slot, want);
#endif
}

#define DEFINE_RAY_QUEUE_ACCESS(NAME, BUF) \
    RayWorkItem NAME##_load(uint i, uint cap) { \
        vec4 a = BUF[i]; vec4 b = BUF[cap + i]; vec4 c = BUF[2u * cap + i]; \
        RayWorkItem r; \
        r.origin = a.xyz; r.pixel = floatBitsToUint(a.w); \
        r.dir = b.xyz; r.id = floatBitsToUint(b.w); \
        r.throughput = c.xyz; r.pdf = c.w; \
        return r; \
    } \
    void NAME##_store(uint i, uint cap, RayWorkItem r) { \
        BUF[i] = vec4(r.origin, uintBitsToFloat(r.pixel)); \
        BUF[cap + i] = vec4(r.dir, uintBitsToFloat(r.id)); \
        BUF[2u * cap + i] = vec4(r.throughput, r.pdf); \
    }

DEFINE_RAY_QUEUE_ACCESS(queue_in_a, queue_in_a)
DEFINE_RAY_QUEUE_ACCESS(queue_in_b, queue_in_b)
DEFINE_RAY_QUEUE_ACCESS(reflect_queue, reflect_queue)
DEFINE_RAY_QUEUE_ACCESS(refract_queue, refract_queue)

// Item i of this depth's input: the reflected rays of the previous depth, then
// its refracted rays (at depth 0, the camera rays in queue A).
RayWorkItem input_ray(uint i) {
    uint na = counters[CTR_ACTIVE_IN_A];
    return i < na ? queue_in_a_load(i, pc.capacity) : queue_in_b_load(i - na, pc.capacity);
}

ShadowRayWorkItem shadow_load(uint i) {
    uint cap = pc.shadow_capacity;
    vec4 a = shadow_queue[i]; vec4 b = shadow_queue[cap + i]; vec4 c = shadow_queue[2u * cap + i];
    ShadowRayWorkItem s;
    s.origin = a.xyz; s.pixel = floatBitsToUint(a.w);
    s.dir = b.xyz; s.tmax = b.w;
    s.contribution = c.xyz; s.pad0 = 0u;
    return s;
}

void shadow_store(uint i, ShadowRayWorkItem s) {
    uint cap = pc.shadow_capacity;
    shadow_queue[i] = vec4(s.origin, uintBitsToFloat(s.pixel));
    shadow_queue[cap + i] = vec4(s.dir, s.tmax);
    shadow_queue[2u * cap + i] = vec4(s.contribution, 0.0);
}

// Whether this depth's shade pass sees each pixel at most once: camera rays
// (depth 0), or every depth of the path tracer (one path per pixel).
bool shade_exclusive() {
    return pc.depth == 0u || (frame.counts.w & FRAME_ONE_PATH) != 0u;
}

// Whether this depth's shadow pass does: the shade pass did, and each hit
// made at most one shadow ray.
bool shadow_exclusive() {
    return shade_exclusive() && (frame.counts.w & FRAME_ONE_LIGHT_SAMPLE) != 0u;
}

// Adds to a pixel's radiance for this sample pass, in 32.32 fixed point
// (per channel a 64-bit integer as two words, RADIANCE_WORDS words a pixel:
// r lo, r hi, g lo, g hi, b lo, b hi, a non-finite flag, pad). Integer sums
// do not depend on the order of the adds, so a pixel's radiance is the same
// bits however the passes' invocations were scheduled: a tile renders the
// same pixels as the whole image (--tile), and a render is reproducible.
// Where many rays of one pixel may add at once (Whitted's ray tree below
// depth 0; several light samples per hit) the low word is an atomic add and
// its carry goes into the high word's; where the pass sees each pixel at
// most once (`exclusive`), a plain read-add-write: lavapipe runs every
// atomic as a loop over the lanes. A contribution is clamped to [0, 2^31]
// per channel (fixed point's range; radiance is never negative); a NaN or
// infinity sets the flag, and accumulate hands the film a NaN sample.
#define RADIANCE_WORDS 8u
#define RADIANCE_ONE 4294967296.0

void radiance_add(uint pixel, vec3 v, bool exclusive) {
    uint base = pixel * RADIANCE_WORDS;
    if (any(isnan(v)) || any(isinf(v))) {
        if (exclusive) radiance_bits[base + 6u] = 1u;
        else atomicOr(radiance_bits[base + 6u], 1u);
        return;
    }
    for (uint c = 0u; c < 3u; ++c) {
        float x = clamp(v[c], 0.0, 2147483648.0);
        if (x == 0.0) continue;
        float whole = floor(x);
        uint hi = uint(whole);
        uint lo = uint((x - whole) * RADIANCE_ONE);
        uint i = base + 2u * c;
        if (exclusive) {
            uint old = radiance_bits[i];
            uint sum = old + lo;
            radiance_bits[i] = sum;
            radiance_bits[i + 1u] += hi + (sum < old ? 1u : 0u);
        } else {
            uint old = atomicAdd(radiance_bits[i], lo);
            uint carry = old + lo < old ? 1u : 0u;
            if (hi + carry != 0u) atomicAdd(radiance_bits[i + 1u], hi + carry);
        }
    }
}

// The pixel's radiance so far as floats (NaN if a contribution was not
// finite), and its words cleared for the next pass.
vec3 radiance_take(uint pixel) {
    uint base = pixel * RADIANCE_WORDS;
    vec3 v;
    for (uint c = 0u; c < 3u; ++c) {
        uint lo = radiance_bits[base + 2u * c];
        uint hi = radiance_bits[base + 2u * c + 1u];
        v[c] = float(hi) + float(lo) * (1.0 / RADIANCE_ONE);
        radiance_bits[base + 2u * c] = 0u;
        radiance_bits[base + 2u * c + 1u] = 0u;
    }
    if (radiance_bits[base + 6u] != 0u) {
        v = vec3(uintBitsToFloat(0x7fc00000u));
        radiance_bits[base + 6u] = 0u;
    }
    return v;
}

#endif
