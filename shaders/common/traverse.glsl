// BVH traversal: 4-wide quantised nodes, stack-based, nearest child first. Closest-hit and any-hit come
// from this one function; `any_hit` is a constant at every call site, so the
// compiler folds it. src/accel/traverse.rs is the CPU twin over the same nodes.
#ifndef VKWAVE_TRAVERSE_GLSL
#define VKWAVE_TRAVERSE_GLSL
#include "bindings.glsl"
#include "intersect.glsl"
#include "shapes.glsl"
#include "textures.glsl"

struct Hit {
    float t;
    uint prim;   // prim ref (kind << 28 | index), NO_HIT on a miss
    float u;
    float v;
    uint nodes;  // inner nodes fetched (cost heatmap, bench)
    uint prims;  // primitives tested
    uint inst;   // instance record (two-level BVH) of the hit mesh, NO_INST outside one
};

// Tests leaf slot `slot`; shrinks hit.t on a closer hit. The slot holds what
// the test needs (GpuLeafPrim), so a triangle costs its three rows only.
bool intersect_slot(uint slot, vec3 o, vec3 d, float tmin, inout Hit hit) {
    uvec4 r0 = LEAF_ROW(3u * slot);
    uint ref = r0.w;
    uint kind = ref >> PRIM_KIND_SHIFT;
    uint index = ref & PRIM_INDEX_MASK;
    vec3 p0 = uintBitsToFloat(r0.xyz);
    float t, u = 0.0, v = 0.0;
    bool found;
    if (kind == PRIM_TRIANGLE) {
        vec3 e1 = uintBitsToFloat(LEAF_ROW(3u * slot + 1u).xyz);
        vec3 e2 = uintBitsToFloat(LEAF_ROW(3u * slot + 2u).xyz);
        found = intersect_triangle(p0, e1, e2, o, d, tmin, hit.t, t, u, v);
        // Cut-outs (alphaMode MASK) are not there for any ray.
        if (SCENE_HAS_MASKS && found && alpha_cut(TRIANGLE(index).material, index, u, v)) found = false;
    } else if (SCENE_HAS_SPHERES && kind == PRIM_SPHERE) {
        float radius = uintBitsToFloat(LEAF_ROW(3u * slot + 1u).x);
        found = intersect_sphere(p0, radius, o, d, tmin, hit.t, t);
    } else if (SCENE_HAS_SHAPES) {
        found = intersect_shape(shapes[index], o, d, tmin, hit.t, t);
    } else {
        found = false;
    }
    if (found) {
        hit.t = t;
        hit.prim = ref;
        hit.u = u;
        hit.v = v;
    }
    return found;
}

// The four bytes of w as floats (exact: small integers).
vec4 plane_bytes(uint w) {
    return vec4(uvec4(w, w >> 8, w >> 16, w >> 24) & 0xFFu);
}

// Orders (t, entry) pairs by t.
void sort_pair(inout float ta, inout uint ea, inout float tb, inout uint eb) {
    if (tb < ta) {
        float t = ta; ta = tb; tb = t;
        uint e = ea; ea = eb; eb = e;
    }
}

// The BVH. An entry is an inner node or a leaf; an inner node tests its four
// quantised child boxes at once (plane t = q * a + b per axis, the near plane
// picked by the direction's sign), sorts the hit children by entry distance
// (a five-comparator network on registers), goes on with the nearest and
// pushes the others farthest first. Nothing in the loop touches an atomic:
// a stack overflow is a flag, counted once at the end.
// Two-level BVH: before an entry is popped, the world ray comes back if the
// stack is at the depth the current instance started at.
void leave_instance(uint sp, inout uint inst_base, inout uint cur_inst, inout vec3 o, inout vec3 d,
                    inout vec3 inv_d, inout bvec3 neg, vec3 world_o, vec3 world_d) {
    if (!SCENE_HAS_INSTANCES || sp != inst_base) return;
    inst_base = NO_INST;
    cur_inst = NO_INST;
    o = world_o;
    d = world_d;
    inv_d = safe_inverse(d);
    neg = lessThan(inv_d, vec3(0.0));
}

