// The path dimensions' sampler: Owen-scrambled Sobol points, shuffled and
// padded per draw (Burley 2020, "Practical Hash-based Owen Scrambling").
// Sample pass pc.sample_index of a pixel takes point number sample_index of
// that pixel's sequence, so its samples are a prefix of one low-discrepancy
// sequence (stratified in each 1D and 2D projection) where independent
// random numbers are only uncorrelated; the noise then falls faster than
// 1 / sqrt(spp) wherever the integrand is smooth (direct light, glossy
// lobes, the first bounces).
//
// A sampler state is a seed per ray of the pixel's ray tree (the same in
// every sample pass, so that the passes walk one sequence); each draw takes
// a fresh seed from it for its index shuffle and its scrambles, so draws
// are independent of one another (padding) and each is a 1D, 2D or 3D
// Sobol point in itself.
#ifndef VKWAVE_SAMPLER_GLSL
#define VKWAVE_SAMPLER_GLSL
#include "bindings.glsl"
#include "rng.glsl"

// Sobol generator matrices of dimensions 1 and 2 (Joe and Kuo's direction
// numbers: s = 1, a = 0, m = 1 and s = 2, a = 1, m = 1, 3), column k for
// bit k of the index; dimension 0 is the bit-reversed index.
const uint SOBOL_DIM1[32] = uint[32](
    0x80000000u, 0xc0000000u, 0xa0000000u, 0xf0000000u, 0x88000000u, 0xcc000000u, 0xaa000000u, 0xff000000u,
    0x80800000u, 0xc0c00000u, 0xa0a00000u, 0xf0f00000u, 0x88880000u, 0xcccc0000u, 0xaaaa0000u, 0xffff0000u,
    0x80008000u, 0xc000c000u, 0xa000a000u, 0xf000f000u, 0x88008800u, 0xcc00cc00u, 0xaa00aa00u, 0xff00ff00u,
    0x80808080u, 0xc0c0c0c0u, 0xa0a0a0a0u, 0xf0f0f0f0u, 0x88888888u, 0xccccccccu, 0xaaaaaaaau, 0xffffffffu);
const uint SOBOL_DIM2[32] = uint[32](
    0x80000000u, 0xc0000000u, 0x60000000u, 0x90000000u, 0xe8000000u, 0x5c000000u, 0x8e000000u, 0xc5000000u,
    0x68800000u, 0x9cc00000u, 0xee600000u, 0x55900000u, 0x80680000u, 0xc09c0000u, 0x60ee0000u, 0x90550000u,
    0xe8808000u, 0x5cc0c000u, 0x8e606000u, 0xc5909000u, 0x6868e800u, 0x9c9c5c00u, 0xeeee8e00u, 0x5555c500u,
    0x8000e880u, 0xc0005cc0u, 0x60008e60u, 0x9000c590u, 0xe8006868u, 0x5c009c9cu, 0x8e00eeeeu, 0xc5005555u);

// Burley's hash-based Owen scramble of x's bits, most significant first
// (each bit flipped by a hash of the bits above it): applied to a Sobol
// coordinate it is a nested uniform scramble; to a bit-reversed index, a
// shuffle of the sequence that keeps its power-of-two prefixes nets.
uint owen_scramble_reversed(uint x, uint seed) {
    x ^= x * 0x3d20adeau;
    x += seed;
    x *= (seed >> 16u) | 1u;
    x ^= x * 0x05526c56u;
    x ^= x * 0x53a22864u;
    return x;
}

uint owen_scramble(uint x, uint seed) {
    return bitfieldReverse(owen_scramble_reversed(bitfieldReverse(x), seed));
}

// Dimensions 1 and 2 of Sobol point `index` (dimension 0 is
// bitfieldReverse(index)): the columns of the set bits, xor-ed. Written
// without a data-dependent trip count (the shuffled index has bits
// everywhere), so the 32 steps unroll into selects on constants.
uvec2 sobol_dims12(uint index) {
    uvec2 x = uvec2(0u);
    for (uint k = 0u; k < 32u; ++k) {
        uvec2 column = uvec2(SOBOL_DIM1[k], SOBOL_DIM2[k]);
        x ^= ((index >> k) & 1u) != 0u ? column : uvec2(0u);
    }
    return x;
}

// The seed that draw uses, and the state for the next draw.
uint sampler_draw_seed(inout uint state) {
    uint seed = pcg_hash(state);
    state = pcg_hash(state ^ 0x68bc21ebu);
    return seed;
}

// The shuffled index of this pass's point for a draw with `seed`.
uint sampler_index(uint seed) {
    return owen_scramble(pc.sample_index, seed);
}

// A 32-bit fixed-point fraction as a float in [0, 1) (its top 24 bits).
float sampler_float(uint x) { return float(x >> 8u) * (1.0 / 16777216.0); }

float sample_1d(inout uint state) {
    uint seed = sampler_draw_seed(state);
    uint index = sampler_index(seed);
    return sampler_float(owen_scramble(bitfieldReverse(index), pcg_hash(seed ^ 0x1u)));
}

vec2 sample_2d(inout uint state) {
    uint seed = sampler_draw_seed(state);
    uint index = sampler_index(seed);
    uint x = bitfieldReverse(index);
    uint y = sobol_dims12(index).x;
    return vec2(sampler_float(owen_scramble(x, pcg_hash(seed ^ 0x1u))),
                sampler_float(owen_scramble(y, pcg_hash(seed ^ 0x2u))));
}

// A discrete choice in x and a 2D point in yz (light and point, lobe and
// direction): the point takes Sobol's best-stratified pair (dimensions 0
// and 1), the choice dimension 2.
vec3 sample_pick_2d(inout uint state) {
    uint seed = sampler_draw_seed(state);
    uint index = sampler_index(seed);
    uvec2 s12 = sobol_dims12(index);
    return vec3(sampler_float(owen_scramble(s12.y, pcg_hash(seed ^ 0x3u))),
                sampler_float(owen_scramble(bitfieldReverse(index), pcg_hash(seed ^ 0x1u))),
                sampler_float(owen_scramble(s12.x, pcg_hash(seed ^ 0x2u))));
}

#endif
