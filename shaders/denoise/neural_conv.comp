#version 460
// Neural denoiser pass "neural conv": one chunk of a 3x3 convolution (zero
// padding 1): NN_BLOCK = 8 input channels of one source tensor (at the
// output's resolution, or at half of it, read upsampled) into NN_BLOCK = 8
// output channels of one pixel per invocation, added to what the block's
// earlier chunks wrote (or to the bias, for the first); ReLU after the last.
// A layer is one dispatch per (output block, input chunk) (neural.rs), so
// this kernel has no loop at all.
//
// Written for a SIMD CPU as much as for a GPU. Lavapipe runs 8
// invocations as one AVX2 vector; inside a loop or a branch every load
// carries the execution mask, and LLVM splits a masked gather into a
// branch per lane. Straight-line code has no mask: the weights' addresses
// (push constants plus constants) are uniform, one scalar load each,
// broadcast, and a tensor read is a plain gather. Taps outside the image
// read a clamped pixel times 0; channels past the source's last read the
// last one, whose weights here are 0.
#extension GL_GOOGLE_include_directive : require

layout(local_size_x = 16, local_size_y = 4, local_size_z = 1) in;

#include "neural.glsl"

// Tap T (0..8) of chunk channel J (0..7): value X times the 8 weights at
// (J * 9 + T) * 8.
#define NN_MAC(J, T, X) {                                                   \
        uint o = wo + (J * 9u + T) * 8u;                                    \
        float x_ = X;                                                       \
        acc0 += x_ * vec4(w.v[o], w.v[o + 1u], w.v[o + 2u], w.v[o + 3u]);   \
        acc1 += x_ * vec4(w.v[o + 4u], w.v[o + 5u], w.v[o + 6u], w.v[o + 7u]); }

// The 9 taps of chunk channel J.
#define NN_CHANNEL(J) {                                                     \
        uint base = min(np.src_first + J, np.src_channels - 1u) * ns;       \
        NN_MAC(J, 0u, src.v[base + r0 + c0] * k0)                          \
        NN_MAC(J, 1u, src.v[base + r0 + c1] * k1)                          \
        NN_MAC(J, 2u, src.v[base + r0 + c2] * k2)                          \
        NN_MAC(J, 3u, src.v[base + r1 + c0] * k3)                          \
        NN_MAC(J, 4u, src.v[base + r1 + c1])                               \
        NN_MAC(J, 5u, src.v[base + r1 + c2] * k5)                          \
        NN_MAC(J, 6u, src.v[base + r2 + c0] * k6)                          \
        NN_MAC(J, 7u, src.v[base + r2 + c1] * k7)                          \
        NN_MAC(J, 8u, src.v[base + r2 + c2] * k8) }

void main() {
    int w_ = int(np.size & 0xffffu), h_ = int(np.size >> 16);
    int sw = int(np.src_size & 0xffffu), sh = int(np.src_size >> 16);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    bool inside = p.x < w_ && p.y < h_;
    p = min(p, ivec2(w_ - 1, h_ - 1));
    uint flags = np.out_flags >> 16;
    int s = (flags & NN_UPSAMPLE) != 0u ? 1 : 0;
    uint n = uint(w_ * h_);
    uint ns = uint(sw * sh);
    uint i = uint(p.y * w_ + p.x);
    NnFloatsIn w = NnFloatsIn(np.addr_weights);
    NnFloatsIn src = NnFloatsIn(np.addr_src);
    uint wo = np.weight_offset;
    // The taps' rows and columns in the source, clamped, and whether each
    // is inside the output image.
    int xm = max(p.x - 1, 0), xp = min(p.x + 1, w_ - 1);
    int ym = max(p.y - 1, 0), yp = min(p.y + 1, h_ - 1);
    uint r0 = uint((ym >> s) * sw), r1 = uint((p.y >> s) * sw), r2 = uint((yp >> s) * sw);
    uint c0 = uint(xm >> s), c1 = uint(p.x >> s), c2 = uint(xp >> s);
    float kxm = p.x > 0 ? 1.0 : 0.0, kxp = p.x + 1 < w_ ? 1.0 : 0.0;
    float kym = p.y > 0 ? 1.0 : 0.0, kyp = p.y + 1 < h_ ? 1.0 : 0.0;
    float k0 = kym * kxm, k1 = kym, k2 = kym * kxp;
    float k3 = kxm, k5 = kxp;
    float k6 = kyp * kxm, k7 = kyp, k8 = kyp * kxp;
    // The start: the bias (8 floats before the first chunk's weights), or
    // the earlier chunks' sum.
    uint cout = np.out_flags & 0xffffu;
    uint co = np.out_first;
    NnFloatsIn prev = NnFloatsIn(np.addr_out);
    uint last = cout - 1u;
    vec4 sum0 = vec4(prev.v[min(co, last) * n + i], prev.v[min(co + 1u, last) * n + i],
                     prev.v[min(co + 2u, last) * n + i], prev.v[min(co + 3u, last) * n + i]);
    vec4 sum1 = vec4(prev.v[min(co + 4u, last) * n + i], prev.v[min(co + 5u, last) * n + i],
                     prev.v[min(co + 6u, last) * n + i], prev.v[min(co + 7u, last) * n + i]);
    vec4 b0 = vec4(w.v[wo - 8u], w.v[wo - 7u], w.v[wo - 6u], w.v[wo - 5u]);
    vec4 b1 = vec4(w.v[wo - 4u], w.v[wo - 3u], w.v[wo - 2u], w.v[wo - 1u]);
    bool first = (flags & NN_FIRST) != 0u;
    vec4 acc0 = first ? b0 : sum0;
    vec4 acc1 = first ? b1 : sum1;
    NN_CHANNEL(0u)
    NN_CHANNEL(1u)
    NN_CHANNEL(2u)
    NN_CHANNEL(3u)
    NN_CHANNEL(4u)
    NN_CHANNEL(5u)
    NN_CHANNEL(6u)
    NN_CHANNEL(7u)
    bool relu = (flags & NN_RELU) != 0u;
    acc0 = relu ? max(acc0, vec4(0.0)) : acc0;
    acc1 = relu ? max(acc1, vec4(0.0)) : acc1;
    if (!inside) return;
    NnFloatsOut out_ = NnFloatsOut(np.addr_out);
    if (co < cout) out_.v[co * n + i] = acc0.x;
    if (co + 1u < cout) out_.v[(co + 1u) * n + i] = acc0.y;
    if (co + 2u < cout) out_.v[(co + 2u) * n + i] = acc0.z;
    if (co + 3u < cout) out_.v[(co + 3u) * n + i] = acc0.w;
    if (co + 4u < cout) out_.v[(co + 4u) * n + i] = acc1.x;
    if (co + 5u < cout) out_.v[(co + 5u) * n + i] = acc1.y;
    if (co + 6u < cout) out_.v[(co + 6u) * n + i] = acc1.z;
    if (co + 7u < cout) out_.v[(co + 7u) * n + i] = acc1.w;
}