// With SCENE_HAS_INSTANCES the tree is a two-level BVH (src/accel/two_level.rs):
// a top-level leaf names instance records; the ray moves into the record's
// object space (direction not normalised: t is the same parameter) and walks
// its mesh's tree on the same stack, and the world ray comes back when the
// stack falls back to the depth it had there.
bool trace_bvh(vec3 world_o, vec3 world_d, float tmin, bool any_hit, inout Hit hit) {
    vec3 o = world_o, d = world_d;
    vec3 inv_d = safe_inverse(d);
    bvec3 neg = lessThan(inv_d, vec3(0.0));
    uint stack[BVH_STACK_SIZE];
    uint sp = 0u;
    uint entry = 0u;
    bool overflow = false;
    // Inside an instance: the stack depth it started at (NO_INST: at the top
    // level) and the inst its hits get.
    uint inst_base = NO_INST, cur_inst = NO_INST;
    // While-while (Aila & Laine 2009): the lanes of a vector walk inner nodes
    // together until each holds a leaf (or is done), then test their leaves
    // together, so a mixed vector does not pay for both kinds every step.
    const uint DONE = EMPTY_ENTRY;
    while (entry != DONE) {
        while ((entry & LEAF_BIT) == 0u) {
            uvec4 r0 = NODE_ROW(4u * entry);
            uvec4 children = NODE_ROW(4u * entry + 1u);
            uvec4 r2 = NODE_ROW(4u * entry + 2u);
            uvec2 r3 = NODE_ROW(4u * entry + 3u).xy;
            hit.nodes++;
            ivec3 e = ivec3(bitfieldExtract(int(r0.w), 0, 8), bitfieldExtract(int(r0.w), 8, 8),
                            bitfieldExtract(int(r0.w), 16, 8));
            vec3 a = vec3(ldexp(1.0, e.x), ldexp(1.0, e.y), ldexp(1.0, e.z)) * inv_d;
            vec3 b = (uintBitsToFloat(r0.xyz) - o) * inv_d;
            vec4 tnx = plane_bytes(neg.x ? r2.y : r2.x) * a.x + b.x;
            vec4 tfx = plane_bytes(neg.x ? r2.x : r2.y) * a.x + b.x;
            vec4 tny = plane_bytes(neg.y ? r2.w : r2.z) * a.y + b.y;
            vec4 tfy = plane_bytes(neg.y ? r2.z : r2.w) * a.y + b.y;
            vec4 tnz = plane_bytes(neg.z ? r3.y : r3.x) * a.z + b.z;
            vec4 tfz = plane_bytes(neg.z ? r3.x : r3.y) * a.z + b.z;
            vec4 t_enter = max(max(tnx, tny), max(tnz, vec4(tmin)));
            vec4 t_exit = min(min(tfx, tfy), min(tfz, vec4(hit.t)));
            bvec4 in_box = lessThanEqual(t_enter, t_exit);
            const float MISS = 3.0e38; // beyond any tmax
            float t0 = in_box.x ? t_enter.x : MISS, t1 = in_box.y ? t_enter.y : MISS;
            float t2 = in_box.z ? t_enter.z : MISS, t3 = in_box.w ? t_enter.w : MISS;
            uint c0 = children.x, c1 = children.y, c2 = children.z, c3 = children.w;
            sort_pair(t0, c0, t1, c1);
            sort_pair(t2, c2, t3, c3);
            sort_pair(t0, c0, t2, c2);
            sort_pair(t1, c1, t3, c3);
            sort_pair(t1, c1, t2, c2);
            if (t0 != MISS) {
                uint far_count = uint(t1 != MISS) + uint(t2 != MISS) + uint(t3 != MISS);
                if (sp + far_count > uint(BVH_STACK_SIZE)) {
                    overflow = true;
                } else {
                    if (t3 != MISS) stack[sp++] = c3;
                    if (t2 != MISS) stack[sp++] = c2;
                    if (t1 != MISS) stack[sp++] = c1;
                }
                entry = c0;
            } else {
                leave_instance(sp, inst_base, cur_inst, o, d, inv_d, neg, world_o, world_d);
                entry = sp == 0u ? DONE : stack[--sp];
            }
        }
        if (entry == DONE) break;
        uint first = entry & LEAF_FIRST_MASK;
        uint count = ((entry >> LEAF_COUNT_SHIFT) & LEAF_COUNT_MASK) + 1u;
        if (SCENE_HAS_INSTANCES && inst_base == NO_INST) {
            // A top-level leaf: consecutive records of two node slots; the
            // rest of the leaf waits on the stack.
            if (count > 1u) {
                if (sp == uint(BVH_STACK_SIZE)) {
                    overflow = true;
                } else {
                    stack[sp++] = LEAF_BIT | ((count - 2u) << LEAF_COUNT_SHIFT) | (first + 2u);
                }
            }
            uvec4 info = NODE_ROW(4u * first + 6u);
            inst_base = sp;
            if ((info.y & INSTANCE_IDENTITY) == 0u) {
                vec4 m0 = uintBitsToFloat(NODE_ROW(4u * first));
                vec4 m1 = uintBitsToFloat(NODE_ROW(4u * first + 1u));
                vec4 m2 = uintBitsToFloat(NODE_ROW(4u * first + 2u));
                o = vec3(dot(m0.xyz, world_o) + m0.w, dot(m1.xyz, world_o) + m1.w, dot(m2.xyz, world_o) + m2.w);
                d = vec3(dot(m0.xyz, world_d), dot(m1.xyz, world_d), dot(m2.xyz, world_d));
                inv_d = safe_inverse(d);
                neg = lessThan(inv_d, vec3(0.0));
                cur_inst = first;
            }
            entry = info.x;
            continue;
        }
        hit.prims += count;
        bool done = false;
        for (uint slot = first; slot < first + count; ++slot) {
            if (intersect_slot(slot, o, d, tmin, hit)) {
                hit.inst = cur_inst;
                if (any_hit) {
                    done = true;
                    break;
                }
            }
        }
        if (done) break;
        leave_instance(sp, inst_base, cur_inst, o, d, inv_d, neg, world_o, world_d);
        entry = sp == 0u ? DONE : stack[--sp];
    }
    return overflow;
}

