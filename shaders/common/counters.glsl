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

// Takes one item of the work counted by stats[slot] for every active
// invocation with want (one atomic per subgroup); the others get 0.
uint stats_take(int slot, bool want) {
    uvec4 ballot = subgroupBallot(want);
    uint total = subgroupBallotBitCount(ballot);
    uint base = 0u;
    if (subgroupElect() && total > 0u) base = atomicAdd(stats[slot], total);
    base = subgroupBroadcastFirst(base);
    return want ? base + subgroupBallotExclusiveBitCount(ballot) : 0u;
}

#endif
