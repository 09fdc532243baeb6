#version 460
// Wavefront pass "indirect args": one thread turns the queue counters into
// VkDispatchIndirectCommands, so no count ever goes back to the host.
//   pc.count == 0 (before extend): freeze this depth's input counts, reset the
//                 append counters this depth writes, write the extend/shade args;
//   pc.count == 1 (after shade): freeze the shadow count, write the shadow args,
//                 record queue occupancy, flag any queue overflow.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 1, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"

void write_args(uint at, uint items) {
    dispatch_args[at] = (items + 63u) / 64u;
    dispatch_args[at + 1u] = 1u;
    dispatch_args[at + 2u] = 1u;
}

void main() {
    uint cap = pc.capacity;
    uint out_pair = pc.depth % 2u;
    uint in_pair = 1u - out_pair;
    uint d4 = pc.depth * 4u;
    if (pc.count == 0u) {
        uint na, nb;
        if (pc.depth == 0u) {
            bool adaptive = (frame.counts.w & FRAME_ADAPTIVE) != 0u;
            na = adaptive ? stats[STAT_LIVE_PIXELS] : pc.rows * frame.film.x;
            nb = 0u;
        } else {
            na = min(counters[CTR_REFLECT0 + 2u * in_pair], cap);
            nb = min(counters[CTR_REFRACT0 + 2u * in_pair], cap);
        }
        counters[CTR_ACTIVE_IN_A] = na;
        counters[CTR_ACTIVE_IN_B] = nb;
        counters[CTR_REFLECT0 + 2u * out_pair] = 0u;
        counters[CTR_REFRACT0 + 2u * out_pair] = 0u;
        counters[CTR_SHADOW] = 0u;
        write_args(ARGS_EXTEND, na + nb);
        depth_stats[d4] += na + nb;
    } else {
        uint ns = counters[CTR_SHADOW];
        uint nr = counters[CTR_REFLECT0 + 2u * out_pair];
        uint nt = counters[CTR_REFRACT0 + 2u * out_pair];
        if (ns > pc.shadow_capacity || nr > cap || nt > cap) {
            atomicAdd(stats[STAT_QUEUE_OVERFLOW], 1u);
        }
        ns = min(ns, pc.shadow_capacity);
        counters[CTR_ACTIVE_SHADOW] = ns;
        write_args(ARGS_SHADOW, ns);
        depth_stats[d4 + 1u] += ns;
        depth_stats[d4 + 2u] += min(nr, cap);
        depth_stats[d4 + 3u] += min(nt, cap);
    }
}
