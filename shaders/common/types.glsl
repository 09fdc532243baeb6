// GPU data layouts. Every struct mirrors one #[repr(C)] type in src/gpu_types.rs
// (same name, same field order, vec4-sized rows); a Rust test checks the sizes.
#ifndef VKWAVE_TYPES_GLSL
#define VKWAVE_TYPES_GLSL
#extension GL_EXT_control_flow_attributes : require

// Traversal stack depth; the BVH builder never makes a tree deeper than this
// (src/accel/bvh.rs: BVH_STACK_SIZE, checked against this line by a test).
#define BVH_STACK_SIZE 64

// Acceleration structures (ACCEL_KIND in bindings.glsl; src/accel/mod.rs:
// AccelKind) and the other structures' constants (src/accel/{grid,octree,
// kdtree}.rs, which describe each layout; a test checks these lines).
#define ACCEL_BVH 0u
#define ACCEL_GRID 1u
#define ACCEL_OCTREE 2u
#define ACCEL_KDTREE 3u
#define OCTREE_STACK_SIZE 38
#define OCTREE_LEAF 0x80000000u
#define KD_STACK_SIZE 41
#define KD_LEAF 3u

#define NO_HIT 0xFFFFFFFFu
#define NO_INST 0xFFFFFFFFu
#define INSTANCE_IDENTITY 1u
#define INSTANCE_MIRRORED 2u
#define PRIM_KIND_SHIFT 28u
#define PRIM_INDEX_MASK 0x0FFFFFFFu
#define PRIM_TRIANGLE 0u
#define PRIM_SPHERE 1u
#define PRIM_SHAPE 2u
#define PRIM_PLANE 3u

#define SHAPE_ELLIPSOID 0u
#define SHAPE_BOX 1u
#define SHAPE_CYLINDER 2u
#define SHAPE_CONE 3u
#define SHAPE_DISK 4u
#define SHAPE_POLYGON 5u

// GpuFrame.counts.w bits.
#define FRAME_AOV 1u
// vec4 rows of the AOV buffer per batch pixel (src/gpu_types.rs: AOV_ROWS).
#define AOV_ROWS 3u
#define FRAME_ONE_PATH 2u
#define FRAME_ONE_LIGHT_SAMPLE 4u
// Adaptive sampling (--adaptive): only the pixels adaptive.comp lists take
// the next sample; GpuFrame.lens.w is the relative-error threshold.
#define FRAME_ADAPTIVE 8u
// The guide pass of --upscale: a camera ray's first hit records its AOVs and
// what it sees emitted, and the path ends (mirror chains go on to the
// surface they show).
#define FRAME_GUIDE_ONLY 16u
// The radiosity integrator shows the elements' own values (--radiosity-flat).
#define FRAME_RADIOSITY_FLAT 32u

#define LIGHT_POINT 0u
#define LIGHT_SPOT 1u
#define LIGHT_DIRECTIONAL 2u

// Indices into the stats buffer (src/gpu_types.rs: GpuStats).
#define STAT_STACK_OVERFLOW 0
#define STAT_PRIMARY_RAYS 1
#define STAT_SHADOW_RAYS 2
#define STAT_NAN_SAMPLES 3
#define STAT_REFLECT_RAYS 4
#define STAT_REFRACT_RAYS 5
#define STAT_QUEUE_OVERFLOW 6
#define STAT_RAY_STACK_OVERFLOW 7
// Pixels that take this pass's sample (adaptive.comp; the live-list length).
#define STAT_LIVE_PIXELS 8
// Caustic photons stored this pass, with those past the records' capacity
// (photon.comp: those are lost, and the render says so).
#define STAT_PHOTONS 9
// The megakernel's persistent lanes: batch pixels handed out this pass.
#define STAT_NEXT_PIXEL 10

