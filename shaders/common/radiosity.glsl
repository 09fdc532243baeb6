// Radiosity, shared by the solver (shaders/radiosity) and the display
// (integrator.glsl: shade_radiosity): the state buffer's layout, the
// subdivision's addressing (src/radiosity/mesh.rs), and the point-to-polygon
// form factor.
#ifndef VKWAVE_RADIOSITY_GLSL
#define VKWAVE_RADIOSITY_GLSL
#include "bindings.glsl"

// State rows of element e: radiosity B, unshot radiosity, received irradiance.
uint rad_row(uint e) { return RADIOSITY_CONTROL_ROWS + RADIOSITY_STATE_ROWS * e; }

// Control block (types.glsl: GpuRadiosityControl), row 0: shooter,
// iterations, rays, pad (uint bits); row 1: the shot; row 2: the unshot
// total; row 3: the shot total, stop level in w.
uint rad_shooter() { return floatBitsToUint(rad_state[0].x); }
uint rad_iterations() { return floatBitsToUint(rad_state[0].y); }
uint rad_rays() { return floatBitsToUint(rad_state[0].z); }

// Where barycentric (a, b) (weights of corners 1 and 2) falls in a triangle
// subdivided n x n: the element's local index, its corners as local grid
// vertex indices, and their weights (mesh.rs: locate, vertex_index).
uint rad_vertex_index(uint n, uint i, uint j) {
    return j * (n + 1u) - (j * (j > 0u ? j - 1u : 0u)) / 2u + i;
}

uint rad_locate(uint n, float a, float b, out uvec3 corners, out vec3 w) {
    float x = a * float(n);
    float y = b * float(n);
    uint j = min(uint(max(floor(y), 0.0)), n - 1u);
    uint i = min(uint(max(floor(x), 0.0)), n - 1u - j);
    float fx = x - float(i);
    float fy = y - float(j);
    uint row = 2u * n * j - j * j;
    if (fx + fy > 1.0 && i + j < n - 1u) {
        corners = uvec3(rad_vertex_index(n, i + 1u, j), rad_vertex_index(n, i + 1u, j + 1u),
                        rad_vertex_index(n, i, j + 1u));
        w = vec3(1.0 - fy, fx + fy - 1.0, 1.0 - fx);
        return row + 2u * i + 1u;
    }
    corners = uvec3(rad_vertex_index(n, i, j), rad_vertex_index(n, i + 1u, j),
                    rad_vertex_index(n, i, j + 1u));
    w = vec3(1.0 - fx - fy, fx, fy);
    return row + 2u * i;
}

// The form factor from a differential area at x (normal n) to the triangle
// (a, b, c), unoccluded: Lambert's contour integral,
//   F = 1/(2 pi) sum over edges of angle(R_k, R_k+1) n . unit(R_k x R_k+1),
// exact for a polygon wholly above x's tangent plane; the triangle is first
// clipped to that half-space (up to four vertices).
float form_factor_point_triangle(vec3 x, vec3 n, vec3 a, vec3 b, vec3 c) {
    vec3 tri[3] = vec3[3](a - x, b - x, c - x);
    vec3 poly[4];
    uint m = 0u;
    for (uint k = 0u; k < 3u; ++k) {
        vec3 p = tri[k];
        vec3 q = tri[(k + 1u) % 3u];
        float dp = dot(n, p);
        float dq = dot(n, q);
        if (dp >= 0.0) poly[m++] = p;
        if ((dp >= 0.0) != (dq >= 0.0)) poly[m++] = p + (q - p) * (dp / (dp - dq));
    }
    if (m < 3u) return 0.0;
    float sum = 0.0;
    for (uint k = 0u; k < m; ++k) {
        vec3 p = poly[k];
        vec3 q = poly[(k + 1u) % m];
        float lp = length(p);
        float lq = length(q);
        if (lp < 1e-20 || lq < 1e-20) continue;
        vec3 g = cross(p, q);
        float lg = length(g);
        if (lg < 1e-30) continue;
        sum += atan(lg, dot(p, q)) * dot(n, g) / lg;
    }
    return abs(sum) * (0.5 / 3.14159265358979);
}

#endif
