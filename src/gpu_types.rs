//! Every struct the GPU reads or writes. `#[repr(C)]`, `Pod`, vec4-sized rows,
//! explicit padding, a size assert beside each; mirrored in
//! `shaders/common/types.glsl` under the same names.

use bytemuck::{Pod, Zeroable};

/// Primitive reference: kind in the top 4 bits, index into its array below.
pub const PRIM_KIND_SHIFT: u32 = 28;
pub const PRIM_INDEX_MASK: u32 = (1 << PRIM_KIND_SHIFT) - 1;
pub const PRIM_TRIANGLE: u32 = 0;
pub const PRIM_SPHERE: u32 = 1;
pub const PRIM_SHAPE: u32 = 2;
/// Infinite planes: tested after the BVH, never inside it.
pub const PRIM_PLANE: u32 = 3;

/// Canonical analytic shapes (SHAPE_* in types.glsl; see shaders/common/shapes.glsl).
pub const SHAPE_ELLIPSOID: u32 = 0;
pub const SHAPE_BOX: u32 = 1;
pub const SHAPE_CYLINDER: u32 = 2;
pub const SHAPE_CONE: u32 = 3;
pub const SHAPE_DISK: u32 = 4;
pub const SHAPE_POLYGON: u32 = 5;
/// `GpuHit::prim` of a ray that hit nothing.
pub const NO_HIT: u32 = u32::MAX;

pub const LIGHT_POINT: u32 = 0;
pub const LIGHT_SPOT: u32 = 1;
pub const LIGHT_DIRECTIONAL: u32 = 2;

/// Builds a primitive reference.
pub const fn prim_ref(kind: u32, index: u32) -> u32 {
    (kind << PRIM_KIND_SHIFT) | (index & PRIM_INDEX_MASK)
}

/// A child entry of a [`GpuBvhNode`] with this bit set is a leaf: slots
/// `first .. first + count` of the leaf primitive array, with
/// `first = entry & LEAF_FIRST_MASK` and
/// `count = ((entry >> LEAF_COUNT_SHIFT) & LEAF_COUNT_MASK) + 1`. Without it the
/// entry is the index of an inner node.
pub const LEAF_BIT: u32 = 1 << 31;
pub const LEAF_COUNT_SHIFT: u32 = 24;
/// A leaf entry names at most LEAF_COUNT_MASK + 1 primitives.
pub const LEAF_COUNT_MASK: u32 = 0x7F;
pub const LEAF_FIRST_MASK: u32 = (1 << LEAF_COUNT_SHIFT) - 1;
/// The child entry of an unused child slot (its box is empty as well).
pub const EMPTY_CHILD: u32 = u32::MAX;
/// Children per BVH node.
pub const BVH_WIDTH: usize = 4;

/// Builds a leaf child entry (`count` in 1..=LEAF_COUNT_MASK + 1,
/// `first` <= LEAF_FIRST_MASK).
pub const fn leaf_entry(first: u32, count: u32) -> u32 {
    LEAF_BIT | ((count - 1) << LEAF_COUNT_SHIFT) | first
}

/// 4-wide BVH node (64 bytes, read as four `uvec4` rows). The child boxes are
/// quantised to 8 bits per plane against the node's own frame (Ylitie et al.
/// 2017): child `i`'s box on axis `a` is
/// `origin[a] + q * 2^exps[a]` for q = byte `i` of `q_lo[a]` / `q_hi[a]`,
/// rounded outwards when built, so it always contains the exact box. An
/// unused child has `q_lo` 255 and `q_hi` 0 on every axis, a box that the
/// direction-ordered slab test rejects for every ray.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuBvhNode {
    /// Row 0: the frame's origin and the per-axis scale exponents (i8 bits
    /// in bytes 0, 1, 2).
    pub origin: [f32; 3],
    pub exps: u32,
    /// Row 1: child entries (inner node index, [`leaf_entry`], or EMPTY_CHILD).
    pub child: [u32; 4],
    /// Rows 2-3: lo x, hi x, lo y, hi y, lo z, hi z; byte i is child i.
    pub q: [u32; 6],
    pub pad: [u32; 2],
}
const _: () = assert!(std::mem::size_of::<GpuBvhNode>() == 64);

impl GpuBvhNode {
    /// Scale exponent of `axis`.
    pub fn exp(&self, axis: usize) -> i32 {
        (self.exps >> (8 * axis)) as u8 as i8 as i32
    }

