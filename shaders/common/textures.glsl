// Texture sampling: texture views (src/gpu_types.rs: GpuTextureView, 12
// uints each) naming an image with its sampler (wrap modes per axis, nearest
// or bilinear) and its KHR_texture_transform, followed in the same buffer by
// every image's RGBA8 texels; and per-triangle texture coordinates and
// tangents. sRGB views decode each texel
// to linear before filtering. No mipmaps: a path tracer's many samples per
// pixel average the texture's footprint instead.
#ifndef VKWAVE_TEXTURES_GLSL
#define VKWAVE_TEXTURES_GLSL
#include "bindings.glsl"
#include "rng.glsl"

#define WRAP_REPEAT 0u
#define WRAP_CLAMP 1u
#define WRAP_MIRROR 2u
#define VIEW_NEAREST 16u
#define VIEW_SRGB 32u
#define VIEW_UV1 64u

float srgb_to_linear(float c) {
    return c <= 0.04045 ? c * (1.0 / 12.92) : pow((c + 0.055) * (1.0 / 1.055), 2.4);
}

// i mod n in [0, n), by a float quotient (exact while |i| < 2^24; a
// quotient further off is clamped into range): lavapipe has no vector
// integer division, and an integer % becomes eight scalar divisions per
// use, which made the texel fetch a large part of every textured kernel.
int floor_mod(int i, int n) {
    int m = i - n * int(floor(float(i) / float(n)));
    m += m < 0 ? n : 0;
    m -= m >= n ? n : 0;
    return clamp(m, 0, n - 1);
}

int wrap_coord(int i, int n, uint mode) {
    if (mode == WRAP_CLAMP) return clamp(i, 0, n - 1);
    int period = mode == WRAP_MIRROR ? 2 * n : n;
    int m = floor_mod(i, period);
    return m < n ? m : period - 1 - m;
}

GpuTextureView texture_view(uint index) {
    uint b = 12u * index;
    GpuTextureView v;
    v.info = uvec4(TEXTURE_WORD(b), TEXTURE_WORD(b + 1u), TEXTURE_WORD(b + 2u), TEXTURE_WORD(b + 3u));
    v.row0 = uintBitsToFloat(uvec4(TEXTURE_WORD(b + 4u), TEXTURE_WORD(b + 5u), TEXTURE_WORD(b + 6u), 0u));
    v.row1 = uintBitsToFloat(uvec4(TEXTURE_WORD(b + 8u), TEXTURE_WORD(b + 9u), TEXTURE_WORD(b + 10u), 0u));
    return v;
}

vec4 view_texel(GpuTextureView view, int x, int y) {
    int w = int(view.info.y);
    int h = int(view.info.z);
    x = wrap_coord(x, w, view.info.w & 3u);
    y = wrap_coord(y, h, (view.info.w >> 2u) & 3u);
    vec4 c = unpackUnorm4x8(TEXTURE_WORD(view.info.x + uint(y * w + x)));
    if ((view.info.w & VIEW_SRGB) != 0u) {
        c.rgb = vec3(srgb_to_linear(c.r), srgb_to_linear(c.g), srgb_to_linear(c.b));
    }
    return c;
}

// The view's value at the point whose texture coordinates are `uvs`
// (TEXCOORD_0 in xy, TEXCOORD_1 in zw; the view's VIEW_UV1 flag picks),
// before the view's transform.
vec4 sample_view_of(GpuTextureView view, vec4 uvs) {
    vec2 uv = (view.info.w & VIEW_UV1) != 0u ? uvs.zw : uvs.xy;
    vec2 st = vec2(dot(view.row0.xyz, vec3(uv, 1.0)), dot(view.row1.xyz, vec3(uv, 1.0)));
    vec2 p = st * vec2(view.info.yz);
    // One texel fetch site (each is a whole inlined wrap and sRGB decode):
    // a nearest view reads texel k = 0 only, a bilinear one the four
    // corners in turn, mixed as mix(mix(a, b, f.x), mix(c, d, f.x), f.y).
    bool nearest = (view.info.w & VIEW_NEAREST) != 0u;
    if (!nearest) p -= 0.5;
    ivec2 p0 = ivec2(floor(p));
    vec2 f = p - vec2(p0);
    vec4 left = vec4(0.0), top = vec4(0.0), texel = vec4(0.0);
    [[dont_unroll]] for (uint k = 0u; k < (nearest ? 1u : 4u); ++k) {
        texel = view_texel(view, p0.x + int(k & 1u), p0.y + int(k >> 1u));
        if ((k & 1u) == 0u) {
            left = texel;
        } else {
            vec4 row = mix(left, texel, f.x);
            if (k == 1u) top = row;
            else texel = mix(top, row, f.y);
        }
    }
    return texel;
}

vec4 sample_view(uint index, vec4 uvs) { return sample_view_of(texture_view(index), uvs); }

// Both texture coordinate sets (TEXCOORD_0 in xy, TEXCOORD_1 in zw) at
// barycentrics (u, v) of a triangle's extra data.
vec4 extra_uvs(GpuTriExtra e, float u, float v) {
    float w = 1.0 - u - v;
    return vec4(w * e.uv01.xy + u * e.uv01.zw + v * e.uv2.xy,
                w * e.uv1_01.xy + u * e.uv1_01.zw + v * e.uv2.zw);
}

vec4 triangle_uv(uint index, float u, float v) { return extra_uvs(TRI_EXTRA(index), u, v); }

// Vertex colour (COLOR_0) at barycentrics (u, v) of a triangle's extra data.
vec4 triangle_color(GpuTriExtra e, float u, float v) {
    vec4 c0 = vec4(unpackUnorm2x16(e.c01.x), unpackUnorm2x16(e.c01.y));
    vec4 c1 = vec4(unpackUnorm2x16(e.c01.z), unpackUnorm2x16(e.c01.w));
    vec4 c2 = vec4(unpackUnorm2x16(e.c2.x), unpackUnorm2x16(e.c2.y));
    return (1.0 - u - v) * c0 + u * c1 + v * c2;
}

// glTF alphaMode MASK: true when the surface is cut out at this point.
// alphaMode BLEND: stochastic transparency, cut out with probability
// 1 - alpha, from a hash of the point and the sample pass (the same for
// every ray through that point in a pass, closest or any hit, so both
// architectures agree; a fresh draw every pass, so the average converges).
bool alpha_cut(uint material, uint tri, float u, float v) {
    GpuMaterial m = MATERIAL(material);
    float cutoff = m.volume.w;
    if (cutoff < 0.0) return false;
    float alpha = m.base_color.a;
    // (tri_extra exists exactly when SCENE_HAS_TEXTURES.)
    if (SCENE_HAS_TEXTURES) alpha *= triangle_color(TRI_EXTRA(tri), u, v).a;
    if (m.textures.x != NO_TEXTURE) alpha *= sample_view(m.textures.x, triangle_uv(tri, u, v)).a;
    if ((m.flags.w & MATERIAL_BLEND) != 0u) {
        uint h = pcg_hash(tri ^ pcg_hash(floatBitsToUint(u) ^ pcg_hash(floatBitsToUint(v) ^ pcg_hash(pc.sample_index))));
        return float(h >> 8u) * (1.0 / 16777216.0) >= alpha;
    }
    return alpha < cutoff;
}

#endif
