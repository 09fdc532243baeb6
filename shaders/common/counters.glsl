// GPU-side counters (rays by type, faults). Appends are subgroup-aggregated:
// one atomic per subgroup instead of one per invocation.
#ifndef VKWAVE_COUNTERS_GLSL
#define VKWAVE_COUNTERS_GLSL
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#include "bindings.glsl"

void count_add(int slot, uint n) {
    uint total = subgroupAdd(n);
    if (subgroupElect() && total > 0u) {
        atomicAdd(stats[slot], total);
    }
}

#endif