    /// Quantised lo and hi plane of `child` on `axis`.
    pub fn q(&self, child: usize, axis: usize) -> (u32, u32) {
        let byte = |w: u32| (w >> (8 * child)) & 0xFF;
        (byte(self.q[2 * axis]), byte(self.q[2 * axis + 1]))
    }

    /// The box of `child` as the node stores it (min, max), in f32 as the
    /// traversal's planes are; min > max for an unused child.
    pub fn child_box(&self, child: usize) -> ([f32; 3], [f32; 3]) {
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for a in 0..3 {
            let s = (self.exp(a) as f32).exp2();
            let (ql, qh) = self.q(child, a);
            lo[a] = self.origin[a] + ql as f32 * s;
            hi[a] = self.origin[a] + qh as f32 * s;
        }
        (lo, hi)
    }
}

/// One slot of the leaf primitive array, in BVH leaf order (48 bytes, three
/// `uvec4` rows): what traversal reads to test a primitive, so a leaf is one
/// contiguous run of memory. Triangles: `v0`, edges `e1`, `e2`; spheres: the
/// centre in `v0` and the radius in `e1[0]`; shapes: only the reference (their
/// transform lives in the shape array).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuLeafPrim {
    pub v0: [f32; 3],
    /// The primitive reference (kind << 28 | index).
    pub prim: u32,
    pub e1: [f32; 4],
    pub e2: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuLeafPrim>() == 48);

/// One placement of a mesh in a two-level BVH (128 bytes, eight `uvec4`
/// rows). The records sit in the node buffer right after the top-level
/// nodes, two node-sized slots each; a top-level leaf's `first` is its
/// record's node index, and the same index is a hit's `inst`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuInstance {
    /// World to object: rows of the 3 x 4 affine matrix.
    pub w2o: [[f32; 4]; 3],
    /// Object to world: rows of the 3 x 4 affine matrix.
    pub o2w: [[f32; 4]; 3],
    /// The bottom-level root entry, INSTANCE_* flags, the scene's mesh
    /// index and instance index (NO_HIT for the world geometry's record).
    pub info: [u32; 4],
    pub pad: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuInstance>() == 128);
const _: () = assert!(std::mem::size_of::<GpuInstance>() == 2 * std::mem::size_of::<GpuBvhNode>());
/// `GpuInstance::info[1]`: the world geometry, whose transform is the
/// identity (its hits need no transform, and have `inst` NO_INST).
pub const INSTANCE_IDENTITY: u32 = 1;
/// `GpuInstance::info[1]`: the transform mirrors (negative determinant).
pub const INSTANCE_MIRRORED: u32 = 2;
/// A hit's `inst` when it is not inside a placed mesh.
pub const NO_INST: u32 = u32::MAX;

/// Uniform grid header (64 bytes: rows 0-3 of the node binding; then the
/// cell table at `cells_base` and the references at `refs_base`, both word
/// offsets; src/accel/grid.rs).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuGridHeader {
    pub min: [f32; 3],
    pub cells_base: u32,
    pub cell: [f32; 3],
    pub refs_base: u32,
    pub inv_cell: [f32; 3],
    pub cell_count: u32,
    pub res: [u32; 3],
    pub pad: u32,
}
const _: () = assert!(std::mem::size_of::<GpuGridHeader>() == 64);

/// Octree node (32 bytes, two rows after a one-row header; src/accel/octree.rs):
/// its box, and info0 / info1 (inner: child mask / first child; leaf:
/// OCTREE_LEAF | count / word offset of its first reference).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuOctreeNode {
    pub min: [f32; 3],
    pub info0: u32,
    pub max: [f32; 3],
    pub info1: u32,
}
const _: () = assert!(std::mem::size_of::<GpuOctreeNode>() == 32);

/// kd-tree header (32 bytes, rows 0-1: the tree's box, the nodes' and the
/// references' word offsets; src/accel/kdtree.rs).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuKdHeader {
    pub min: [f32; 3],
    pub nodes_base: u32,
    pub max: [f32; 3],
    pub refs_base: u32,
}
const _: () = assert!(std::mem::size_of::<GpuKdHeader>() == 32);

