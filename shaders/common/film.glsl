// Accumulation into the float film of the current pixel batch.
#ifndef VKWAVE_FILM_GLSL
#define VKWAVE_FILM_GLSL
#include "counters.glsl"

// Adaptive sampling: whether batch pixel p takes this pass's sample (every
// pixel without --adaptive; adaptive.comp keeps the live flags).
bool pixel_takes_sample(uint batch_pixel) {
    return (frame.counts.w & FRAME_ADAPTIVE) == 0u || adaptive[batch_pixel] != 0u;
}

// The batch pixels that take this pass's sample: all of them, or with
// --adaptive adaptive.comp's list of the live ones (its k-th is
// sampled_pixel(k)), so converged pixels cost no invocation.
uint sampled_pixels() {
    bool listed = (frame.counts.w & FRAME_ADAPTIVE) != 0u;
    return listed ? stats[STAT_LIVE_PIXELS] : pc.rows * frame.film.x;
}

uint sampled_pixel(uint k) {
    bool listed = (frame.counts.w & FRAME_ADAPTIVE) != 0u;
    return listed ? adaptive[pc.rows * frame.film.x + k] : k;
}

// Adds one sample; a NaN or infinite sample is dropped and counted. With
// AOVs on, the sample's luminance and its square are summed too (the first
// and second moments behind a per-pixel variance). A dropped sample counts
// in neither, so the moments' sample count is accum's w.
void film_add(uint batch_pixel, vec3 radiance) {
    if (any(isnan(radiance)) || any(isinf(radiance))) {
        atomicAdd(stats[STAT_NAN_SAMPLES], 1u);
        return;
    }
    // --clamp: a sample brighter than the limit (largest channel) is scaled
    // down to it, hue kept. Biased (energy is lost), off by default.
    float limit = frame.background.w;
    float peak = max(radiance.r, max(radiance.g, radiance.b));
    if (limit > 0.0 && peak > limit) radiance *= limit / peak;
    accum[batch_pixel] += vec4(radiance, 1.0);
    if (RECORD_AOV && (frame.counts.w & FRAME_AOV) != 0u) {
        float l = dot(radiance, vec3(0.2126, 0.7152, 0.0722));
        aov[AOV_ROWS * batch_pixel + 2u].xy += vec2(l, l * l);
    }
}

#endif
