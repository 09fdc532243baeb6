#version 460
// Wavefront pass "shadow": any-hit over the shadow queue; unoccluded items add
// their contribution to their pixel.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

#include "queue.glsl"
#include "traverse.glsl"
#include "counters.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    uint shadow_rays = 0u;
    if (i < counters[CTR_ACTIVE_SHADOW]) {
        ShadowRayWorkItem s = shadow_load(i);
        shadow_rays = 1u;
        if (trace(s.origin, s.dir, 0.0, s.tmax, true).prim == NO_HIT) {
            radiance_add(s.pixel, s.contribution, shadow_exclusive());
        }
    }
    count_add(STAT_SHADOW_RAYS, shadow_rays);
}