// Word w of a grid, octree or kd-tree (src/accel/{grid,octree,kdtree}.rs).
uint accel_word(uint w) {
    return NODE_ROW(w >> 2u)[w & 3u];
}

// (t_enter, t_exit) of o + t d in [lo, hi], clipped to [tmin, tmax]: a miss
// when x > y (src/accel/mod.rs: slab).
vec2 slab(vec3 lo, vec3 hi, vec3 o, vec3 inv_d, float tmin, float tmax) {
    vec3 a = (lo - o) * inv_d;
    vec3 b = (hi - o) * inv_d;
    vec3 near = min(a, b), far = max(a, b);
    return vec2(max(max(max(near.x, near.y), near.z), tmin), min(min(min(far.x, far.y), far.z), tmax));
}

#define ACCEL_INF uintBitsToFloat(0x7F800000u)

// Uniform grid, 3D-DDA (src/accel/grid.rs: trace, step for step). A cell's
// primitives are tested with t_max cut to the cell's exit, so the first cell
// with a hit has the closest one.
void trace_grid(vec3 o, vec3 d, float tmin, bool any_hit, inout Hit hit) {
    uvec4 h0 = NODE_ROW(0), h1 = NODE_ROW(1), h2 = NODE_ROW(2), h3 = NODE_ROW(3);
    vec3 gmin = uintBitsToFloat(h0.xyz);
    vec3 cell = uintBitsToFloat(h1.xyz);
    vec3 inv_cell = uintBitsToFloat(h2.xyz);
    uint cells_base = h0.w, refs_base = h1.w;
    ivec3 res = ivec3(h3.xyz);
    vec3 inv_d = safe_inverse(d);
    vec2 t = slab(gmin, gmin + vec3(res) * cell, o, inv_d, tmin, hit.t);
    if (t.x > t.y) return;
    float t1 = t.y;
    ivec3 c = clamp(ivec3(floor((o + d * t.x - gmin) * inv_cell)), ivec3(0), res - ivec3(1));
    ivec3 stp = ivec3(greaterThan(d, vec3(0.0))) - ivec3(lessThan(d, vec3(0.0)));
    vec3 t_next;
    for (int a = 0; a < 3; ++a) {
        t_next[a] = stp[a] == 0 ? ACCEL_INF
                                : (gmin[a] + float(c[a] + int(stp[a] > 0)) * cell[a] - o[a]) * inv_d[a];
    }
    for (;;) {
        float t_exit = min(min(min(t_next.x, t_next.y), t_next.z), t1);
        hit.nodes++;
        uint ci = uint(c.x) + uint(res.x) * (uint(c.y) + uint(res.y) * uint(c.z));
        uint first = accel_word(cells_base + ci), last = accel_word(cells_base + ci + 1u);
        hit.prims += last - first;
        float saved = hit.t;
        if (!any_hit) hit.t = min(hit.t, t_exit);
        bool found = false;
        for (uint k = first; k < last; ++k) {
            if (intersect_slot(accel_word(refs_base + k), o, d, tmin, hit)) {
                found = true;
                if (any_hit) return;
            }
        }
        if (found) return;
        hit.t = saved;
        int a = (t_next.x <= t_next.y && t_next.x <= t_next.z) ? 0 : (t_next.y <= t_next.z ? 1 : 2);
        if (t_next[a] > t1) return;
        c[a] += stp[a];
        if (c[a] < 0 || c[a] >= res[a]) return;
        t_next[a] = (gmin[a] + float(c[a] + int(stp[a] > 0)) * cell[a] - o[a]) * inv_d[a];
    }
}

