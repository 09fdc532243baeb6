// Ray-primitive intersection. src/accel/intersect.rs holds the CPU twins; tests
// compare the two on the same rays.
#ifndef VKWAVE_INTERSECT_GLSL
#define VKWAVE_INTERSECT_GLSL

#ifndef SPHERE_GEOMETRIC
#define SPHERE_GEOMETRIC 0
#endif

// Reciprocal direction without infinities: a zero component becomes a huge
// finite value, so (bound - origin) * inv never forms 0 * inf = NaN.
vec3 safe_inverse(vec3 d) {
    const float tiny = 1e-30;
    return vec3(
        1.0 / (abs(d.x) > tiny ? d.x : (d.x < 0.0 ? -tiny : tiny)),
        1.0 / (abs(d.y) > tiny ? d.y : (d.y < 0.0 ? -tiny : tiny)),
        1.0 / (abs(d.z) > tiny ? d.z : (d.z < 0.0 ? -tiny : tiny)));
}

// Slab test. Returns the entry distance in t_enter; hit iff t_enter <= t_exit.
bool intersect_aabb(vec3 bmin, vec3 bmax, vec3 o, vec3 inv_d, float tmin, float tmax, out float t_enter) {
    vec3 t0 = (bmin - o) * inv_d;
    vec3 t1 = (bmax - o) * inv_d;
    vec3 tn = min(t0, t1);
    vec3 tf = max(t0, t1);
    t_enter = max(max(tn.x, tn.y), max(tn.z, tmin));
    float t_exit = min(min(tf.x, tf.y), min(tf.z, tmax));
    return t_enter <= t_exit;
}

// Moller-Trumbore. On a hit inside (tmin, t_best) writes t and barycentrics (u, v).
bool intersect_triangle(vec3 v0, vec3 e1, vec3 e2, vec3 o, vec3 d, float tmin, float t_best,
                        out float t, out float u, out float v) {
    t = 0.0; u = 0.0; v = 0.0;
    vec3 p = cross(d, e2);
    float det = dot(e1, p);
    if (abs(det) < 1e-30) return false;
    float inv_det = 1.0 / det;
    vec3 s = o - v0;
    u = dot(s, p) * inv_det;
    if (u < 0.0 || u > 1.0) return false;
    vec3 q = cross(s, e1);
    v = dot(d, q) * inv_det;
    if (v < 0.0 || u + v > 1.0) return false;
    t = dot(e2, q) * inv_det;
    return t > tmin && t < t_best;
}

// Both real roots (t0 <= t1) of a t^2 + 2 b t + c = 0, in the
// cancellation-free form (q = -(b + sign(b) sqrt(disc)); roots q / a, c / q).
bool quadratic_roots(float a, float b, float c, out float t0, out float t1) {
    t0 = 0.0; t1 = 0.0;
    if (abs(a) < 1e-30) {
        if (abs(b) < 1e-30) return false;
        t0 = t1 = -c / (2.0 * b);
        return true;
    }
    float disc = b * b - a * c;
    if (disc < 0.0) return false;
    float q = -(b + (b >= 0.0 ? 1.0 : -1.0) * sqrt(disc));
    float ra = q / a;
    float rb = (q != 0.0) ? c / q : ra;
    t0 = min(ra, rb);
    t1 = max(ra, rb);
    return true;
}

// Ray-sphere: nearest root in (tmin, t_best). d need not be unit length.
// SPHERE_GEOMETRIC=0: algebraic (quadratic, with the cancellation-free root form);
// SPHERE_GEOMETRIC=1: geometric (closest approach along the ray, then the chord).
bool intersect_sphere(vec3 c, float r, vec3 o, vec3 d, float tmin, float t_best, out float t) {
    t = 0.0;
    float t0, t1;
#if SPHERE_GEOMETRIC
    float dl = length(d);
    vec3 dn = d / dl;
    vec3 l = c - o;
    float tca = dot(l, dn);
    vec3 closest = l - tca * dn;      // perpendicular from the centre to the ray line
    float d2 = dot(closest, closest);
    float r2 = r * r;
    if (d2 > r2) return false;
    float thc = sqrt(r2 - d2);
    t0 = (tca - thc) / dl;
    t1 = (tca + thc) / dl;
#else
    vec3 oc = o - c;
    if (!quadratic_roots(dot(d, d), dot(oc, d), dot(oc, oc) - r * r, t0, t1)) return false;
#endif
    if (t0 > tmin && t0 < t_best) { t = t0; return true; }
    if (t1 > tmin && t1 < t_best) { t = t1; return true; }
    return false;
}

#endif
