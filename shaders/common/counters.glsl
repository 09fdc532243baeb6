// GPU-side counters (rays by type, faults). Appends are subgroup-aggregated:
// one atomic per subgroup instead of one per invocation.
#ifndef VKWAVE_COUNTERS_GLSL
#define VKWAVE_COUNTERS_GLSL
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_ballot : require
#include "bindings.glsl"

void count_add(int slot, uint n) {
    uint total = subgroupAdd(n);
    if (subgroupElect() && total > 0u) {
        atomicAdd(stats[slot], total);
    }
}

// One atomic per subgroup for a count in BUF[slot]: NAME(slot, want)
// adds the number of active invocations with want and gives each of them
// its own value of the count before (in lane order), the others 0. For
// work handed out (stats_take) and queue and list slots (queue.glsl,
// adaptive.comp).
#define DEFINE_SUBGROUP_TAKE(NAME, BUF) \
    uint NAME(uint slot, bool want) { \
        uvec4 ballot = subgroupBallot(want); \
        uint total = subgroupBallotBitCount(ballot); \
        uint base = 0u; \
        if (subgroupElect() && total > 0u) base = atomicAdd(BUF[slot], total); \
        base = subgroupBroadcastFirst(base); \
        return want ? base + subgroupBallotExclusiveBitCount(ballot) : 0u; \
    }

DEFINE_SUBGROUP_TAKE(stats_take, stats)

#endif