// Adaptive octree, front to back (src/accel/octree.rs: trace): a popped node
// is slab-tested against (tmin, closest hit); an inner node pushes the
// children the ray passes through (entry child from the side of each mid
// plane, then one bit flipped per plane crossed, by crossing order),
// farthest first.
bool trace_octree(vec3 o, vec3 d, float tmin, bool any_hit, inout Hit hit) {
    vec3 inv_d = safe_inverse(d);
    uint stack[OCTREE_STACK_SIZE];
    stack[0] = 0u;
    uint sp = 1u;
    bool overflow = false;
    while (sp > 0u) {
        uint n = stack[--sp];
        uvec4 r0 = NODE_ROW(1u + 2u * n), r1 = NODE_ROW(2u + 2u * n);
        vec3 lo = uintBitsToFloat(r0.xyz), hi = uintBitsToFloat(r1.xyz);
        vec2 t = slab(lo, hi, o, inv_d, tmin, hit.t);
        if (t.x > t.y) continue;
        hit.nodes++;
        if ((r0.w & OCTREE_LEAF) != 0u) {
            uint count = r0.w & ~OCTREE_LEAF;
            hit.prims += count;
            for (uint k = r1.w; k < r1.w + count; ++k) {
                if (intersect_slot(accel_word(k), o, d, tmin, hit) && any_hit) return overflow;
            }
            continue;
        }
        vec3 c = (lo + hi) * 0.5;
        vec3 tm = vec3(ACCEL_INF);
        uint k = 0u;
        for (int a = 0; a < 3; ++a) {
            bool upper;
            if (d[a] > 0.0) {
                tm[a] = (c[a] - o[a]) * inv_d[a];
                upper = tm[a] <= t.x;
            } else if (d[a] < 0.0) {
                tm[a] = (c[a] - o[a]) * inv_d[a];
                upper = tm[a] > t.x;
            } else {
                upper = o[a] >= c[a];
            }
            k |= uint(upper) << a;
        }
        uvec3 ax = uvec3(0u, 1u, 2u);
        if (tm[ax.y] < tm[ax.x]) ax.xy = ax.yx;
        if (tm[ax.z] < tm[ax.y]) ax.yz = ax.zy;
        if (tm[ax.y] < tm[ax.x]) ax.xy = ax.yx;
        uint order[4];
        order[0] = k;
        uint count = 1u;
        for (int i = 0; i < 3; ++i) {
            uint a = ax[i];
            if (tm[a] > t.x && tm[a] < t.y) {
                k ^= 1u << a;
                order[count++] = k;
            }
        }
        uint mask = r0.w & 0xFFu;
        for (uint i = count; i-- > 0u;) {
            uint ch = order[i];
            if (((mask >> ch) & 1u) == 0u) continue;
            if (sp == uint(OCTREE_STACK_SIZE)) {
                overflow = true;
            } else {
                stack[sp++] = r1.w + bitCount(mask & ((1u << ch) - 1u));
            }
        }
    }
    return overflow;
}

