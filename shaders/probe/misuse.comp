#version 460
// Reads and writes the stats buffer. The validation test clears that buffer and
// dispatches this with no barrier between: synchronization validation must
// report the read-after-write hazard, which proves the layers and the sink are live.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 1, local_size_y = 1, local_size_z = 1) in;

#include "bindings.glsl"

void main() {
    stats[0] = stats[0] + 1u;
}