/// kd-tree node (8 bytes): inner (split f32 bits, axis | right child << 2),
/// leaf (first reference's word offset, KD_LEAF | count << 2).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuKdNode {
    pub w0: u32,
    pub w1: u32,
}
const _: () = assert!(std::mem::size_of::<GpuKdNode>() == 8);

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuTriangle {
    pub v0: [f32; 3],
    pub material: u32,
    pub e1: [f32; 4],
    pub e2: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuTriangle>() == 48);

impl GpuTriangle {
    /// The corners as intersected: v0, v0 + e1, v0 + e2.
    pub fn corners(&self) -> [glam::Vec3; 3] {
        let v0 = glam::Vec3::from(self.v0);
        [
            v0,
            v0 + glam::Vec3::from_slice(&self.e1[..3]),
            v0 + glam::Vec3::from_slice(&self.e2[..3]),
        ]
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuTriNormals {
    pub n0: [f32; 4],
    pub n1: [f32; 4],
    pub n2: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuTriNormals>() == 48);

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuSphere {
    pub center: [f32; 3],
    pub radius: f32,
    pub material: u32,
    pub pad: [u32; 3],
}
const _: () = assert!(std::mem::size_of::<GpuSphere>() == 32);

/// An analytic primitive under an affine transform: the rows of its
/// world-to-object matrix, then kind, material, polygon vertex range, params.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuShape {
    pub w2o: [[f32; 4]; 3],
    /// SHAPE_*, material, first polygon vertex, polygon vertex count.
    pub info: [u32; 4],
    /// Disk: x = inner radius; polygon: y = 1 when convex.
    pub params: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuShape>() == 80);

/// An infinite plane dot(n, p) = d.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuPlane {
    pub normal_d: [f32; 4],
    /// x: material.
    pub info: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuPlane>() == 32);

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuMaterial {
    /// Linear rgb, a = alpha.
    pub base_color: [f32; 4],
    /// Linear rgb radiance (emissive factor x strength), w = normal map scale.
    pub emission: [f32; 4],
    /// metallic, roughness, ior, transmission.
    pub params: [f32; 4],
    /// x: double-sided (1) or not (0); y: procedural pattern (0 none, 1
    /// marble); z: its noise octaves; w: MATERIAL_* bits.
    pub flags: [u32; 4],
    /// rgb specular colour, w specular factor (KHR_materials_specular).
    pub specular: [f32; 4],
    /// rgb Beer-Lambert absorption coefficient per unit length inside a solid
    /// dielectric (0: clear); w alpha cutoff (negative: opaque).
    pub volume: [f32; 4],
    /// Texture view indices: base colour, metallic-roughness, normal,
    /// emissive (NO_TEXTURE: none).
    pub textures: [u32; 4],
    /// KHR_materials_clearcoat: f32 bits of the coat weight and roughness,
    /// then the views of its factor (red) and roughness (green) textures.
    pub coat: [u32; 4],
    /// KHR_materials_sheen: half2 (r, g), half2 (b, roughness), then the
    /// views of its colour (sRGB) and roughness (alpha) textures.
    pub sheen: [u32; 4],
    /// Texture views of KHR_materials_specular's strength (alpha) and colour
    /// (sRGB), KHR_materials_transmission's (red) and the clearcoat's normal
    /// texture.
    pub ext_textures: [u32; 4],
    /// KHR_materials_anisotropy: f32 bits of the strength, half2 (cos, sin)
    /// of the rotation, the view of its texture; then f32 bits of the
    /// clearcoat normal texture's scale.
    pub aniso: [u32; 4],
    /// KHR_materials_iridescence: half2 (factor, film ior), half2 (thickness
    /// min, max) in nm, the views of its factor (red) and thickness (green)
    /// textures.
    pub irid: [u32; 4],
    /// KHR_materials_diffuse_transmission: half2 (factor, r), half2 (g, b)
    /// of the colour, the views of its factor (alpha) and colour (sRGB)
    /// textures.
    pub dtrans: [u32; 4],
    /// The medium inside a scattering solid (Material::scatters_inside;
    /// its extinction is `volume`'s rgb): half2 (albedo r, g), half2
    /// (albedo b, Henyey-Greenstein g); zw unused. All 0: it only absorbs.
    pub medium: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuMaterial>() == 224);

