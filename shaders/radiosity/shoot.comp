#version 460
// Radiosity pass "radiosity shoot": the second half of an iteration. Each
// invocation is one receiving element. The shooter's unshot radiosity dB
// (control row 1) reaches element i at its centroid x as
//   dB_i = rho_i dB F(x -> shooter) V,
// F the exact point-to-triangle form factor (radiosity.glsl), V the
// fraction of m x m stratified, jittered points on the shooter (those above
// x's tangent plane) that x sees (any-hit traversal, the same as shadow rays). dB_i is added to the
// element's radiosity and unshot radiosity, dB F V to what it received; the
// shooter's own elements give their unshot away (set to 0).
// pc.count: elements; pc.depth == 1: instead of a patch, the punctual lights
// shoot (once, before the first iteration): irradiance I cos / r^2 (or the
// directional light's), seen through one shadow ray each.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "lights.glsl"
#include "radiosity.glsl"

// The point of triangle (a, e1, e2) in stratum k of an m x m subdivision,
// jittered by u.
vec3 stratum_point(vec3 a, vec3 e1, vec3 e2, uint m, uint k, vec2 u) {
    // Row j of the strata holds 2 (m - j) - 1 triangles (as mesh.rs orders
    // elements): lower ones at even places, upper ones at odd places.
    uint j = 0u;
    uint row = 2u * m - 1u;
    while (k >= row && j + 1u < m) {
        k -= row;
        j += 1u;
        row -= 2u;
    }
    uint i = k / 2u;
    bool upper = (k & 1u) == 1u;
    float su = sqrt(u.x);
    float b1 = 1.0 - su;
    float b2 = su * (1.0 - u.y);
    float b3 = su * u.y;
    vec2 c0 = upper ? vec2(i + 1u, j) : vec2(i, j);
    vec2 c1 = upper ? vec2(i + 1u, j + 1u) : vec2(i + 1u, j);
    vec2 c2 = vec2(i, j + 1u);
    vec2 g = (b1 * c0 + b2 * c1 + b3 * c2) / float(m);
    return a + g.x * e1 + g.y * e2;
}

void main() {
    uint e = gl_GlobalInvocationID.x;
    if (e >= pc.count) return;
    GpuRadiosityElement el = rad_elements[e];
    vec3 n = normalize(cross(el.e1, el.e2));
    vec3 x = el.v0 + (el.e1 + el.e2) * (1.0 / 3.0);
    vec3 o = offset_ray(x, n);
    uint row = rad_row(e);
    vec3 h = vec3(0.0);
    if (pc.depth == 1u) {
        for (uint i = 0u; i < frame.counts.x; ++i) {
            vec3 wi, li;
            float tmax;
            if (!punctual_light(i, x, wi, tmax, li)) continue;
            float c = dot(n, wi);
            if (c <= 0.0) continue;
            if (trace(o, wi, 0.0, tmax, true).prim == NO_HIT) h += li * c;
        }
    } else {
        uint s = rad_shooter();
        if (s == RADIOSITY_NO_SHOOTER) return;
        if (el.shooter == s) {
            rad_state[row + 1u] = vec4(0.0);
            return;
        }
        GpuRadiosityShooter sh = rad_shooters[s];
        vec3 ns = normalize(cross(sh.e1, sh.e2));
        // The receiver must be in front of the shooter.
        if (dot(ns, x - sh.v0) <= 0.0) return;
        float f = form_factor_point_triangle(x, n, sh.v0, sh.v0 + sh.e1, sh.v0 + sh.e2);
        if (f <= 0.0) return;
        uint m = uint(round(sqrt(float(rad_rays()))));
        uint rng = pcg_hash(e ^ pcg_hash(rad_iterations() ^ pcg_hash(frame.film.w + 0x2545f491u)));
        uint seen = 0u;
        uint above = 0u;
        for (uint k = 0u; k < m * m; ++k) {
            vec2 u = vec2(rng_next(rng), rng_next(rng));
            vec3 target = offset_ray(stratum_point(sh.v0, sh.e1, sh.e2, m, k, u), ns);
            vec3 d = target - o;
            // Only points above the receiver's plane count: the form factor
            // is of the triangle clipped to that half-space.
            if (dot(d, n) <= 0.0) continue;
            above += 1u;
            if (trace(o, d, 0.0, 1.0, true).prim == NO_HIT) seen += 1u;
        }
        h = rad_state[1].rgb * (f * float(seen) / float(max(above, 1u)));
    }
    if (max(h.r, max(h.g, h.b)) <= 0.0) return;
    vec3 db = el.rho.rgb * h;
    rad_state[row] += vec4(db, 0.0);
    rad_state[row + 1u] += vec4(db, 0.0);
    rad_state[row + 2u] += vec4(h, 0.0);
}