// Ray kinds of the ray tree (src/gpu_types.rs: RAY_*).
#define RAY_PRIMARY 0u
#define RAY_REFLECT 1u
#define RAY_REFRACT 2u
// The path tracer's ray id (integrator.glsl) is the ray's place in the tree
// (depth = its highest bit, MAX_DEPTH_LIMIT at most) in the low 17 bits,
// the path's wavelength above them (MAT_DISPERSION; spectral.glsl), and a
// flag of the caustic photons (SCENE_HAS_CAUSTICS) above: the path made a
// non-delta scattering (so an emitter a delta ray of it reaches ends a
// caustic path, the photons' to count).
#define RAY_TREE_MASK 0x1FFFFu
#define RAY_DIFFUSED 0x40000000u
// Deepest ray tree either architecture traces (--max-depth); the megakernel's
// per-invocation stack of pending rays holds MAX_DEPTH_LIMIT + 1 entries.
#define MAX_DEPTH_LIMIT 16

// Wavefront queue counters (src/render/wavefront.rs): append counters of the
// two ping-pong pairs, the shadow queue, and the frozen counts passes read.
#define CTR_REFLECT0 0
#define CTR_REFRACT0 1
#define CTR_REFLECT1 2
#define CTR_REFRACT1 3
#define CTR_SHADOW 4
#define CTR_ACTIVE_IN_A 8
#define CTR_ACTIVE_IN_B 9
#define CTR_ACTIVE_SHADOW 10
// Offsets (in uints) of the VkDispatchIndirectCommands in the args buffer.
#define ARGS_EXTEND 0
#define ARGS_SHADOW 4

// Rust: GpuBvhNode (64 bytes), read as four uvec4 rows (bindings.glsl:
// node_rows): row 0 origin.xyz (float bits) and the i8 scale exponents per
// axis in bytes 0-2 of w; row 1 the four child entries; rows 2-3 the
// quantised planes lo x, hi x, lo y, hi y, lo z, hi z (byte i = child i), so
// child i's box on an axis is origin + q * 2^e. An unused child has lo 255 and
// hi 0, which the direction-ordered slab test never enters.
// A child entry with LEAF_BIT is a leaf: slots (entry & LEAF_FIRST_MASK) ..
// + ((entry >> LEAF_COUNT_SHIFT) & LEAF_COUNT_MASK) + 1 of leaf_rows;
// otherwise it is the index of an inner node.
#define BVH_WIDTH 4
#define LEAF_BIT 0x80000000u
#define LEAF_COUNT_SHIFT 24
#define LEAF_COUNT_MASK 0x7Fu
#define LEAF_FIRST_MASK 0x00FFFFFFu
// The entry of an unused child slot (gpu_types.rs: EMPTY_CHILD).
#define EMPTY_ENTRY 0xFFFFFFFFu

// The other structures (--accel) are u32 words in node_rows (traverse.glsl:
// accel_word), laid out as:
// Rust: GpuGridHeader (64 bytes), rows 0-3: min.xyz + cell table offset,
// cell size.xyz + reference offset, 1 / cell size.xyz + cell count,
// resolution.xyz; cell c's references are words [start[c], start[c + 1]).
// Rust: GpuOctreeNode (32 bytes), node i at rows 1 + 2i, 2 + 2i: min.xyz +
// info0, max.xyz + info1 (inner: child mask / first child; leaf:
// OCTREE_LEAF | count / first reference's word offset).
// Rust: GpuKdHeader (32 bytes), rows 0-1: min.xyz + node offset (8), max.xyz
// + reference offset.
// Rust: GpuKdNode (8 bytes), node i at word 8 + 2i: inner (split bits, axis |
// right << 2; left is i + 1), leaf (first reference, KD_LEAF | count << 2).

// Rust: GpuLeafPrim (48 bytes), read as three uvec4 rows (leaf_rows), in BVH
// leaf order: v0.xyz + prim ref, e1, e2 for a triangle; centre + ref, radius
// in row 1 x for a sphere; only the ref for a shape.