/// GpuFrame.counts.w: camera-ray hits record AOVs (types.glsl: FRAME_AOV).
pub const FRAME_AOV: u32 = 1;
/// vec4 rows of the AOV buffer per batch pixel (types.glsl: AOV_ROWS), each
/// summed over samples: (albedo rgb, distance), (shading normal, guide hits),
/// (luminance, luminance squared, emitter hits, 0).
pub const AOV_ROWS: u32 = 3;
/// GpuFrame.counts.w: one ray per pixel at every depth (the path tracer: one
/// path per pixel per sample pass; Whitted has that at depth 0 only), so a
/// shade pass's radiance adds need no atomics (types.glsl: FRAME_ONE_PATH).
pub const FRAME_ONE_PATH: u32 = 2;
/// GpuFrame.counts.w: each hit makes at most one shadow ray, so a shadow pass
/// whose shade pass had one ray per pixel has one shadow ray per pixel too
/// (types.glsl: FRAME_ONE_LIGHT_SAMPLE).
pub const FRAME_ONE_LIGHT_SAMPLE: u32 = 4;
/// GpuFrame.counts.w: adaptive sampling; only the pixels the adaptive pass
/// lists take the next sample (types.glsl: FRAME_ADAPTIVE).
pub const FRAME_ADAPTIVE: u32 = 8;
/// GpuFrame.counts.w: the guide pass of upscaling, first-hit AOVs and visible
/// emission only (types.glsl: FRAME_GUIDE_ONLY).
pub const FRAME_GUIDE_ONLY: u32 = 16;

/// GpuFrame.counts.w: the radiosity integrator shows each element's own
/// radiosity (`--radiosity-flat`) instead of the Gouraud-interpolated vertex
/// values (types.glsl: FRAME_RADIOSITY_FLAT).
pub const FRAME_RADIOSITY_FLAT: u32 = 32;

/// GpuMaterial.flags.w: a thin-walled transmissive surface (no refraction).
pub const MATERIAL_THIN: u32 = 1;
/// KHR_materials_unlit (types.glsl: MATERIAL_UNLIT).
pub const MATERIAL_UNLIT: u32 = 2;
/// glTF alphaMode BLEND (types.glsl: MATERIAL_BLEND).
pub const MATERIAL_BLEND: u32 = 4;
/// KHR_materials_anisotropy: GpuMaterial.aniso holds a strength above 0
/// (types.glsl: MATERIAL_ANISOTROPIC).
pub const MATERIAL_ANISOTROPIC: u32 = 8;
/// KHR_materials_iridescence: GpuMaterial.irid holds a factor above 0
/// (types.glsl: MATERIAL_IRIDESCENT).
pub const MATERIAL_IRIDESCENT: u32 = 16;
/// GpuMaterial.textures: no texture bound to this slot.
pub const NO_TEXTURE: u32 = u32::MAX;

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuLight {
    /// xyz position; w = range (0: unlimited).
    pub position: [f32; 4],
    /// xyz unit direction the light travels; w = cos of the outer cone angle.
    pub direction: [f32; 4],
    /// rgb W/sr (point, spot) or W/m^2 (directional); w = cos of the inner cone angle.
    pub intensity: [f32; 4],
    /// x: LIGHT_*.
    pub kind: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuLight>() == 64);

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuEmitter {
    /// Primitive reference of the emissive triangle or sphere.
    pub prim: u32,
    /// Inclusive prefix sum of `pdf` (the last one is 1).
    pub cdf: f32,
    pub area: f32,
    /// Probability of picking this emitter (proportional to its power).
    pub pdf: f32,
}
const _: () = assert!(std::mem::size_of::<GpuEmitter>() == 16);

