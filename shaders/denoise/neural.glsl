// The neural denoiser's buffers and helpers (src/render/neural.rs): a small
// U-Net run as one dispatch per layer. Tensors are planar float arrays,
// channel-major (channel c of pixel i at c * width * height + i), row-major
// pixels, top row first. Its own descriptor layout (Rust:
// bindings::NeuralBinding, the same numbers).
#ifndef VKWAVE_NEURAL_GLSL
#define VKWAVE_NEURAL_GLSL
#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require

// The render and its AOVs, as the a-trous filter reads them (denoise.rs:
// aov_rows): colour and sample count; albedo and depth; normal and
// coverage; luminance moments and the emitter fraction.
layout(set = 0, binding = 0, std430) readonly buffer NnColorIn { vec4 nn_color_in[]; };
layout(set = 0, binding = 1, std430) readonly buffer NnAlbedoIn { vec4 nn_albedo_in[]; };
layout(set = 0, binding = 2, std430) readonly buffer NnNormalIn { vec4 nn_normal_in[]; };
layout(set = 0, binding = 3, std430) readonly buffer NnMomentsIn { vec4 nn_moments_in[]; };
// The denoised colour and sample count.
layout(set = 0, binding = 4, std430) writeonly buffer NnColorOut { vec4 nn_color_out[]; };

// Rust: GpuNeuralPush (64 bytes; tests/layout.rs checks the offsets). The tensors are read and written through
// their device addresses: on lavapipe a load through a buffer reference at a
// per-lane index is one gather, where a storage buffer's is a bounds-checked
// branch per lane.
layout(push_constant) uniform GpuNeuralPush {
    uint size;          // the output's width | height << 16
    uint src_size;      // the source tensor's width | height << 16
    uint src_channels;  // conv: the source's channels; pool: channels
    uint src_first;     // conv: the first source channel of this chunk
    uint out_first;     // conv: the first output channel of this block
    uint out_flags;     // conv: output channels | NN_* flags << 16
    uint weight_offset; // conv: this chunk's first weight, in floats
    uint pad;
    uvec2 addr_src;     // the tensor read (conv, pool, output: the network's)
    uvec2 addr_aux;     // output: the features (the residual's log colour)
    uvec2 addr_out;     // the tensor written (input, conv, pool)
    uvec2 addr_weights; // conv: every layer's weights (neural.rs: device_weights)
} np;

// Conv flags: the source is at half the output's resolution (read
// upsampled, nearest); this is the block's first chunk (start from the
// bias, else from what the earlier chunks wrote); the last (apply ReLU).
#define NN_UPSAMPLE 1u
#define NN_FIRST 2u
#define NN_RELU 4u

layout(buffer_reference, std430, buffer_reference_align = 4) readonly buffer NnFloatsIn { float v[]; };
layout(buffer_reference, std430, buffer_reference_align = 4) writeonly buffer NnFloatsOut { float v[]; };

// Output channels per invocation.
#define NN_BLOCK 8
// The smallest albedo the colour is divided by (neural.rs: MIN_ALBEDO).
#define NN_MIN_ALBEDO 0.02

float nn_luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }

vec3 nn_demod(uint i) { return max(nn_albedo_in[i].rgb, vec3(NN_MIN_ALBEDO)); }

// Whether pixel i goes through the network: some sample had a guide
// vertex and none saw an emitter (the a-trous filter's rule). Others keep
// their radiance.
bool nn_filtered(uint i) {
    return nn_color_in[i].w > 0.0 && nn_normal_in[i].w > 0.0 && nn_moments_in[i].z <= 0.0;
}

#endif