// Rust: GpuTriangle (48 bytes). Edges precomputed for Moller-Trumbore.
struct GpuTriangle {
    vec3 v0; uint material;
    vec4 e1;
    vec4 e2;
};

// Rust: GpuTriNormals (48 bytes). Per-vertex shading normals (w unused).
struct GpuTriNormals {
    vec4 n0;
    vec4 n1;
    vec4 n2;
};

// Rust: GpuSphere (32 bytes).
struct GpuSphere {
    vec3 center; float radius;
    uint material; uint pad0; uint pad1; uint pad2;
};

// Rust: GpuShape (80 bytes). An analytic primitive: rows of its world-to-object
// affine transform, kind, material, polygon vertex range, kind parameters.
struct GpuShape {
    vec4 w2o0;
    vec4 w2o1;
    vec4 w2o2;
    uvec4 info;        // x SHAPE_*, y material, z first polygon vertex, w vertex count
    vec4 params;       // disk: x inner radius; polygon: y = 1 convex
};

// Rust: GpuPlane (32 bytes). An infinite plane dot(n, p) = d, outside the BVH.
struct GpuPlane {
    vec4 normal_d;
    uvec4 info;        // x material
};

// Rust: GpuMaterial (224 bytes).
struct GpuMaterial {
    vec4 base_color;   // linear rgb, a = alpha
    vec4 emission;     // linear rgb radiance (factor x strength), w normal map scale
    vec4 params;       // x metallic, y roughness, z ior, w transmission
    uvec4 flags;       // x double_sided, y procedural (0 none, 1 marble), z octaves, w MATERIAL_* bits
    vec4 specular;     // rgb specular colour, w specular factor (KHR_materials_specular)
    vec4 volume;       // rgb absorption coefficient inside a solid dielectric, w alpha cutoff (< 0 opaque)
    uvec4 textures;    // texture views: base colour, metallic-roughness, normal, emissive
    uvec4 coat;        // KHR_materials_clearcoat: x weight, y roughness (f32 bits), z, w their texture views
    uvec4 sheen;       // KHR_materials_sheen: half2 (r, g), half2 (b, roughness), z colour view, w roughness view
    uvec4 ext_textures; // views: specular strength (a), specular colour (sRGB), transmission (r), clearcoat normal
    uvec4 aniso;       // KHR_materials_anisotropy: x strength (f32 bits), y half2 (cos, sin) rotation, z view; w clearcoat normal scale (f32 bits)
    uvec4 irid;        // KHR_materials_iridescence: half2 (factor, ior), half2 (thickness min, max) nm, z factor view (r), w thickness view (g)
    uvec4 dtrans;      // KHR_materials_diffuse_transmission: half2 (factor, r), half2 (g, b) colour, z factor view (a), w colour view (sRGB)
    uvec4 medium;      // scattering inside a solid: half2 (albedo r, g), half2 (albedo b, HG g); zw unused (0: absorbs only)
};

// A black, opaque, plain material: where a path vertex has none.
GpuMaterial material_none() {
    return GpuMaterial(vec4(0.0), vec4(0.0), vec4(0.0, 1.0, 1.5, 0.0), uvec4(0u), vec4(0.0),
                       vec4(0.0, 0.0, 0.0, -1.0), uvec4(0u), uvec4(0u), uvec4(0u), uvec4(0u),
                       uvec4(0u), uvec4(0u), uvec4(0u), uvec4(0u));
}
#define MATERIAL_THIN 1u
#define MATERIAL_UNLIT 2u
#define MATERIAL_BLEND 4u
#define MATERIAL_ANISOTROPIC 8u
#define MATERIAL_IRIDESCENT 16u
#define NO_TEXTURE 0xFFFFFFFFu

// Rust: GpuLight (64 bytes).
struct GpuLight {
    vec4 position;     // xyz position (point, spot); w = range (0: unlimited)
    vec4 direction;    // xyz unit direction the light travels (spot, directional); w = cos outer cone
    vec4 intensity;    // rgb W/sr (point, spot) or W/m^2 (directional); w = cos inner cone
    uvec4 kind;        // x LIGHT_*, yzw unused
};