/// Per-frame constants (std140 uniform).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuFrame {
    pub eye: [f32; 4],
    /// w: tan of the vertical half-angle.
    pub towards: [f32; 4],
    /// w: aspect (width / height).
    pub right: [f32; 4],
    /// w: orthographic half height (0: perspective).
    pub up: [f32; 4],
    /// width, height, spp, seed.
    pub film: [u32; 4],
    /// lights, emitters, planes, flags.
    pub counts: [u32; 4],
    /// Radiance of rays that miss (rgb); w: the per-sample radiance clamp
    /// (`--clamp`; 0: off).
    pub background: [f32; 4],
    /// x: lens radius (0: pinhole); y: focus distance; z: total emitter
    /// power (luminance x area x sides); w: adaptive sampling's
    /// relative-error threshold (with FRAME_ADAPTIVE).
    pub lens: [f32; 4],
    /// Environment map width, height, 1 when there is one, unused.
    pub env: [u32; 4],
    /// Device addresses (low, high words; bindings.glsl: TRIANGLE ...) of
    /// the triangles and their normals,
    pub geom_addr: [u32; 4],
    /// of the materials and the triangle extras (uvs, tangents, colours),
    pub shade_addr: [u32; 4],
    /// of the texture views and texels, and of the GGX albedo tables,
    pub texture_addr: [u32; 4],
    /// of the environment map's data (0 without one; zw unused),
    pub env_addr: [u32; 4],
    /// of the radiosity display's map and values (0 without one).
    pub radiosity_addr: [u32; 4],
    /// The fog (SCENE_HAS_FOG): extinction per unit (rgb), w the
    /// Henyey-Greenstein g.
    pub fog: [f32; 4],
    /// The fog's single-scattering albedo (rgb); w the majorant, the bound
    /// on its extinction in any channel anywhere (Fog::majorant).
    pub fog_albedo: [f32; 4],
    /// The box the fog fills: min corner (w 1 when bounded, 0: all of
    /// space) and max corner.
    pub fog_min: [f32; 4],
    pub fog_max: [f32; 4],
    /// Caustic photons (SCENE_HAS_CAUSTICS, shaders/common/photons.glsl):
    /// the device addresses of the photon records and of the hash grid's
    /// cell heads,
    pub photon_addr: [u32; 4],
    /// the photons traced per sample pass, the records held, the hash
    /// mask (heads - 1), 0;
    pub photon_counts: [u32; 4],
    /// x: the first pass's squared gather radius; y: the lights' photon
    /// power W (GpuScene::photon_power); zw unused.
    pub photon: [f32; 4],
    /// The scene's bounding sphere (centre, radius): where directional
    /// lights' photons start.
    pub scene_sphere: [f32; 4],
    /// The fog's density grid (SCENE_HAS_FOG_GRID): its values' device
    /// address (low, high words; zw unused),
    pub fog_grid_addr: [u32; 4],
    /// and its cells along x, y and z (w unused).
    pub fog_grid_size: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuFrame>() == 384);

/// Push constants of every pass.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuPush {
    pub sample_index: u32,
    pub first_row: u32,
    pub rows: u32,
    /// Element count of 1-D passes; the mode of the wavefront args pass.
    pub count: u32,
    /// Wavefront: the depth being traced (its outputs go to pair depth % 2).
    pub depth: u32,
    /// Ray tree depth limit (1: camera rays only).
    pub max_depth: u32,
    /// Wavefront: items per ray queue.
    pub capacity: u32,
    /// Wavefront: items in the shadow queue.
    pub shadow_capacity: u32,
}
const _: () = assert!(std::mem::size_of::<GpuPush>() == 32);

/// Push constants of the denoise passes (shaders/denoise/denoise.glsl:
/// DenoisePush; the same size as GpuPush, the layout's push range).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuDenoisePush {
    pub width: u32,
    pub height: u32,
    /// À-trous tap spacing in pixels.
    pub step: u32,
    pub pad: u32,
    pub sigma_luminance: f32,
    pub sigma_normal: f32,
    pub sigma_depth: f32,
    /// This level's factor on sigma_luminance.
    pub level_scale: f32,
}
const _: () = assert!(std::mem::size_of::<GpuDenoisePush>() == std::mem::size_of::<GpuPush>());

/// Push constants of the neural denoiser's passes
/// (shaders/denoise/neural.glsl: NeuralPush): the sizes, and the device
/// addresses of the layer's tensors and weights, which the shaders read
/// through buffer references (on lavapipe a gather, where a storage-buffer
/// load at a per-lane index is a bounds-checked branch per lane).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuNeuralPush {
    /// The output's width | height << 16.
    pub size: u32,
    /// The source tensor's width | height << 16.
    pub src_size: u32,
    /// Convolution: the source's channels; pool: the channels.
    pub src_channels: u32,
    /// Convolution: the chunk's first source channel.
    pub src_first: u32,
    /// Convolution: the block's first output channel.
    pub out_first: u32,
    /// Convolution: output channels | flags << 16 (NEURAL_UPSAMPLE, ..).
    pub out_flags: u32,
    /// Convolution: the chunk's first weight, in floats.
    pub weight_offset: u32,
    pub pad: u32,
    /// Device addresses: the tensor read, the output pass's features, the
    /// tensor written, the weights (0: unused).
    pub addr_src: [u32; 2],
    pub addr_aux: [u32; 2],
    pub addr_out: [u32; 2],
    pub addr_weights: [u32; 2],
}
/// GpuNeuralPush flags (neural.glsl: NN_UPSAMPLE, NN_FIRST, NN_RELU).
pub const NEURAL_UPSAMPLE: u32 = 1;
pub const NEURAL_FIRST: u32 = 2;
pub const NEURAL_RELU: u32 = 4;
const _: () = assert!(std::mem::size_of::<GpuNeuralPush>() == 64);

