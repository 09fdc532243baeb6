#version 460
// Radiosity pass "radiosity select": the first half of a progressive-
// refinement iteration. One workgroup sums every shooting patch's unshot
// power (its elements' unshot radiosity x area) and picks the largest
// (luminance); the control block gets the pick, the shooter's unshot
// radiosity (power / area) and the scene's unshot total. Below the stop
// level (control w of row 3), or when nothing is left, no shooter is picked
// and the next shoot pass does nothing, so a submission of many iterations
// can end early on the device.
#extension GL_GOOGLE_include_directive : require

// 256 partial sums, each over the shooters s = v (mod 256), in a workgroup
// of 128 (Vulkan's guaranteed maxComputeWorkGroupSize.x): invocation i takes
// partials i and i + 128 and makes the tree's first step (stride 128) itself,
// so the sums and the pick are the same as 256 invocations made them.
#define PARTIALS 256u
#define WG 128u
layout(local_size_x = 128, local_size_y = 1, local_size_z = 1) in;

#include "radiosity.glsl"

shared float s_best[WG];
shared uint s_index[WG];
shared vec3 s_total[WG];

float lum(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }

// Partial v's power, and its brightest shooter (first on ties).
void partial(uint v, uint shooters, out float best, out uint index, out vec3 total) {
    best = -1.0;
    index = RADIOSITY_NO_SHOOTER;
    total = vec3(0.0);
    for (uint s = v; s < shooters; s += PARTIALS) {
        GpuRadiosityShooter sh = rad_shooters[s];
        vec3 p = vec3(0.0);
        for (uint k = 0u; k < sh.element_count; ++k) {
            uint e = sh.first_element + k;
            p += rad_state[rad_row(e) + 1u].rgb * rad_elements[e].area;
        }
        total += p;
        float l = lum(p);
        if (l > best) {
            best = l;
            index = s;
        }
    }
}

void main() {
    uint lane = gl_LocalInvocationID.x;
    uint shooters = pc.count;
    float best, best_hi;
    uint index, index_hi;
    vec3 total, total_hi;
    partial(lane, shooters, best, index, total);
    partial(lane + WG, shooters, best_hi, index_hi, total_hi);
    if (best_hi > best) {
        best = best_hi;
        index = index_hi;
    }
    total += total_hi;
    s_best[lane] = best;
    s_index[lane] = index;
    s_total[lane] = total;
    barrier();
    for (uint stride = WG / 2u; stride > 0u; stride >>= 1u) {
        if (lane < stride) {
            if (s_best[lane + stride] > s_best[lane]) {
                s_best[lane] = s_best[lane + stride];
                s_index[lane] = s_index[lane + stride];
            }
            s_total[lane] += s_total[lane + stride];
        }
        barrier();
    }
    if (lane != 0u) return;
    vec3 unshot = s_total[0];
    float stop = rad_state[3].w;
    uint pick = s_index[0];
    if (pick == RADIOSITY_NO_SHOOTER || s_best[0] <= 0.0 || lum(unshot) <= stop) {
        rad_state[0].x = uintBitsToFloat(RADIOSITY_NO_SHOOTER);
        rad_state[2] = vec4(unshot, lum(unshot));
        return;
    }
    GpuRadiosityShooter sh = rad_shooters[pick];
    vec3 p = vec3(0.0);
    for (uint k = 0u; k < sh.element_count; ++k) {
        uint e = sh.first_element + k;
        p += rad_state[rad_row(e) + 1u].rgb * rad_elements[e].area;
    }
    rad_state[0].x = uintBitsToFloat(pick);
    rad_state[0].y = uintBitsToFloat(rad_iterations() + 1u);
    rad_state[1] = vec4(p / sh.area, lum(p));
    rad_state[2] = vec4(unshot, lum(unshot));
    rad_state[3].rgb += p;
}