// Rust: GpuEmitter (16 bytes). One emissive triangle or sphere (a primitive
// reference); picked with probability pdf.
struct GpuEmitter {
    uint prim;
    float cdf;         // inclusive prefix sum of pdf
    float area;
    float pdf;
};

// Rust: GpuFrame (384 bytes, std140 uniform).
struct GpuFrame {
    vec4 eye;          // w unused
    vec4 towards;      // unit; w = tan(vertical half-angle)
    vec4 right;        // unit; w = aspect (width / height)
    vec4 up;           // unit; w unused
    uvec4 film;        // width, height, spp (total), seed
    uvec4 counts;      // lights, emitters, planes, flags
    vec4 background;   // linear rgb radiance of rays that miss
    vec4 lens;         // x lens radius (0: pinhole), y focus distance, z total emitter power,
                       // w adaptive sampling's relative-error threshold (FRAME_ADAPTIVE)
    uvec4 env;         // environment map width, height, 1 when there is one
    // Device addresses (bindings.glsl: TRIANGLE ...), low and high words.
    uvec4 geom_addr;   // triangles (xy), triangle normals (zw)
    uvec4 shade_addr;  // materials (xy), triangle extras (zw)
    uvec4 texture_addr; // texture views and texels (xy), GGX albedo tables (zw)
    uvec4 env_addr;    // environment map data (xy; 0 without one), zw unused
    uvec4 radiosity_addr; // radiosity display map (xy) and values (zw); 0 without
    vec4 fog;          // SCENE_HAS_FOG: extinction per unit (rgb), w Henyey-Greenstein g
    vec4 fog_albedo;   // the fog's single-scattering albedo (rgb), w its majorant (the bound on its extinction)
    vec4 fog_min;      // the box the fog fills: min corner, w 1 when bounded (0: all of space)
    vec4 fog_max;      // its max corner
    // SCENE_HAS_CAUSTICS (photons.glsl): the photon records (xy) and the
    // hash grid's cell heads (zw) by address;
    uvec4 photon_addr;
    uvec4 photon_counts; // photons traced per pass, records held, hash mask, 0
    vec4 photon;       // x first pass's squared radius, y the lights' photon power W
    vec4 scene_sphere; // bounding sphere of the scene (centre, radius): directional photons
    uvec4 fog_grid_addr; // SCENE_HAS_FOG_GRID: the density grid's values (xy; f32, x fastest)
    uvec4 fog_grid_size; // its cells along x, y, z
};

// Rust: GpuPush (32 bytes), push constants per dispatch.
struct GpuPush {
    uint sample_index;
    uint first_row;
    uint rows;
    uint count;        // element count for 1-D passes
    uint depth;        // wavefront: current depth (its outputs go to pair depth % 2)
    uint max_depth;    // ray tree depth limit (1 = camera rays only)
    uint capacity;     // wavefront: items per ray queue
    uint shadow_capacity; // wavefront: items in the shadow queue
};

// Rust: RayWorkItem (48 bytes). A ray of the ray tree. `id` is its path in the
// tree: 1 for the camera ray, 2 id for its reflected child, 2 id + 1 for the
// refracted one, so depth = findMSB(id) and kind follows from the low bit.
// `pdf` is the solid-angle density the path tracer sampled `dir` with (for
// multiple importance sampling where the ray hits a light); 0 for camera
// rays, delta lobes and the Whitted tracer: their hits count emission fully.
struct RayWorkItem {
    vec3 origin; uint pixel;      // pixel index within the batch
    vec3 dir; uint id;
    vec3 throughput; float pdf;
};

// Rust: ShadowRayWorkItem (48 bytes). An occlusion test and what it adds to
// its pixel when nothing is in the way.
struct ShadowRayWorkItem {
    vec3 origin; uint pixel;
    vec3 dir; float tmax;
    vec3 contribution; uint pad0;
};