/// Push constants of the upscale pass (shaders/upscale.comp: UpscalePush;
/// the same size as GpuPush).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuUpscalePush {
    /// The low-resolution render's size.
    pub low_width: u32,
    pub low_height: u32,
    /// The output's size (factor times the low one).
    pub width: u32,
    pub height: u32,
    pub factor: u32,
    pub pad: u32,
    /// Normal weight: max(0, n_p . n_q)^sigma_normal.
    pub sigma_normal: f32,
    /// Depth weight: exp(-|z_p - z_q| / (sigma_depth z_p)).
    pub sigma_depth: f32,
}
const _: () = assert!(std::mem::size_of::<GpuUpscalePush>() == std::mem::size_of::<GpuPush>());

/// Ray kinds of the ray tree (RAY_* in types.glsl).
pub const RAY_PRIMARY: u32 = 0;
pub const RAY_REFLECT: u32 = 1;
pub const RAY_REFRACT: u32 = 2;
/// Deepest ray tree either architecture traces.
pub const MAX_DEPTH_LIMIT: u32 = 16;

/// A ray of the ray tree in a wavefront queue (stored SoA, one vec4 row per
/// line below). `id` is its path: 1 for the camera ray, 2 id + 0 / 1 for the
/// reflected / refracted child.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct RayWorkItem {
    pub origin: [f32; 3],
    pub pixel: u32,
    pub dir: [f32; 3],
    pub id: u32,
    pub throughput: [f32; 3],
    /// Solid-angle pdf `dir` was sampled with (0: camera ray or delta lobe).
    pub pdf: f32,
}
const _: () = assert!(std::mem::size_of::<RayWorkItem>() == 48);

/// An occlusion test in the shadow queue and what it adds when unoccluded.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct ShadowRayWorkItem {
    pub origin: [f32; 3],
    pub pixel: u32,
    pub dir: [f32; 3],
    pub tmax: f32,
    pub contribution: [f32; 3],
    pub pad: u32,
}
const _: () = assert!(std::mem::size_of::<ShadowRayWorkItem>() == 48);

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuRay {
    pub origin: [f32; 3],
    pub tmin: f32,
    pub dir: [f32; 3],
    pub tmax: f32,
}
const _: () = assert!(std::mem::size_of::<GpuRay>() == 32);

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuHit {
    pub t: f32,
    pub prim: u32,
    pub u: f32,
    pub v: f32,
    /// The instance record's node index (two-level BVH), or NO_INST.
    pub inst: u32,
}
const _: () = assert!(std::mem::size_of::<GpuHit>() == 20);

/// Slots of the stats buffer (`STAT_*` in types.glsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq, Eq)]
pub struct GpuStats {
    pub stack_overflows: u32,
    pub primary_rays: u32,
    pub shadow_rays: u32,
    pub nan_samples: u32,
    pub reflect_rays: u32,
    pub refract_rays: u32,
    pub queue_overflows: u32,
    pub ray_stack_overflows: u32,
    /// Pixels that took this pass's sample (adaptive sampling's live list).
    pub live_pixels: u32,
    /// Caustic photons stored this pass, with those past the records'
    /// capacity (lost).
    pub photons: u32,
    /// Batch pixels the megakernel's persistent lanes took this pass (the
    /// batch's pixels, plus one for each lane that found none left).
    pub next_pixels: u32,
    pub pad: u32,
}
const _: () = assert!(std::mem::size_of::<GpuStats>() == 48);

