// From a hit to a shading point: position, geometric and shading normals facing
// the incoming ray, material; and the robust ray-origin offset.
#ifndef VKWAVE_SURFACE_GLSL
#define VKWAVE_SURFACE_GLSL
#include "traverse.glsl"

struct Surface {
    vec3 p;
    vec3 ng;        // geometric normal, on the side the ray came from
    vec3 ns;        // shading normal (interpolated, normal-mapped), same side as ng
    uint material;
    bool front;     // the ray hit the side the geometry's normal points to
    vec4 uv;        // texture coordinates, TEXCOORD_0 (xy) and _1 (zw)
    vec4 tangent;   // interpolated tangent, w = bitangent sign (0: none)
    vec4 color;     // interpolated vertex colour (COLOR_0), white without
    vec3 n_interp;  // interpolated normal before facing the ray
};

Surface surface_at(Hit h, vec3 o, vec3 d) {
    Surface s;
    uint kind = h.prim >> PRIM_KIND_SHIFT;
    uint index = h.prim & PRIM_INDEX_MASK;
    s.p = o + h.t * d;
    s.uv = vec4(0.0);
    s.tangent = vec4(0.0);
    s.color = vec4(1.0);
    if (kind == PRIM_TRIANGLE) {
        GpuTriangle tri = triangles[index];
        GpuTriNormals tn = tri_normals[index];
        s.ng = normalize(cross(tri.e1.xyz, tri.e2.xyz));
        vec3 n = (1.0 - h.u - h.v) * tn.n0.xyz + h.u * tn.n1.xyz + h.v * tn.n2.xyz;
        float len2 = dot(n, n);
        s.ns = len2 > 1e-20 ? n * inversesqrt(len2) : s.ng;
        s.material = tri.material;
        if (SCENE_HAS_TEXTURES) {
            GpuTriExtra e = tri_extra[index];
            float w0 = 1.0 - h.u - h.v;
            s.uv = extra_uvs(e, h.u, h.v);
            s.tangent = vec4(w0 * e.t0.xyz + h.u * e.t1.xyz + h.v * e.t2.xyz, e.t0.w);
            s.color = triangle_color(e, h.u, h.v);
        }
        // Barycentric position is more accurate than o + t d far from the origin.
        s.p = tri.v0 + h.u * tri.e1.xyz + h.v * tri.e2.xyz;
    } else if (kind == PRIM_SPHERE) {
        GpuSphere sp = spheres[index];
        s.ng = normalize(s.p - sp.center);
        s.ns = s.ng;
        s.material = sp.material;
        s.p = sp.center + s.ng * sp.radius;
    } else if (SCENE_HAS_SHAPES && kind == PRIM_SHAPE) {
        GpuShape sh = shapes[index];
        vec3 po = shape_point_to_object(sh, s.p);
        s.ng = shape_normal_to_world(sh, shape_object_normal(sh, po));
        s.ns = s.ng;
        s.material = sh.info.y;
    } else {
        GpuPlane pl = planes[index];
        s.ng = normalize(pl.normal_d.xyz);
        s.ns = s.ng;
        s.material = pl.info.x;
    }
    s.n_interp = s.ns;
    s.front = dot(s.ng, d) < 0.0;
    if (!s.front) {
        s.ng = -s.ng;
        s.ns = -s.ns;
    }
    if (dot(s.ns, s.ng) < 0.0) s.ns = s.ng;
    return s;
}

