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
};

// Tests leaf slot `slot`; shrinks hit.t on a closer hit. The slot holds what
// the test needs (GpuLeafPrim), so a triangle costs its three rows only.
bool intersect_slot(uint slot, vec3 o, vec3 d, float tmin, inout Hit hit) {
    uvec4 r0 = leaf_rows[3u * slot];
    uint ref = r0.w;
    uint kind = ref >> PRIM_KIND_SHIFT;
    uint index = ref & PRIM_INDEX_MASK;
    vec3 p0 = uintBitsToFloat(r0.xyz);
    float t, u = 0.0, v = 0.0;
    bool found;
    if (kind == PRIM_TRIANGLE) {
        vec3 e1 = uintBitsToFloat(leaf_rows[3u * slot + 1u].xyz);
        vec3 e2 = uintBitsToFloat(leaf_rows[3u * slot + 2u].xyz);
        found = intersect_triangle(p0, e1, e2, o, d, tmin, hit.t, t, u, v);
        // Cut-outs (alphaMode MASK) are not there for any ray.
        if (SCENE_HAS_MASKS && found && alpha_cut(triangles[index].material, index, u, v)) found = false;
    } else if (kind == PRIM_SPHERE) {
        float radius = uintBitsToFloat(leaf_rows[3u * slot + 1u].x);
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

// Closest hit in (tmin, tmax) when any_hit is false; otherwise the first hit
// found. An entry is an inner node or a leaf; an inner node tests its four
// quantised child boxes at once (plane t = q * a + b per axis, the near plane
// picked by the direction's sign), sorts the hit children by entry distance
// (a five-comparator network on registers), goes on with the nearest and
// pushes the others farthest first. Nothing in the loop touches an atomic:
// a stack overflow is a flag, counted once at the end.
Hit trace(vec3 o, vec3 d, float tmin, float tmax, bool any_hit) {
    Hit hit;
    hit.t = tmax;
    hit.prim = NO_HIT;
    hit.u = 0.0;
    hit.v = 0.0;
    hit.nodes = 0u;
    hit.prims = 0u;
    vec3 inv_d = safe_inverse(d);
    bvec3 neg = lessThan(inv_d, vec3(0.0));
    uint stack[BVH_STACK_SIZE];
    uint sp = 0u;
    uint entry = 0u;
    bool overflow = false;
    // While-while (Aila & Laine 2009): the lanes of a vector walk inner nodes
    // together until each holds a leaf (or is done), then test their leaves
    // together, so a mixed vector does not pay for both kinds every step.
    const uint DONE = EMPTY_ENTRY;
    while (entry != DONE) {
        while ((entry & LEAF_BIT) == 0u) {
            uvec4 r0 = node_rows[4u * entry];
            uvec4 children = node_rows[4u * entry + 1u];
            uvec4 r2 = node_rows[4u * entry + 2u];
            uvec2 r3 = node_rows[4u * entry + 3u].xy;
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
                entry = sp == 0u ? DONE : stack[--sp];
            }
        }
        if (entry == DONE) break;
        uint first = entry & LEAF_FIRST_MASK;
        uint count = ((entry >> LEAF_COUNT_SHIFT) & LEAF_COUNT_MASK) + 1u;
        hit.prims += count;
        bool done = false;
        for (uint slot = first; slot < first + count; ++slot) {
            if (intersect_slot(slot, o, d, tmin, hit) && any_hit) {
                done = true;
                break;
            }
        }
        if (done) break;
        entry = sp == 0u ? DONE : stack[--sp];
    }
    if (overflow) atomicAdd(stats[STAT_STACK_OVERFLOW], 1u);
    if (any_hit && hit.prim != NO_HIT) return hit;
    // Infinite planes live outside the BVH.
    uint plane_count = SCENE_HAS_PLANES ? frame.counts.z : 0u;
    for (uint i = 0u; i < plane_count; ++i) {
        GpuPlane pl = planes[i];
        float dn = dot(pl.normal_d.xyz, d);
        if (abs(dn) < 1e-30) continue;
        float t = (pl.normal_d.w - dot(pl.normal_d.xyz, o)) / dn;
        if (t > tmin && t < hit.t) {
            hit.t = t;
            hit.prim = (PRIM_PLANE << PRIM_KIND_SHIFT) | i;
            hit.u = 0.0;
            hit.v = 0.0;
            if (any_hit) return hit;
        }
    }
    return hit;
}

#endif
