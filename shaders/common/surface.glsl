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
    vec3 nc;        // the clearcoat's shading normal (its normal map, else the
                    // interpolated normal), same side as ng
    vec3 aniso;     // KHR_materials_anisotropy's direction (world; zero: none
                    // given, any tangent will do)
};

// A point with no surface (a scattering point in a medium, a miss): at p,
// both normals n, nothing else.
Surface surface_none(vec3 p, vec3 n) {
    return Surface(p, n, n, 0u, true, vec4(0.0), vec4(0.0), vec4(1.0), n, n, vec3(0.0));
}

Surface surface_at(Hit h, vec3 o, vec3 d) {
    Surface s;
    uint kind = h.prim >> PRIM_KIND_SHIFT;
    uint index = h.prim & PRIM_INDEX_MASK;
    s.p = o + h.t * d;
    s.uv = vec4(0.0);
    s.tangent = vec4(0.0);
    s.color = vec4(1.0);
    if (kind == PRIM_TRIANGLE) {
        GpuTriangle tri = TRIANGLE(index);
        GpuTriNormals tn = TRI_NORMALS(index);
        s.ng = normalize(cross(tri.e1.xyz, tri.e2.xyz));
        vec3 n = (1.0 - h.u - h.v) * tn.n0.xyz + h.u * tn.n1.xyz + h.v * tn.n2.xyz;
        float len2 = dot(n, n);
        s.ns = len2 > 1e-20 ? n * inversesqrt(len2) : s.ng;
        s.material = tri.material;
        if (SCENE_HAS_TEXTURES) {
            GpuTriExtra e = TRI_EXTRA(index);
            float w0 = 1.0 - h.u - h.v;
            s.uv = extra_uvs(e, h.u, h.v);
            s.tangent = vec4(w0 * e.t0.xyz + h.u * e.t1.xyz + h.v * e.t2.xyz, e.t0.w);
            s.color = triangle_color(e, h.u, h.v);
        }
        // Barycentric position is more accurate than o + t d far from the origin.
        s.p = tri.v0 + h.u * tri.e1.xyz + h.v * tri.e2.xyz;
        if (SCENE_HAS_INSTANCES && h.inst != NO_INST) {
            // A placed mesh's triangle (src/accel/two_level.rs): the point
            // and tangent go to world space by the object-to-world rows,
            // normals by the inverse transpose (the world-to-object rows,
            // transposed), as Scene::flattened places its copies; a
            // mirroring transform turns the geometric normal over (the
            // copy's edges cross the other way) and flips the bitangent.
            uint r = 4u * h.inst;
            vec4 w0 = uintBitsToFloat(NODE_ROW(r)), w1 = uintBitsToFloat(NODE_ROW(r + 1u));
            vec4 w2 = uintBitsToFloat(NODE_ROW(r + 2u));
            vec4 m0 = uintBitsToFloat(NODE_ROW(r + 3u)), m1 = uintBitsToFloat(NODE_ROW(r + 4u));
            vec4 m2 = uintBitsToFloat(NODE_ROW(r + 5u));
            bool mirrored = (NODE_ROW(r + 6u).y & INSTANCE_MIRRORED) != 0u;
            vec3 ng = normalize(s.ng.x * w0.xyz + s.ng.y * w1.xyz + s.ng.z * w2.xyz);
            s.ng = mirrored ? -ng : ng;
            vec3 ns = s.ns.x * w0.xyz + s.ns.y * w1.xyz + s.ns.z * w2.xyz;
            float l2 = dot(ns, ns);
            s.ns = l2 > 1e-20 ? ns * inversesqrt(l2) : s.ng;
            s.p = vec3(dot(m0.xyz, s.p) + m0.w, dot(m1.xyz, s.p) + m1.w, dot(m2.xyz, s.p) + m2.w);
            vec3 tg = s.tangent.xyz;
            s.tangent.xyz = vec3(dot(m0.xyz, tg), dot(m1.xyz, tg), dot(m2.xyz, tg));
            if (mirrored) s.tangent.w = -s.tangent.w;
        }
    } else if (SCENE_HAS_SPHERES && kind == PRIM_SPHERE) {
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
    } else if (SCENE_HAS_PLANES) {
        GpuPlane pl = planes[index];
        s.ng = normalize(pl.normal_d.xyz);
        s.ns = s.ng;
        s.material = pl.info.x;
    } else {
        // No other kind is hit (a scene without planes compiles no plane read).
        s.ng = vec3(0.0, 0.0, 1.0);
        s.ns = s.ng;
        s.material = 0u;
    }
    s.n_interp = s.ns;
    s.front = dot(s.ng, d) < 0.0;
    if (!s.front) {
        s.ng = -s.ng;
        s.ns = -s.ns;
    }
    if (dot(s.ns, s.ng) < 0.0) s.ns = s.ng;
    s.nc = s.ns;
    s.aniso = vec3(0.0);
    return s;
}