/// One query of `shaders/probe/bsdf.comp` (the BSDF tests): wo and wi in the
/// local shading frame, three random numbers and the side, then the kernel's
/// answers.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuBsdfProbe {
    /// wo (z > 0), random number 0.
    pub wo_u0: [f32; 4],
    /// wi to evaluate, random number 1.
    pub wi_u1: [f32; 4],
    /// x: random number 2; y: 1 on the front side, 0 on the back.
    pub u2_front: [f32; 4],
    /// Out: f(wo, wi) of the non-delta lobes (no cosine), their pdf.
    pub f_pdf: [f32; 4],
    /// Out: the sampled wi and its pdf (0: delta lobe, -1: no sample).
    pub sample_wi_pdf: [f32; 4],
    /// Out: f |cos| / pdf of the sample; w = 1 when it went through.
    pub sample_weight: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuBsdfProbe>() == 96);

/// Texture coordinates (TEXCOORD_0) and tangents (xyz, w = bitangent sign;
/// zero when none) at a triangle's three vertices; uploaded for textured
/// scenes only.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuTriExtra {
    pub uv01: [f32; 4],
    pub uv2: [f32; 4],
    pub t0: [f32; 4],
    pub t1: [f32; 4],
    pub t2: [f32; 4],
    /// Vertex colours as unorm16 pairs: c01 = (c0.rg, c0.ba, c1.rg, c1.ba),
    /// c2 = (c2.rg, c2.ba, 0, 0).
    pub c01: [u32; 4],
    pub c2: [u32; 4],
    /// TEXCOORD_1 of vertices 0 and 1 (vertex 2's is in uv2[2..4]).
    pub uv1_01: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuTriExtra>() == 128);

/// An image with its sampler and KHR_texture_transform (textures.glsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuTextureView {
    /// First texel, width, height, wrap s | wrap t << 2 | VIEW_* flags.
    pub info: [u32; 4],
    /// s = dot(row0.xyz, (u, v, 1)), t = dot(row1.xyz, (u, v, 1)).
    pub row0: [f32; 4],
    pub row1: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuTextureView>() == 48);

/// GpuTextureView.info.w flags (textures.glsl).
pub const VIEW_NEAREST: u32 = 16;
pub const VIEW_SRGB: u32 = 32;
/// The view samples TEXCOORD_1 (glTF textureInfo.texCoord 1).
pub const VIEW_UV1: u32 = 64;

/// One radiosity element (src/radiosity: a receiving patch): a triangle of
/// the subdivided mesh, its area, the shooting patch it belongs to and its
/// diffuse reflectance.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuRadiosityElement {
    pub v0: [f32; 3],
    pub area: f32,
    pub e1: [f32; 3],
    pub shooter: u32,
    pub e2: [f32; 3],
    pub pad: u32,
    pub rho: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuRadiosityElement>() == 64);

/// One shooting patch: a triangle made of `element_count` elements stored
/// from `first_element` on.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuRadiosityShooter {
    pub v0: [f32; 3],
    pub area: f32,
    pub e1: [f32; 3],
    pub first_element: u32,
    pub e2: [f32; 3],
    pub element_count: u32,
}
const _: () = assert!(std::mem::size_of::<GpuRadiosityShooter>() == 48);

/// The solver's control block, the first rows of the radiosity state buffer
/// (shaders/radiosity): which patch shoots next and what, the totals the
/// select pass found, and the stop level the host set.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct GpuRadiosityControl {
    /// The shooter of the current iteration (RADIOSITY_NO_SHOOTER: none).
    pub shooter: u32,
    /// Iterations shot so far.
    pub iterations: u32,
    /// Visibility rays per receiver and shooter (a square: m x m strata).
    pub rays: u32,
    pub pad: u32,
    /// The shooter's unshot radiosity (rgb) and its unshot power (luminance).
    pub shot: [f32; 4],
    /// Unshot power over all elements when the shooter was picked (rgb, luminance).
    pub unshot: [f32; 4],
    /// Power shot so far (rgb), and in w the unshot luminance power below
    /// which the select pass picks no shooter.
    pub shot_total: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuRadiosityControl>() == 64);

/// `GpuRadiosityControl::shooter` when nothing is left to shoot.
pub const RADIOSITY_NO_SHOOTER: u32 = u32::MAX;
/// vec4 rows per element in the radiosity state buffer, after the control
/// block: radiosity B (rgb), unshot radiosity (rgb), received irradiance (rgb).
pub const RADIOSITY_STATE_ROWS: u32 = 3;
/// vec4 rows the control block takes at the start of the state buffer.
pub const RADIOSITY_CONTROL_ROWS: u32 = 4;
