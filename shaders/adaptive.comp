#version 460
// Adaptive sampling pass "adaptive" (--adaptive), recorded before every sample
// pass of a batch: decides which batch pixels take this pass's sample and
// lists them, so both architectures trace camera rays for those pixels only
// (film.glsl: sampled_pixels, sampled_pixel).
//   pc.count == 0 (the batch's first pass): every pixel is live;
//   pc.count == 1: the live set stays as it is;
//   pc.count == 2 (a convergence check): a live pixel stays live while it or
//                 one of its 8 neighbours (within the batch) has not
//                 converged. Converged pixels never come back.
// A pixel has converged when the standard error of its mean luminance,
// relative to that mean, is under the threshold (frame.lens.w). The error
// comes from the samples' first and second moments (film.glsl: film_add);
// the mean is floored at ADAPTIVE_MIN_LUMINANCE, so near-black pixels are
// judged by their absolute error.
// The live pixels' indices go to adaptive[n ..], their count to
// stats[STAT_LIVE_PIXELS] (the host reads it to end a batch early).
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "counters.glsl"

#define ADAPTIVE_MIN_LUMINANCE 1e-3

// Relative standard error of pixel p's mean luminance (huge below 2 samples).
float relative_error(uint p) {
    float n = accum[p].w;
    if (n < 2.0) return 1e30;
    vec2 m = aov[AOV_ROWS * p + 2u].xy / n;
    float spread = m.y - m.x * m.x;
    // Within float rounding of the second moment there is no spread.
    if (spread <= 1e-6 * m.y) return 0.0;
    float std_error = sqrt(spread / (n - 1.0));
    return std_error / max(m.x, ADAPTIVE_MIN_LUMINANCE);
}

bool converged(uint p) {
    return relative_error(p) < frame.lens.w;
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    uint width = frame.film.x;
    uint n = pc.rows * width;
    bool live = false;
    if (i < n) {
        if (pc.count == 0u) {
            live = true;
        } else {
            live = adaptive[i] != 0u;
            if (live && pc.count == 2u) {
                int x = int(i % width), y = int(i / width);
                bool needed = false;
                for (int dy = -1; dy <= 1; ++dy) {
                    for (int dx = -1; dx <= 1; ++dx) {
                        int qx = x + dx, qy = y + dy;
                        if (qx < 0 || qy < 0 || qx >= int(width) || qy >= int(pc.rows)) continue;
                        needed = needed || !converged(uint(qy) * width + uint(qx));
                    }
                }
                live = needed;
            }
        }
        adaptive[i] = live ? 1u : 0u;
    }
    // One atomic per subgroup; within a subgroup the list keeps pixel order.
    uint at = stats_take(STAT_LIVE_PIXELS, live);
    if (live) adaptive[n + at] = i;
}