// kd-tree, interval stack, near child first (src/accel/kdtree.rs: trace).
bool trace_kdtree(vec3 o, vec3 d, float tmin, bool any_hit, inout Hit hit) {
    vec3 inv_d = safe_inverse(d);
    vec2 t = slab(uintBitsToFloat(NODE_ROW(0).xyz), uintBitsToFloat(NODE_ROW(1).xyz), o, inv_d, tmin, hit.t);
    if (t.x > t.y) return false;
    float t0 = t.x, t1 = t.y;
    uint st_node[KD_STACK_SIZE];
    float st_t0[KD_STACK_SIZE], st_t1[KD_STACK_SIZE];
    uint sp = 0u;
    bool overflow = false;
    uint n = 0u;
    for (;;) {
        if (t0 <= hit.t) {
            uvec4 r = NODE_ROW(2u + (n >> 1u));
            uvec2 w = (n & 1u) != 0u ? r.zw : r.xy;
            if ((w.y & 3u) != KD_LEAF) {
                hit.nodes++;
                uint axis = w.y & 3u;
                float split = uintBitsToFloat(w.x);
                uint left = n + 1u, right = w.y >> 2u;
                float oa = o[axis], da = d[axis];
                uint far_node = 0u;
                float far_t0 = 0.0, far_t1 = 0.0;
                bool push = false;
                if (da == 0.0) {
                    // Parallel to the plane: the origin's side, or both when
                    // the ray lies in it.
                    if (oa < split) {
                        n = left;
                    } else if (oa > split) {
                        n = right;
                    } else {
                        push = true;
                        far_node = right;
                        far_t0 = t0;
                        far_t1 = t1;
                        n = left;
                    }
                } else {
                    float ts = (split - oa) * inv_d[axis];
                    bool below_first = oa < split || (oa == split && da <= 0.0);
                    uint near_node = below_first ? left : right;
                    uint other = below_first ? right : left;
                    if (ts > t1 || ts <= 0.0) {
                        n = near_node;
                    } else if (ts < t0) {
                        n = other;
                    } else {
                        push = true;
                        far_node = other;
                        far_t0 = ts;
                        far_t1 = t1;
                        n = near_node;
                        t1 = ts;
                    }
                }
                if (push) {
                    if (sp == uint(KD_STACK_SIZE)) {
                        overflow = true;
                    } else {
                        st_node[sp] = far_node;
                        st_t0[sp] = far_t0;
                        st_t1[sp] = far_t1;
                        sp++;
                    }
                }
                continue;
            }
            uint count = w.y >> 2u;
            hit.prims += count;
            for (uint k = w.x; k < w.x + count; ++k) {
                if (intersect_slot(accel_word(k), o, d, tmin, hit) && any_hit) return overflow;
            }
            // Everything left on the stack starts at or beyond t1.
            if (hit.prim != NO_HIT && hit.t <= t1) return overflow;
        }
        if (sp == 0u) return overflow;
        sp--;
        n = st_node[sp];
        t0 = st_t0[sp];
        t1 = st_t1[sp];
    }
    return overflow;
}

// Closest hit in (tmin, tmax) when any_hit is false; otherwise the first hit
// found. The structure is the one the scene was uploaded with (ACCEL_KIND, a
// specialization constant: only its loop is compiled); the infinite planes
// come after it.
Hit trace(vec3 o, vec3 d, float tmin, float tmax, bool any_hit) {
    Hit hit;
    hit.t = tmax;
    hit.prim = NO_HIT;
    hit.u = 0.0;
    hit.v = 0.0;
    hit.nodes = 0u;
    hit.prims = 0u;
    hit.inst = NO_INST;
    bool overflow = false;
    if (ACCEL_KIND == ACCEL_GRID) {
        trace_grid(o, d, tmin, any_hit, hit);
    } else if (ACCEL_KIND == ACCEL_OCTREE) {
        overflow = trace_octree(o, d, tmin, any_hit, hit);
    } else if (ACCEL_KIND == ACCEL_KDTREE) {
        overflow = trace_kdtree(o, d, tmin, any_hit, hit);
    } else {
        overflow = trace_bvh(o, d, tmin, any_hit, hit);
    }
    if (overflow) atomicAdd(stats[STAT_STACK_OVERFLOW], 1u);
    if (any_hit && hit.prim != NO_HIT) return hit;
    // Infinite planes live outside the acceleration structure.
    uint plane_count = SCENE_HAS_PLANES ? frame.counts.z : 0u;
    for (uint i = 0u; i < plane_count; ++i) {
        GpuPlane pl = planes[i];
        float dn = dot(pl.normal_d.xyz, d);
        if (abs(dn) < 1e-30) continue;
        float t = (pl.normal_d.w - dot(pl.normal_d.xyz, o)) / dn;
        if (t > tmin && t < hit.t) {
            hit.t = t;
            hit.prim = (PRIM_PLANE << PRIM_KIND_SHIFT) | i;
            hit.inst = NO_INST;
            hit.u = 0.0;
            hit.v = 0.0;
            if (any_hit) return hit;
        }
    }
    return hit;
}

#endif
