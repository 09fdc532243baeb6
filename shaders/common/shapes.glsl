// Analytic primitives with an object-to-world transform. The ray goes into
// object space (not renormalised, so t means the same in both spaces), meets
// the canonical shape there, and the normal comes back by the inverse
// transpose, which is right under non-uniform scale. src/accel/shapes.rs is
// the CPU twin. Canonical shapes (object space):
//   SHAPE_ELLIPSOID  unit sphere at the origin
//   SHAPE_BOX        [-1, 1]^3
//   SHAPE_CYLINDER   radius 1 about +y, y in [-1, 1], with caps
//   SHAPE_CONE       apex (0, 1, 0), base radius 1 at y = -1, with base cap
//   SHAPE_DISK       unit disk in y = 0 (params.x: inner radius of a hole)
//   SHAPE_POLYGON    polygon in y = 0, vertices (x, z) in polygon_verts;
//                    params.y = 1: convex (edge tests), else even-odd
//                    crossings over rings (holes allowed)
#ifndef VKWAVE_SHAPES_GLSL
#define VKWAVE_SHAPES_GLSL
#include "bindings.glsl"
#include "intersect.glsl"

vec3 shape_point_to_object(GpuShape s, vec3 p) {
    return vec3(dot(s.w2o0.xyz, p) + s.w2o0.w, dot(s.w2o1.xyz, p) + s.w2o1.w, dot(s.w2o2.xyz, p) + s.w2o2.w);
}

vec3 shape_dir_to_object(GpuShape s, vec3 d) {
    return vec3(dot(s.w2o0.xyz, d), dot(s.w2o1.xyz, d), dot(s.w2o2.xyz, d));
}

// Object-space normal to world: transpose of the world-to-object linear part.
vec3 shape_normal_to_world(GpuShape s, vec3 n) {
    return normalize(n.x * s.w2o0.xyz + n.y * s.w2o1.xyz + n.z * s.w2o2.xyz);
}

bool polygon_inside(GpuShape s, vec2 p) {
    uint first = s.info.z;
    uint count = s.info.w;
    if (s.params.y == 1.0) {
        // Convex: p is on the same side of every edge.
        float sign_seen = 0.0;
        for (uint i = 0u; i < count; ++i) {
            vec4 a = polygon_verts[first + i];
            vec4 b = polygon_verts[first + floatBitsToUint(a.z)];
            float c = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
            if (c != 0.0) {
                if (sign_seen != 0.0 && sign(c) != sign_seen) return false;
                sign_seen = sign(c);
            }
        }
        return true;
    }
    // Even-odd crossing number over every edge of every ring.
    bool inside = false;
    for (uint i = 0u; i < count; ++i) {
        vec4 a = polygon_verts[first + i];
        vec4 b = polygon_verts[first + floatBitsToUint(a.z)];
        if ((a.y > p.y) != (b.y > p.y)) {
            float x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if (p.x < x) inside = !inside;
        }
    }
    return inside;
}

bool plane_y0_hit(vec3 o, vec3 d, float tmin, float tbest, out float t) {
    t = 0.0;
    if (abs(d.y) < 1e-30) return false;
    t = -o.y / d.y;
    return t > tmin && t < tbest;
}

