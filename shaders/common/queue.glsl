// Wavefront queues: SoA storage of the work items (row r of item i lives at
// [r * capacity + i], so neighbouring invocations touch neighbouring vec4s)
// and appends with one atomic per subgroup (QUEUE_APPEND_NAIVE=1: one per item).
#ifndef VKWAVE_QUEUE_GLSL
#define VKWAVE_QUEUE_GLSL
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_ballot : require
#include "bindings.glsl"

#ifndef QUEUE_APPEND_NAIVE
#define QUEUE_APPEND_NAIVE 0
#endif

// Slot for one item in the queue counted by counters[slot]; all active
// invocations call it, those with want == false take no slot.
uint queue_append(uint slot, bool want) {
#if QUEUE_APPEND_NAIVE
    return want ? atomicAdd(counters[slot], 1u) : 0u;
#else
    uvec4 ballot = subgroupBallot(want);
    uint total = subgroupBallotBitCount(ballot);
    uint base = 0u;
    if (subgroupElect() && total > 0u) base = atomicAdd(counters[slot], total);
    base = subgroupBroadcastFirst(base);
    return base + subgroupBallotExclusiveBitCount(ballot);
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

// Adds to a pixel's radiance for this sample pass. Where many rays of one
// pixel may add at once (Whitted's ray tree below depth 0; several light
// samples per hit): a compare-and-swap loop per channel, so no float-atomics
// feature is needed. Where the pass sees each pixel at most once
// (`exclusive`), a plain read-add-write: lavapipe runs every atomic as a loop
// over the lanes.
void radiance_add(uint pixel, vec3 v, bool exclusive) {
    if (exclusive) {
        uint idx = pixel * 4u;
        vec3 old = uintBitsToFloat(uvec3(radiance_bits[idx], radiance_bits[idx + 1u], radiance_bits[idx + 2u]));
        uvec3 sum = floatBitsToUint(old + v);
        radiance_bits[idx] = sum.x;
        radiance_bits[idx + 1u] = sum.y;
        radiance_bits[idx + 2u] = sum.z;
        return;
    }
    for (uint c = 0u; c < 3u; ++c) {
        if (v[c] == 0.0) continue;
        uint idx = pixel * 4u + c;
        uint old = radiance_bits[idx];
        while (true) {
            uint desired = floatBitsToUint(uintBitsToFloat(old) + v[c]);
            uint seen = atomicCompSwap(radiance_bits[idx], old, desired);
            if (seen == old) break;
            old = seen;
        }
    }
}

#endif
