// Accumulation into the float film of the current pixel batch.
#ifndef VKWAVE_FILM_GLSL
#define VKWAVE_FILM_GLSL
#include "counters.glsl"

// Adds one sample; a NaN or infinite sample is dropped and counted.
void film_add(uint batch_pixel, vec3 radiance) {
    if (any(isnan(radiance)) || any(isinf(radiance))) {
        atomicAdd(stats[STAT_NAN_SAMPLES], 1u);
        return;
    }
    accum[batch_pixel] += vec4(radiance, 1.0);
}

#endif