// Closest hit with the shape in (tmin, tbest); t is the world-space parameter.
bool intersect_shape(GpuShape s, vec3 wo, vec3 wd, float tmin, float tbest, out float t) {
    vec3 o = shape_point_to_object(s, wo);
    vec3 d = shape_dir_to_object(s, wd);
    uint kind = s.info.x;
    t = 0.0;
    if (kind == SHAPE_ELLIPSOID) {
        return intersect_sphere(vec3(0.0), 1.0, o, d, tmin, tbest, t);
    }
    if (kind == SHAPE_BOX) {
        vec3 inv_d = safe_inverse(d);
        vec3 t0 = (vec3(-1.0) - o) * inv_d;
        vec3 t1 = (vec3(1.0) - o) * inv_d;
        vec3 tn = min(t0, t1);
        vec3 tf = max(t0, t1);
        float t_enter = max(max(tn.x, tn.y), tn.z);
        float t_exit = min(min(tf.x, tf.y), tf.z);
        if (t_enter > t_exit) return false;
        if (t_enter > tmin && t_enter < tbest) { t = t_enter; return true; }
        if (t_exit > tmin && t_exit < tbest) { t = t_exit; return true; }
        return false;
    }
    if (kind == SHAPE_DISK || kind == SHAPE_POLYGON) {
        if (!plane_y0_hit(o, d, tmin, tbest, t)) return false;
        vec3 p = o + t * d;
        if (kind == SHAPE_DISK) {
            float r2 = p.x * p.x + p.z * p.z;
            return r2 <= 1.0 && r2 >= s.params.x * s.params.x;
        }
        return polygon_inside(s, p.xz);
    }
    // Cylinder and cone: side quadric plus caps, nearest valid candidate.
    // The quadratic is solved from the ray's closest approach to the axis
    // (the origin moved there along d by t0): from a distant origin its c is
    // a difference of large squares, and the near root's rounding (a few
    // 1e-6 of the distance) put some hits outside the surface by more than
    // offset_ray moves a ray off it, so that a shadow ray towards a light
    // inside (diffuse transmission) hit the wall it left.
    float best = tbest;
    bool found = false;
    float a_xz = d.x * d.x + d.z * d.z;
    // (Not for a ray within about half a degree of the axis, whose closest
    // approach is far along it or nowhere: the old origin is as good.)
    float t0 = a_xz > 1e-4 * dot(d, d) ? -(o.x * d.x + o.z * d.z) / a_xz : 0.0;
    vec3 oc = o + t0 * d;
    float a, b, c;
    if (kind == SHAPE_CYLINDER) {
        a = a_xz;
        b = oc.x * d.x + oc.z * d.z;
        c = oc.x * oc.x + oc.z * oc.z - 1.0;
    } else {
        // x^2 + z^2 = k^2 (1 - y)^2, k = 1/2
        float k2 = 0.25;
        float w = 1.0 - oc.y;
        a = a_xz - k2 * d.y * d.y;
        b = oc.x * d.x + oc.z * d.z + k2 * w * d.y;
        c = oc.x * oc.x + oc.z * oc.z - k2 * w * w;
    }
    float r0, r1;
    if (quadratic_roots(a, b, c, r0, r1)) {
        for (int i = 0; i < 2; ++i) {
            float tc = t0 + (i == 0 ? r0 : r1);
            float y = o.y + tc * d.y;
            if (tc > tmin && tc < best && y >= -1.0 && y <= 1.0) { best = tc; found = true; }
        }
    }
    // Caps: y = -1 (both) and y = +1 (cylinder), radius 1.
    for (int i = 0; i < 2; ++i) {
        if (i == 1 && kind == SHAPE_CONE) break;
        float cy = i == 0 ? -1.0 : 1.0;
        if (abs(d.y) < 1e-30) continue;
        float tc = (cy - o.y) / d.y;
        vec3 p = o + tc * d;
        if (tc > tmin && tc < best && p.x * p.x + p.z * p.z <= 1.0) { best = tc; found = true; }
    }
    t = best;
    return found;
}

// Object-space geometric normal at object-space point p (not normalised).
vec3 shape_object_normal(GpuShape s, vec3 p) {
    uint kind = s.info.x;
    if (kind == SHAPE_ELLIPSOID) return p;
    if (kind == SHAPE_BOX) {
        vec3 a = abs(p);
        if (a.x >= a.y && a.x >= a.z) return vec3(sign(p.x), 0.0, 0.0);
        if (a.y >= a.z) return vec3(0.0, sign(p.y), 0.0);
        return vec3(0.0, 0.0, sign(p.z));
    }
    if (kind == SHAPE_DISK || kind == SHAPE_POLYGON) return vec3(0.0, 1.0, 0.0);
    // Caps are where |y| is (within rounding) 1 and the point is inside the rim.
    float r2 = p.x * p.x + p.z * p.z;
    if (kind == SHAPE_CYLINDER) {
        float side = abs(r2 - 1.0);
        float cap = 1.0 - abs(p.y);
        if (cap < side) return vec3(0.0, sign(p.y), 0.0);
        return vec3(p.x, 0.0, p.z);
    }
    float w = 1.0 - p.y;
    float side = abs(sqrt(r2) - 0.5 * w);
    float cap = abs(p.y + 1.0);
    if (cap < side) return vec3(0.0, -1.0, 0.0);
    return vec3(p.x, 0.25 * w, p.z);
}

#endif
