// BVH traversal: stack-based, nearest child first. Closest-hit and any-hit come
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
};

// Tests one primitive reference; shrinks hit.t on a closer hit.
bool intersect_prim(uint ref, vec3 o, vec3 d, float tmin, inout Hit hit) {
    uint kind = ref >> PRIM_KIND_SHIFT;
    uint index = ref & PRIM_INDEX_MASK;
    float t, u = 0.0, v = 0.0;
    bool found;
    if (kind == PRIM_TRIANGLE) {
        GpuTriangle tri = triangles[index];
        found = intersect_triangle(tri.v0, tri.e1.xyz, tri.e2.xyz, o, d, tmin, hit.t, t, u, v);
        // Cut-outs (alphaMode MASK) are not there for any ray.
        if (SCENE_HAS_MASKS && found && alpha_cut(tri.material, index, u, v)) found = false;
    } else if (kind == PRIM_SPHERE) {
        GpuSphere s = spheres[index];
        found = intersect_sphere(s.center, s.radius, o, d, tmin, hit.t, t);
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

bool leaf_hits(uint first, uint count, vec3 o, vec3 d, float tmin, bool any_hit, inout Hit hit) {
    bool found = false;
    for (uint i = first; i < first + count; ++i) {
        if (intersect_prim(prim_refs[i], o, d, tmin, hit)) {
            found = true;
            if (any_hit) return true;
        }
    }
    return found;
}

// Closest hit in (tmin, tmax) when any_hit is false; otherwise the first hit found.
Hit trace(vec3 o, vec3 d, float tmin, float tmax, bool any_hit) {
    Hit hit;
    hit.t = tmax;
    hit.prim = NO_HIT;
    hit.u = 0.0;
    hit.v = 0.0;
    vec3 inv_d = safe_inverse(d);
    uint stack[BVH_STACK_SIZE];
    uint sp = 0u;
    uint node = 0u;
    while (true) {
        GpuBvhNode n = nodes[node];
        float tl, tr;
        bool hl = intersect_aabb(n.l_min, n.l_max, o, inv_d, tmin, hit.t, tl);
        bool hr = intersect_aabb(n.r_min, n.r_max, o, inv_d, tmin, hit.t, tr);
        if (hl && n.l_count > 0u) {
            if (leaf_hits(n.l_child, n.l_count, o, d, tmin, any_hit, hit) && any_hit) return hit;
            hl = false;
        }
        if (hr && n.r_count > 0u) {
            if (leaf_hits(n.r_child, n.r_count, o, d, tmin, any_hit, hit) && any_hit) return hit;
            hr = false;
            // A closer hit in the right leaf may put the left box out of reach.
            hl = hl && tl <= hit.t;
        }
        if (hl && hr) {
            bool left_first = tl <= tr;
            uint near_node = left_first ? n.l_child : n.r_child;
            uint far_node = left_first ? n.r_child : n.l_child;
            if (sp < uint(BVH_STACK_SIZE)) {
                stack[sp++] = far_node;
            } else {
                atomicAdd(stats[STAT_STACK_OVERFLOW], 1u);
            }
            node = near_node;
        } else if (hl) {
            node = n.l_child;
        } else if (hr) {
            node = n.r_child;
        } else {
            if (sp == 0u) break;
            node = stack[--sp];
        }
    }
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
