// Descriptor set 0, shared by every entry shader (src/render/bindings.rs: Binding).
#ifndef VKWAVE_BINDINGS_GLSL
#define VKWAVE_BINDINGS_GLSL
#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require
#extension GL_EXT_samplerless_texture_functions : require
#include "types.glsl"

layout(set = 0, binding = 0, std140) uniform FrameBlock { GpuFrame frame; };
// The acceleration structure, read as whole uvec4 rows: the BVH
// (types.glsl: GpuBvhNode, node i is rows 4i .. 4i + 3) or the words of a
// grid, octree or kd-tree (traverse.glsl); then the leaf slots (GpuLeafPrim,
// slot j is rows 3j .. 3j + 2), in BVH leaf order or primitive order.
layout(set = 0, binding = 1, std430) readonly buffer NodeBuf { uvec4 node_rows[]; };
layout(set = 0, binding = 2, std430) readonly buffer LeafPrimBuf { uvec4 leaf_rows[]; };
// The same rows as uniform texel buffers (RGBA32UI), which the traversal
// reads unless ROWS_IN_STORAGE (a scene with more rows than the device's
// texel buffers hold): on lavapipe a texel fetch is one 16-byte load per
// lane and no branch, where a storage-buffer row at a per-lane index is a
// bounds-checked branch per lane and dword (0.7-0.85x the frame time).
layout(set = 0, binding = 37) uniform utextureBuffer node_texels;
layout(set = 0, binding = 38) uniform utextureBuffer leaf_texels;
#define NODE_ROW(i) (ROWS_IN_STORAGE ? node_rows[i] : texelFetch(node_texels, int(i)))
#define LEAF_ROW(i) (ROWS_IN_STORAGE ? leaf_rows[i] : texelFetch(leaf_texels, int(i)))
// The arrays that shading reads (triangles and their normals and extras at
// a hit, materials, textures) come through their device addresses
// (frame.*_addr, src/render/scene_upload.rs: GpuScene::frame). On lavapipe
// a storage-buffer load at a per-lane index is a bounds-checked branch per
// lane, built in the IR, where a load through a buffer reference is one
// masked gather (which LLVM may still split per lane, after its IR
// passes): shading's whole-struct reads compile in half the time.
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer TriangleRef { GpuTriangle triangles_ref[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer TriNormalsRef { GpuTriNormals tri_normals_ref[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer MaterialRef { GpuMaterial materials_ref[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer TriExtraRef { GpuTriExtra tri_extra_ref[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer WordsRef { uint words[]; };
#define TRIANGLE(i) (TriangleRef(frame.geom_addr.xy).triangles_ref[i])
#define TRI_NORMALS(i) (TriNormalsRef(frame.geom_addr.zw).tri_normals_ref[i])
#define MATERIAL(i) (MaterialRef(frame.shade_addr.xy).materials_ref[i])
#define TRI_EXTRA(i) (TriExtraRef(frame.shade_addr.zw).tri_extra_ref[i])
// Textures (textures.glsl): TRI_EXTRA is per-triangle uv and tangents;
// TEXTURE_WORD the texture views (12 uints each: GpuTextureView) followed
// by every image's RGBA8 texels.
#define TEXTURE_WORD(i) (WordsRef(frame.texture_addr.xy).words[i])
layout(set = 0, binding = 5, std430) readonly buffer SphereBuf { GpuSphere spheres[]; };
layout(set = 0, binding = 7, std430) readonly buffer LightBuf { GpuLight lights[]; };
layout(set = 0, binding = 8, std430) readonly buffer EmitterBuf { GpuEmitter emitters[]; };
layout(set = 0, binding = 9, std430) buffer AccumBuf { vec4 accum[]; };
layout(set = 0, binding = 10, std430) buffer StatsBuf { uint stats[]; };
layout(set = 0, binding = 11, std430) readonly buffer RayBuf { GpuRay rays[]; };
layout(set = 0, binding = 12, std430) buffer HitBuf { GpuHit hits[]; };
// Wavefront queues, SoA: row r of item i is at [r * capacity + i].
layout(set = 0, binding = 13, std430) buffer QueueInA { vec4 queue_in_a[]; };
layout(set = 0, binding = 14, std430) buffer QueueInB { vec4 queue_in_b[]; };
layout(set = 0, binding = 15, std430) buffer ReflectQueue { vec4 reflect_queue[]; };
layout(set = 0, binding = 16, std430) buffer RefractQueue { vec4 refract_queue[]; };
layout(set = 0, binding = 17, std430) buffer ShadowRayQueue { vec4 shadow_queue[]; };
layout(set = 0, binding = 18, std430) buffer CounterBuf { uint counters[]; };
layout(set = 0, binding = 19, std430) buffer ArgsBuf { uint dispatch_args[]; };
// Per-pixel radiance of the current sample pass, 32.32 fixed point
// (queue.glsl: radiance_add, RADIANCE_WORDS words a pixel).
layout(set = 0, binding = 20, std430) buffer RadianceBuf { uint radiance_bits[]; };
// Queue occupancy per depth: rays in, shadow rays, reflected out, refracted out.
layout(set = 0, binding = 21, std430) buffer DepthStatsBuf { uint depth_stats[]; };

layout(set = 0, binding = 22, std430) readonly buffer ShapeBuf { GpuShape shapes[]; };
layout(set = 0, binding = 23, std430) readonly buffer PlaneBuf { GpuPlane planes[]; };
// Polygon vertices: (x, z) in the polygon's object plane, z = index of the
// next vertex of its ring (uint bits).
layout(set = 0, binding = 24, std430) readonly buffer PolygonVertBuf { vec4 polygon_verts[]; };

// Test and bench kernels' extra input / output: probe/trace_rays.comp writes the
// geometric normal at each hit (one vec4 per ray), probe/bsdf.comp reads and
// answers GpuBsdfProbe queries (six vec4 per query).
layout(set = 0, binding = 25, std430) buffer ProbeBuf { vec4 probe_io[]; };
// Per batch pixel, AOV_ROWS vec4s summed over samples: the guide vertex's
// albedo (rgb) and distance (w); its shading normal (xyz) and a hit count
// (w); the sample's radiance luminance and its square (the moments a
// denoiser's variance estimate needs) and a count of guide vertices that
// were emitters (integrator.glsl: record_aov, film.glsl: film_add).
layout(set = 0, binding = 26, std430) buffer AovBuf { vec4 aov[]; };
// The GGX albedo tables of the renderer as half2 words, written here by
// ggx_albedo.comp; the kernels read them by address (GGX_WORD).
layout(set = 0, binding = 27, std430) buffer GgxAlbedoBuf { uint ggx_albedo[]; };
#define GGX_WORD(i) (WordsRef(frame.texture_addr.zw).words[i])
// The environment map (src/scene/env.rs), by address: width x height rgba
// texels (4 floats each), then its sampling distribution (marginal CDF,
// conditional CDFs, texel densities).
#define ENV_DATA(i) (uintBitsToFloat(WordsRef(frame.env_addr.xy).words[i]))
// Adaptive sampling (adaptive.comp), per batch of n pixels: a live flag per
// pixel at [0, n), then the live pixels' indices at [n, n + live count).
layout(set = 0, binding = 31, std430) buffer AdaptiveBuf { uint adaptive[]; };
// Radiosity display (integrator.glsl: shade_radiosity; src/radiosity), by
// address: the map has per scene triangle a uvec4 (subdivision n, first
// vertex slot, first element slot, 0), then the slot tables: local grid
// vertex -> row of the values (a welded vertex), local element -> row (an
// element's own value); the values are rgb radiosity B per row.
layout(buffer_reference, std430, buffer_reference_align = 16) readonly buffer Vec4Ref { vec4 rows[]; };
#define RADIOSITY_MAP(i) (WordsRef(frame.radiosity_addr.xy).words[i])
#define RADIOSITY_VALUE(i) (Vec4Ref(frame.radiosity_addr.zw).rows[i])
// The radiosity solver (shaders/radiosity): elements, shooting patches, and
// the state (control block, then RADIOSITY_STATE_ROWS rows per element).
layout(set = 0, binding = 34, std430) readonly buffer RadiosityElementBuf { GpuRadiosityElement rad_elements[]; };
layout(set = 0, binding = 35, std430) readonly buffer RadiosityShooterBuf { GpuRadiosityShooter rad_shooters[]; };
layout(set = 0, binding = 36, std430) buffer RadiosityStateBuf { vec4 rad_state[]; };

layout(push_constant) uniform PushBlock { GpuPush pc; };

// Specialization constants (src/render/mod.rs: SceneFeatures): a pipeline for a
// scene without analytic shapes or planes has that code removed, so triangle
// and sphere scenes do not pay its register pressure in the traversal loop.
layout(constant_id = 0) const bool SCENE_HAS_SHAPES = true;
layout(constant_id = 1) const bool SCENE_HAS_PLANES = true;
// The integrator (--integrator): false Whitted, true path tracing.
layout(constant_id = 2) const bool INTEGRATOR_PATH = false;
// Scenes with textures (tri_extra, texture views) and with alpha-masked
// materials (cut-outs tested inside traversal).
layout(constant_id = 3) const bool SCENE_HAS_TEXTURES = false;
layout(constant_id = 4) const bool SCENE_HAS_MASKS = false;
// The acceleration structure in the node binding (--accel; types.glsl ACCEL_*).
layout(constant_id = 5) const uint ACCEL_KIND = 0u;
// The radiosity integrator (--integrator radiosity): camera rays show the
// solved radiosity at their hit.
layout(constant_id = 6) const bool INTEGRATOR_RADIOSITY = false;
// A two-level BVH in the node binding (an instanced scene; ACCEL_BVH only).
layout(constant_id = 7) const bool SCENE_HAS_INSTANCES = false;
// The principled BSDF's parts that some material of the scene uses
// (src/render/mod.rs: MaterialFeatures): the others are compiled out (each
// is zero in every material, so that changes no result).
layout(constant_id = 8) const uint MATERIAL_FEATURES = 1023u;
// An environment map at frame.env_addr (--env; frame.env.z says so too): without
// one, env.glsl's lookups, sampling and densities are compiled out.
layout(constant_id = 9) const bool SCENE_HAS_ENV_MAP = true;
// Spheres in the scene (a glTF file has none): without, no sphere test in
// the leaves and no sphere read in shading or emitter sampling.
layout(constant_id = 10) const bool SCENE_HAS_SPHERES = true;
// The traversal's rows come from node_rows and leaf_rows (storage buffers)
// instead of node_texels and leaf_texels (see NODE_ROW).
layout(constant_id = 11) const bool ROWS_IN_STORAGE = false;
// The render records AOVs (albedo, normal, depth, moments: --aov, the
// denoiser, adaptive sampling, upscaling): without, their writes are
// compiled out (a fifth of the megakernel's blocks); frame.counts.w's
// FRAME_AOV says so at run time too.
layout(constant_id = 12) const bool RECORD_AOV = true;
// A homogeneous medium fills the scene (frame.fog; the path tracer): rays
// scatter in it (integrator.glsl: fog_sample).
layout(constant_id = 13) const bool SCENE_HAS_FOG = false;
// Caustic photons (--caustics; photons.glsl): the path tracer gathers them
// and leaves the paths they stand for alone.
layout(constant_id = 14) const bool SCENE_HAS_CAUSTICS = false;
// The megakernel's shadow rays per hit that wait for their trace in its main
// loop (megakernel.comp; a power of two at least the most one hit makes), or
// 0: each is traced where it is made.
layout(constant_id = 15) const uint SHADOW_SLOTS = 0u;
// An emitter is an ellipsoid, cylinder or cone (lights.glsl: emitter_point
// samples their surfaces; without, the kernels hold none of that code).
layout(constant_id = 16) const bool SCENE_HAS_CURVED_EMITTERS = true;
// The fog's extinction varies by a density grid (frame.fog_grid_addr;
// medium.glsl: delta and ratio tracking); without, the fog is homogeneous.
layout(constant_id = 17) const bool SCENE_HAS_FOG_GRID = false;
#define FOG_GRID (SCENE_HAS_FOG && SCENE_HAS_FOG_GRID)
#define MAT_METAL ((MATERIAL_FEATURES & 1u) != 0u)
#define MAT_GLASS ((MATERIAL_FEATURES & 2u) != 0u)
#define MAT_SPECULAR ((MATERIAL_FEATURES & 4u) != 0u)
#define MAT_COAT ((MATERIAL_FEATURES & 8u) != 0u)
#define MAT_SHEEN ((MATERIAL_FEATURES & 16u) != 0u)
#define MAT_IRIDESCENCE ((MATERIAL_FEATURES & 32u) != 0u)
#define MAT_ANISOTROPY ((MATERIAL_FEATURES & 64u) != 0u)
#define MAT_DIFFTRANS ((MATERIAL_FEATURES & 128u) != 0u)
#define MAT_DISPERSION ((MATERIAL_FEATURES & 256u) != 0u)
#define MAT_SCATTERING ((MATERIAL_FEATURES & 512u) != 0u)

#endif