// Applies the material's textures at s: base colour and alpha, metallic and
// roughness (glTF: blue and green channels), emission, and the normal map
// (tangent space from the interpolated normal and tangent, Gram-Schmidt,
// turned with the normal texture's KHR_texture_transform).
void apply_textures(inout Surface s, inout GpuMaterial m) {
    if (!SCENE_HAS_TEXTURES) return;
    m.base_color *= s.color;  // glTF COLOR_0 multiplies the base colour
    if (m.textures.x != NO_TEXTURE) m.base_color *= sample_view(m.textures.x, s.uv);
    if (m.textures.y != NO_TEXTURE) {
        vec4 mr = sample_view(m.textures.y, s.uv);
        m.params.x *= mr.b;
        m.params.y *= mr.g;
    }
    if (m.textures.w != NO_TEXTURE) m.emission.rgb *= sample_view(m.textures.w, s.uv).rgb;
    // KHR_materials_clearcoat: weight x red, roughness x green.
    if (m.coat.z != NO_TEXTURE) {
        m.coat.x = floatBitsToUint(uintBitsToFloat(m.coat.x) * sample_view(m.coat.z, s.uv).r);
    }
    if (m.coat.w != NO_TEXTURE) {
        m.coat.y = floatBitsToUint(uintBitsToFloat(m.coat.y) * sample_view(m.coat.w, s.uv).g);
    }
    // KHR_materials_sheen: colour x rgb (sRGB view), roughness x alpha.
    if (m.sheen.z != NO_TEXTURE || m.sheen.w != NO_TEXTURE) {
        vec2 rg = unpackHalf2x16(m.sheen.x);
        vec2 ba = unpackHalf2x16(m.sheen.y);
        vec3 c = vec3(rg, ba.x);
        if (m.sheen.z != NO_TEXTURE) c *= sample_view(m.sheen.z, s.uv).rgb;
        if (m.sheen.w != NO_TEXTURE) ba.y *= sample_view(m.sheen.w, s.uv).a;
        m.sheen.x = packHalf2x16(c.rg);
        m.sheen.y = packHalf2x16(vec2(c.b, ba.y));
    }
    if (m.textures.z != NO_TEXTURE && s.tangent.w != 0.0) {
        vec3 n = s.n_interp;
        vec3 t = s.tangent.xyz - n * dot(n, s.tangent.xyz);
        float tl = dot(t, t);
        if (tl > 1e-20) {
            t *= inversesqrt(tl);
            vec3 b = cross(n, t) * s.tangent.w;
            GpuTextureView view = texture_view(m.textures.z);
            // The tangent frame follows the texture's transform: the map's +x
            // is the surface direction of increasing s = row0 . (u, v, 1) and
            // +y that of decreasing t (up the image, as b is for v). With A
            // the transform's linear part, (t, b) -> (t a11 + b a10, t a01 +
            // b a00) / det A: a rotation of the frame for a rotated texture,
            // a flip for a mirrored one, the identity without a transform.
            float det = view.row0.x * view.row1.y - view.row0.y * view.row1.x;
            if (abs(det) > 1e-12) {
                vec3 tt = (t * view.row1.y + b * view.row1.x) / det;
                vec3 bb = (t * view.row0.y + b * view.row0.x) / det;
                t = normalize(tt);
                b = normalize(bb);
            }
            vec3 tn = sample_view_of(view, s.uv).xyz * 2.0 - 1.0;
            tn.xy *= m.emission.w;
            vec3 mapped = normalize(t * tn.x + b * tn.y + n * max(tn.z, 1e-4));
            if (!s.front) mapped = -mapped;
            // A mapped normal must stay on the side the ray came from.
            if (dot(mapped, s.ng) > 1e-4) s.ns = mapped;
        }
    }
}

// Moves a ray origin off the surface by a few ULPs along n (Waechter & Binder,
// Ray Tracing Gems ch. 6): scale-independent, so no self-intersection acne.
vec3 offset_ray(vec3 p, vec3 n) {
    const float origin = 1.0 / 32.0;
    const float float_scale = 1.0 / 65536.0;
    const float int_scale = 256.0;
    ivec3 of_i = ivec3(int_scale * n);
    vec3 p_i = vec3(
        intBitsToFloat(floatBitsToInt(p.x) + (p.x < 0.0 ? -of_i.x : of_i.x)),
        intBitsToFloat(floatBitsToInt(p.y) + (p.y < 0.0 ? -of_i.y : of_i.y)),
        intBitsToFloat(floatBitsToInt(p.z) + (p.z < 0.0 ? -of_i.z : of_i.z)));
    return vec3(
        abs(p.x) < origin ? p.x + float_scale * n.x : p_i.x,
        abs(p.y) < origin ? p.y + float_scale * n.y : p_i.y,
        abs(p.z) < origin ? p.z + float_scale * n.z : p_i.z);
}

#endif