// Rust: GpuRay (32 bytes).
struct GpuRay {
    vec3 origin; float tmin;
    vec3 dir; float tmax;
};

// Rust: GpuHit (20 bytes). prim = NO_HIT on a miss; inst = NO_INST outside
// a placed mesh.
struct GpuHit {
    float t;
    uint prim;
    float u;
    float v;
    uint inst;
};

// Rust: GpuInstance (128 bytes). A two-level BVH's placement of a mesh, in
// the node buffer after the top-level nodes (two node slots each).
struct GpuInstance {
    vec4 w2o[3];
    vec4 o2w[3];
    uvec4 info;   // bottom-level root entry, INSTANCE_* flags, mesh, instance
    uvec4 pad;
};

// Rust: GpuBsdfProbe (96 bytes). One query of shaders/probe/bsdf.comp (the
// BSDF tests): inputs, then what the kernel wrote.
struct GpuBsdfProbe {
    vec4 wo_u0;          // wo (local, z > 0), random number 0
    vec4 wi_u1;          // wi to evaluate, random number 1
    vec4 u2_front;       // x random number 2, y front side (1) or back (0)
    vec4 f_pdf;          // out: f(wo, wi) of the non-delta lobes, their pdf
    vec4 sample_wi_pdf;  // out: sampled wi, its pdf (0 delta, -1 no sample)
    vec4 sample_weight;  // out: f |cos| / pdf, w = 1 when transmitted
};

// Rust: GpuTriExtra (128 bytes). Texture coordinates (TEXCOORD_0 and _1),
// tangents (xyz, w = bitangent sign; zero when none) and vertex colours
// (COLOR_0, rgba as unorm16 pairs) at a triangle's vertices.
struct GpuTriExtra {
    vec4 uv01;         // uv of vertex 0 (xy) and 1 (zw)
    vec4 uv2;          // uv of vertex 2 (xy), its TEXCOORD_1 (zw)
    vec4 t0;
    vec4 t1;
    vec4 t2;
    uvec4 c01;         // colour of vertex 0 (rg, ba), vertex 1 (rg, ba)
    uvec4 c2;          // colour of vertex 2 (rg, ba)
    vec4 uv1_01;       // TEXCOORD_1 of vertex 0 (xy) and 1 (zw)
};

// Rust: GpuTextureView (48 bytes). An image with its sampler and transform.
struct GpuTextureView {
    uvec4 info;        // x first texel (in texture_data), y width, z height, w wrap s | wrap t << 2 | VIEW_* flags
    vec4 row0;         // KHR_texture_transform: s = dot(row0.xyz, (u, v, 1))
    vec4 row1;         //                        t = dot(row1.xyz, (u, v, 1))
};

// ---- Radiosity (src/radiosity, shaders/radiosity) ----
// Rust: GpuRadiosityElement (64 bytes). A receiving element: corner v0, edges
// e1 and e2, its area, the shooting patch it belongs to, its reflectance.
struct GpuRadiosityElement {
    vec3 v0;
    float area;
    vec3 e1;
    uint shooter;
    vec3 e2;
    uint pad;
    vec4 rho;
};

// Rust: GpuRadiosityShooter (48 bytes). A shooting patch: a triangle whose
// elements are first_element .. first_element + element_count - 1.
struct GpuRadiosityShooter {
    vec3 v0;
    float area;
    vec3 e1;
    uint first_element;
    vec3 e2;
    uint element_count;
};

// Rust: GpuRadiosityControl (64 bytes), the first RADIOSITY_CONTROL_ROWS rows
// of the state buffer: shooter, iterations, rays; the shot (rgb radiosity,
// luminance power); the unshot total; the shot total and the stop level (w).
#define RADIOSITY_NO_SHOOTER 0xffffffffu
#define RADIOSITY_CONTROL_ROWS 4u
#define RADIOSITY_STATE_ROWS 3u

#endif