// The tangent frame at s: the interpolated tangent made orthogonal to the
// interpolated normal, the bitangent by the tangent's sign. False when s has
// no usable tangent.
bool tangent_frame(Surface s, out vec3 t, out vec3 b) {
    vec3 n = s.n_interp;
    t = s.tangent.xyz - n * dot(n, s.tangent.xyz);
    b = vec3(0.0);
    float tl = dot(t, t);
    if (s.tangent.w == 0.0 || tl <= 1e-20) return false;
    t *= inversesqrt(tl);
    b = cross(n, t) * s.tangent.w;
    return true;
}

// The tangent frame (t, b) turned with a texture view's
// KHR_texture_transform: the map's +x is the surface direction of
// increasing s = row0 . (u, v, 1) and +y that of decreasing t (up the image,
// as b is for v). With A the transform's linear part, (t, b) -> (t a11 +
// b a10, t a01 + b a00) / det A: a rotation of the frame for a rotated
// texture, a flip for a mirrored one, the identity without a transform.
void turn_frame(GpuTextureView view, inout vec3 t, inout vec3 b) {
    float det = view.row0.x * view.row1.y - view.row0.y * view.row1.x;
    if (abs(det) > 1e-12) {
        vec3 tt = (t * view.row1.y + b * view.row1.x) / det;
        vec3 bb = (t * view.row0.y + b * view.row0.x) / det;
        t = normalize(tt);
        b = normalize(bb);
    }
}

// The texture view of value slot `slot` of m (apply_textures), NO_TEXTURE
// when it has none or the scene's materials never use what it scales.
#define TEXTURE_SLOTS 14u
uint texture_slot(GpuMaterial m, uint slot) {
    switch (slot) {
    case 0u: return m.textures.x;                      // base colour
    case 1u: return m.textures.y;                      // metallic-roughness
    case 2u: return m.textures.w;                      // emission
    case 3u: return MAT_COAT ? m.coat.z : NO_TEXTURE;  // coat weight
    case 4u: return MAT_COAT ? m.coat.w : NO_TEXTURE;  // coat roughness
    case 5u: return MAT_SHEEN ? m.sheen.z : NO_TEXTURE;  // sheen colour
    case 6u: return MAT_SHEEN ? m.sheen.w : NO_TEXTURE;  // sheen roughness
    case 7u: return MAT_SPECULAR ? m.ext_textures.x : NO_TEXTURE;  // specular strength
    case 8u: return MAT_SPECULAR ? m.ext_textures.y : NO_TEXTURE;  // specular colour
    case 9u: return MAT_GLASS ? m.ext_textures.z : NO_TEXTURE;     // transmission
    case 12u: return MAT_DIFFTRANS ? m.dtrans.z : NO_TEXTURE;      // diffuse transmission
    case 13u: return MAT_DIFFTRANS ? m.dtrans.w : NO_TEXTURE;      // its colour
    default:
        // KHR_materials_iridescence's factor (10) and thickness (11).
        if (!MAT_IRIDESCENCE || (m.flags.w & MATERIAL_IRIDESCENT) == 0u) return NO_TEXTURE;
        return slot == 10u ? m.irid.z : m.irid.w;
    }
}

// Applies texel t of value slot `slot` (texture_slot) to m.
void apply_texel(inout GpuMaterial m, uint slot, vec4 t) {
    switch (slot) {
    case 0u: m.base_color *= t; break;
    // glTF: metallic in blue, roughness in green.
    case 1u: m.params.x *= t.b; m.params.y *= t.g; break;
    case 2u: m.emission.rgb *= t.rgb; break;
    // KHR_materials_clearcoat: weight x red, roughness x green.
    case 3u: m.coat.x = floatBitsToUint(uintBitsToFloat(m.coat.x) * t.r); break;
    case 4u: m.coat.y = floatBitsToUint(uintBitsToFloat(m.coat.y) * t.g); break;
    // KHR_materials_sheen: colour x rgb (sRGB view), roughness x alpha
    // (half words: each round trip of the other half is exact).
    case 5u: {
        vec2 rg = unpackHalf2x16(m.sheen.x);
        vec2 ba = unpackHalf2x16(m.sheen.y);
        vec3 c = vec3(rg, ba.x) * t.rgb;
        m.sheen.x = packHalf2x16(c.rg);
        m.sheen.y = packHalf2x16(vec2(c.b, ba.y));
        break;
    }
    case 6u: {
        vec2 ba = unpackHalf2x16(m.sheen.y);
        m.sheen.y = packHalf2x16(vec2(ba.x, ba.y * t.a));
        break;
    }
    // KHR_materials_specular: strength x alpha, colour x rgb (sRGB view);
    // KHR_materials_transmission: x red.
    case 7u: m.specular.w *= t.a; break;
    case 8u: m.specular.rgb *= t.rgb; break;
    case 9u: m.params.w *= t.r; break;
    // KHR_materials_iridescence: factor x red; thickness from min to max by
    // green (the maximum without a texture, as the extension says).
    case 10u: {
        vec2 fi = unpackHalf2x16(m.irid.x);
        m.irid.x = packHalf2x16(vec2(fi.x * t.r, fi.y));
        break;
    }
    // KHR_materials_diffuse_transmission: factor x alpha, colour x rgb
    // (sRGB view).
    case 12u: {
        vec2 fr = unpackHalf2x16(m.dtrans.x);
        m.dtrans.x = packHalf2x16(vec2(fr.x * t.a, fr.y));
        break;
    }
    case 13u: {
        vec2 fr = unpackHalf2x16(m.dtrans.x);
        vec2 gb = unpackHalf2x16(m.dtrans.y) * t.gb;
        m.dtrans.x = packHalf2x16(vec2(fr.x, fr.y * t.r));
        m.dtrans.y = packHalf2x16(gb);
        break;
    }
    default: {
        vec2 th = unpackHalf2x16(m.irid.y);
        m.irid.y = packHalf2x16(vec2(th.x, mix(th.x, th.y, t.g)));
        break;
    }
    }
}

