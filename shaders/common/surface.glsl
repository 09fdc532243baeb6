// From a hit to a shading point: position, geometric and shading normals facing
// the incoming ray, material; and the robust ray-origin offset.
#ifndef VKWAVE_SURFACE_GLSL
#define VKWAVE_SURFACE_GLSL
#include "traverse.glsl"

struct Surface {
    vec3 p;
    vec3 ng;        // geometric normal, on the side the ray came from
    vec3 ns;        // interpolated (smooth) normal, same side as ng
    uint material;
    bool front;     // the ray hit the side the geometry's normal points to
};

Surface surface_at(Hit h, vec3 o, vec3 d) {
    Surface s;
    uint kind = h.prim >> PRIM_KIND_SHIFT;
    uint index = h.prim & PRIM_INDEX_MASK;
    s.p = o + h.t * d;
    if (kind == PRIM_TRIANGLE) {
        GpuTriangle tri = triangles[index];
        GpuTriNormals tn = tri_normals[index];
        s.ng = normalize(cross(tri.e1.xyz, tri.e2.xyz));
        vec3 n = (1.0 - h.u - h.v) * tn.n0.xyz + h.u * tn.n1.xyz + h.v * tn.n2.xyz;
        float len2 = dot(n, n);
        s.ns = len2 > 1e-20 ? n * inversesqrt(len2) : s.ng;
        s.material = tri.material;
        // Barycentric position is more accurate than o + t d far from the origin.
        s.p = tri.v0 + h.u * tri.e1.xyz + h.v * tri.e2.xyz;
    } else if (kind == PRIM_SPHERE) {
        GpuSphere sp = spheres[index];
        s.ng = normalize(s.p - sp.center);
        s.ns = s.ng;
        s.material = sp.material;
        s.p = sp.center + s.ng * sp.radius;
    } else if (SCENE_HAS_SHAPES && kind == PRIM_SHAPE) {
        GpuShape sh = shapes[index];
        vec3 po = shape_point_to_object(sh, s.p);
        s.ng = shape_normal_to_world(sh, shape_object_normal(sh, po));
        s.ns = s.ng;
        s.material = sh.info.y;
    } else {
        GpuPlane pl = planes[index];
        s.ng = normalize(pl.normal_d.xyz);
        s.ns = s.ng;
        s.material = pl.info.x;
    }
    s.front = dot(s.ng, d) < 0.0;
    if (!s.front) {
        s.ng = -s.ng;
        s.ns = -s.ns;
    }
    if (dot(s.ns, s.ng) < 0.0) s.ns = s.ng;
    return s;
}

// Moves a ray origin off the surface by a few ULPs along n (Waechter & Binder,
// Ray Tracing Gems ch. 6): scale-independent, so no self-intersection acne.
vec3 offset_ray(vec3 p, vec3 n) {
    const float origin = 1.0 / 32.0;
    const float float_scale = 1.0 / 65536.0;
    const float int_scale = 256.0;
    ivec3 of_i = ivec3(int_scale * n);
    vec3 p_i = vec3(
        intBitsToFloat(floatBitsToInt(p.x) + (p.x < 0.0 ? -of_i.x : of_i.x)),
        intBitsToFloat(floatBitsToInt(p.y) + (p.y < 0.0 ? -of_i.y : of_i.y)),
        intBitsToFloat(floatBitsToInt(p.z) + (p.z < 0.0 ? -of_i.z : of_i.z)));
    return vec3(
        abs(p.x) < origin ? p.x + float_scale * n.x : p_i.x,
        abs(p.y) < origin ? p.y + float_scale * n.y : p_i.y,
        abs(p.z) < origin ? p.z + float_scale * n.z : p_i.z);
}

#endif