// Applies the material's textures at s: base colour and alpha, metallic and
// roughness (glTF: blue and green channels), emission, the extensions'
// factors, the anisotropy direction, and the normal maps of the base and
// the coat (in the tangent frame). Each texture is sampled at one call site
// in a loop over the slots (sample_view is a bilinear fetch with wrapping
// and sRGB decoding: inlined per slot, it made this the largest part of
// the shading kernels).
void apply_textures(inout Surface s, inout GpuMaterial m) {
    if (!SCENE_HAS_TEXTURES) return;
    m.base_color *= s.color;  // glTF COLOR_0 multiplies the base colour
    [[dont_unroll]] for (uint slot = 0u; slot < TEXTURE_SLOTS; ++slot) {
        uint view = texture_slot(m, slot);
        if (view != NO_TEXTURE) apply_texel(m, slot, sample_view(view, s.uv));
    }
    // What needs the tangent frame, which is built once for all of it.
    float aniso = MAT_ANISOTROPY && (m.flags.w & MATERIAL_ANISOTROPIC) != 0u ? uintBitsToFloat(m.aniso.x) : 0.0;
    uint coat_normal = MAT_COAT ? m.ext_textures.w : NO_TEXTURE;
    bool framed = m.textures.z != NO_TEXTURE || coat_normal != NO_TEXTURE || aniso > 0.0;
    vec3 t, b;
    if (!framed || !tangent_frame(s, t, b)) return;
    // In turn: the clearcoat's own normal map (none: the coat follows the
    // interpolated normal, not the base's normal map, as the extension
    // says); KHR_materials_anisotropy's direction (the rotation applied to
    // the texture's red-green, or to the tangent) in the tangent frame,
    // turned with the texture's transform, strength x blue; the base's
    // normal map. Each texture view turns the frame by its own transform.
    [[dont_unroll]] for (uint k = 0u; k < 3u; ++k) {
        uint index = k == 0u ? coat_normal : (k == 1u ? m.aniso.z : m.textures.z);
        if (k == 1u ? aniso <= 0.0 : index == NO_TEXTURE) continue;
        vec3 tk = t;
        vec3 bk = b;
        vec4 texel = vec4(1.0, 0.0, 1.0, 0.0);
        if (index != NO_TEXTURE) {
            GpuTextureView view = texture_view(index);
            turn_frame(view, tk, bk);
            texel = sample_view_of(view, s.uv);
        }
        if (k == 1u) {
            vec3 dir = texel.rgb;
            if (index != NO_TEXTURE) {
                dir.xy = dir.xy * 2.0 - 1.0;
                m.aniso.x = floatBitsToUint(aniso * dir.z);
            }
            vec2 rot = unpackHalf2x16(m.aniso.y);
            vec2 d = vec2(rot.x * dir.x - rot.y * dir.y, rot.y * dir.x + rot.x * dir.y);
            if (dot(d, d) > 1e-12) s.aniso = tk * d.x + bk * d.y;
            continue;
        }
        // The normal the texture gives in its frame, on the side the ray
        // came from; it must stay on that side.
        vec3 tn = texel.xyz * 2.0 - 1.0;
        tn.xy *= k == 0u ? uintBitsToFloat(m.aniso.w) : m.emission.w;
        vec3 mapped = normalize(tk * tn.x + bk * tn.y + s.n_interp * max(tn.z, 1e-4));
        if (!s.front) mapped = -mapped;
        if (k == 0u) {
            if (dot(mapped, s.ng) > 1e-4) s.nc = mapped;
        } else if (dot(mapped, s.ng) > 1e-4) {
            s.ns = mapped;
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
