//! Rust and GLSL agree on every byte that crosses to the device, read from
//! the compiled kernels' SPIR-V (tier 1: no device needed): each mirrored
//! struct's field offsets (not only its size), each descriptor binding's
//! number, block and type, each specialization constant's id, and the
//! `#define` constants of `types.glsl` that name Rust constants.

use std::collections::HashMap;
use std::mem::offset_of;
use vkwave::accel::{kdtree, octree, AccelKind};
use vkwave::gpu_types::*;
use vkwave::render::bindings::LayoutKind;
use vkwave::render::{Kernel, SPEC_CONSTANTS};

/// What the tests read from one SPIR-V module.
#[derive(Default)]
struct Reflection {
    names: HashMap<u32, String>,
    member_names: HashMap<(u32, u32), String>,
    member_offsets: HashMap<(u32, u32), u32>,
    bindings: HashMap<u32, u32>,
    sets: HashMap<u32, u32>,
    spec_ids: HashMap<u32, u32>,
    /// variable id -> (pointer type id, storage class)
    variables: HashMap<u32, (u32, u32)>,
    /// pointer type id -> pointee type id
    pointers: HashMap<u32, u32>,
    /// image type id -> (Dim, Sampled)
    images: HashMap<u32, (u32, u32)>,
}

impl Reflection {
    /// The name the layout gives binding variable `var` (its block's, or
    /// for a texel buffer the variable's own) and its descriptor type, from
    /// its storage class (Uniform 2, StorageBuffer 12, UniformConstant 0
    /// with an image of Dim Buffer: Sampled 1 a uniform, 2 a storage texel
    /// buffer).
    fn descriptor(&self, var: u32) -> (&str, ash::vk::DescriptorType) {
        use ash::vk::DescriptorType as T;
        let (ptr, class) = self.variables[&var];
        let pointee = self.pointers[&ptr];
        match class {
            2 => (&self.names[&pointee], T::UNIFORM_BUFFER),
            12 => (&self.names[&pointee], T::STORAGE_BUFFER),
            0 => match self.images.get(&pointee) {
                Some(&(5, 1)) => (&self.names[&var], T::UNIFORM_TEXEL_BUFFER),
                Some(&(5, 2)) => (&self.names[&var], T::STORAGE_TEXEL_BUFFER),
                other => panic!("binding variable {var}: image {other:?} is not a texel buffer"),
            },
            _ => panic!("binding variable {var}: storage class {class}"),
        }
    }
}

fn literal_string(words: &[u32]) -> String {
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

fn reflect(spirv: &[u8]) -> Reflection {
    let words: Vec<u32> = spirv
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(words[0], 0x0723_0203, "SPIR-V magic");
    let mut r = Reflection::default();
    let mut i = 5;
    while i < words.len() {
        let count = (words[i] >> 16) as usize;
        let op = words[i] & 0xffff;
        assert!(count > 0 && i + count <= words.len(), "malformed SPIR-V");
        let a = &words[i + 1..i + count];
        match op {
            // OpName, OpMemberName
            5 => {
                r.names.insert(a[0], literal_string(&a[1..]));
            }
            6 => {
                r.member_names.insert((a[0], a[1]), literal_string(&a[2..]));
            }
            // OpDecorate: SpecId 1, Binding 33, DescriptorSet 34
            71 => match a[1] {
                1 => {
                    r.spec_ids.insert(a[0], a[2]);
                }
                33 => {
                    r.bindings.insert(a[0], a[2]);
                }
                34 => {
                    r.sets.insert(a[0], a[2]);
                }
                _ => {}
            },
            // OpMemberDecorate: Offset 35
            72 if a[2] == 35 => {
                r.member_offsets.insert((a[0], a[1]), a[3]);
            }
            // OpTypeImage: result, sampled type, Dim, Depth, Arrayed, MS, Sampled
            25 => {
                r.images.insert(a[0], (a[2], a[6]));
            }
            // OpTypePointer
            32 => {
                r.pointers.insert(a[0], a[2]);
            }
            // OpVariable
            59 => {
                r.variables.insert(a[1], (a[0], a[2]));
            }
            _ => {}
        }
        i += count;
    }
    r
}

fn every_kernel() -> Vec<(Kernel, Reflection)> {
    Kernel::ALL
        .iter()
        .map(|&k| (k, reflect(k.spirv())))
        .collect()
}

/// The member offsets of every struct type named `name` that has them
/// (the buffer-layout copies), by member name.
fn offsets_of(r: &Reflection, name: &str) -> Vec<HashMap<String, u32>> {
    r.names
        .iter()
        .filter(|(_, n)| n.as_str() == name)
        .map(|(&id, _)| {
            r.member_offsets
                .iter()
                .filter(|((t, _), _)| *t == id)
                .map(|(&(t, m), &off)| {
                    let member = r.member_names.get(&(t, m)).cloned().unwrap_or_default();
                    (member, off)
                })
                .collect::<HashMap<_, _>>()
        })
        .filter(|m| !m.is_empty())
        .collect()
}

macro_rules! fields {
    ($t:ty { $($glsl:ident : $rust:ident $(+ $extra:literal)?),* $(,)? }) => {
        (
            stringify!($t),
            std::mem::size_of::<$t>(),
            vec![$((stringify!($glsl), offset_of!($t, $rust) $(+ $extra)?)),*],
        )
    };
}

#[test]
fn struct_field_offsets_agree_with_the_shaders() {
    let structs = vec![
        fields!(GpuNeuralPush {
            size: size,
            src_size: src_size,
            src_channels: src_channels,
            src_first: src_first,
            out_first: out_first,
            out_flags: out_flags,
            weight_offset: weight_offset,
            pad: pad,
            addr_src: addr_src,
            addr_aux: addr_aux,
            addr_out: addr_out,
            addr_weights: addr_weights,
        }),
        fields!(GpuTriangle {
            v0: v0,
            material: material,
            e1: e1,
            e2: e2
        }),
        fields!(GpuTriNormals {
            n0: n0,
            n1: n1,
            n2: n2
        }),
        fields!(GpuSphere {
            center: center,
            radius: radius,
            material: material,
            pad0: pad,
            pad1: pad + 4,
            pad2: pad + 8
        }),
        fields!(GpuShape {
            w2o0: w2o,
            w2o1: w2o + 16,
            w2o2: w2o + 32,
            info: info,
            params: params
        }),
        fields!(GpuPlane {
            normal_d: normal_d,
            info: info
        }),
        fields!(GpuMaterial {
            base_color: base_color,
            emission: emission,
            params: params,
            flags: flags,
            specular: specular,
            volume: volume,
            textures: textures,
            coat: coat,
            sheen: sheen,
            ext_textures: ext_textures,
            aniso: aniso,
            irid: irid,
            dtrans: dtrans,
            medium: medium,
        }),
        fields!(GpuLight {
            position: position,
            direction: direction,
            intensity: intensity,
            kind: kind
        }),
        fields!(GpuEmitter {
            prim: prim,
            cdf: cdf,
            area: area,
            pdf: pdf
        }),
        fields!(GpuFrame {
            eye: eye,
            towards: towards,
            right: right,
            up: up,
            film: film,
            counts: counts,
            background: background,
            lens: lens,
            env: env,
            geom_addr: geom_addr,
            shade_addr: shade_addr,
            texture_addr: texture_addr,
            env_addr: env_addr,
            radiosity_addr: radiosity_addr,
            fog: fog,
            fog_albedo: fog_albedo,
            fog_min: fog_min,
            fog_max: fog_max,
            photon_addr: photon_addr,
            photon_counts: photon_counts,
            photon: photon,
            scene_sphere: scene_sphere,
            fog_grid_addr: fog_grid_addr,
            fog_grid_size: fog_grid_size,
        }),
        fields!(GpuPush {
            sample_index: sample_index,
            first_row: first_row,
            rows: rows,
            count: count,
            depth: depth,
            max_depth: max_depth,
            capacity: capacity,
            shadow_capacity: shadow_capacity,
        }),
        fields!(GpuRay {
            origin: origin,
            tmin: tmin,
            dir: dir,
            tmax: tmax
        }),
        fields!(GpuHit {
            t: t,
            prim: prim,
            u: u,
            v: v,
            inst: inst
        }),
        fields!(GpuTriExtra {
            uv01: uv01,
            uv2: uv2,
            t0: t0,
            t1: t1,
            t2: t2,
            c01: c01,
            c2: c2,
            uv1_01: uv1_01,
        }),
        fields!(GpuRadiosityElement {
            v0: v0,
            area: area,
            e1: e1,
            shooter: shooter,
            e2: e2,
            pad: pad,
            rho: rho,
        }),
        fields!(GpuRadiosityShooter {
            v0: v0,
            area: area,
            e1: e1,
            first_element: first_element,
            e2: e2,
            element_count: element_count,
        }),
    ];
    let kernels = every_kernel();
    for (name, size, rust) in structs {
        let layouts: Vec<(Kernel, HashMap<String, u32>)> = kernels
            .iter()
            .flat_map(|(k, r)| offsets_of(r, name).into_iter().map(move |m| (*k, m)))
            .collect();
        assert!(
            !layouts.is_empty(),
            "{name}: no kernel lays it out in a buffer (nothing to check against)"
        );
        for (kernel, glsl) in &layouts {
            assert_eq!(
                glsl.len(),
                rust.len(),
                "{name} in {}: GLSL members {glsl:?}, Rust fields {rust:?}",
                kernel.name()
            );
            for &(field, offset) in &rust {
                let got = glsl.get(field).unwrap_or_else(|| {
                    panic!(
                        "{name}.{field}: no such member in {} ({glsl:?})",
                        kernel.name()
                    )
                });
                assert_eq!(
                    *got as usize,
                    offset,
                    "{name}.{field}: offset {got} in GLSL ({}), {offset} in Rust",
                    kernel.name()
                );
            }
            assert!(
                glsl.values().all(|&o| (o as usize) < size),
                "{name}: a GLSL member lies past the Rust size {size}"
            );
        }
    }
}

#[test]
fn descriptor_bindings_agree_with_the_shaders() {
    // Every kernel's bindings against its own layout (the renderer's, the
    // denoiser's or the upscaler's): number, block name and type.
    let mut seen = std::collections::HashSet::new();
    for (kernel, r) in every_kernel() {
        let kind = kernel.layout();
        let table = kind.bindings();
        for (&var, &number) in &r.bindings {
            assert_eq!(r.sets.get(&var), Some(&0), "{}: set 0 only", kernel.name());
            let (block, want) = r.descriptor(var);
            let &(_, ty, name) = table
                .iter()
                .find(|(n, _, _)| *n == number)
                .unwrap_or_else(|| {
                    panic!(
                        "{}: binding {number} ({block}) is not in the {kind:?} layout (render/bindings.rs)",
                        kernel.name()
                    )
                });
            assert_eq!(
                block,
                name,
                "{}: binding {number} is {block} in GLSL, {name} in the {kind:?} layout",
                kernel.name()
            );
            assert_eq!(ty, want, "{}: {block}'s descriptor type", kernel.name());
            seen.insert((kind, number));
        }
    }
    for kind in LayoutKind::ALL {
        for (number, _, name) in kind.bindings() {
            assert!(
                seen.contains(&(kind, number)),
                "{kind:?} binding {number} ({name}): no kernel reads it"
            );
        }
    }
}

/// Each pipeline's layout holds only the bindings its SPIR-V declares
/// (vk::spirv::buffer_bindings, against this file's own reflection): the
/// most storage buffers one kernel binds is what a device must allow per
/// stage (render::required_storage_buffers). It was 31 for every kernel
/// when each bound the whole layout, 19 before the environment map, the
/// GGX tables and the radiosity display went to device addresses; 16 is
/// maxPerStageDescriptorStorageBuffers' minimum, what every device allows.
#[test]
fn each_kernel_binds_only_its_own_buffers() {
    let mut most = (0, "");
    for (kernel, r) in every_kernel() {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(kernel.spirv())).unwrap();
        let got = vkwave::vk::spirv::buffer_bindings(&words).unwrap();
        let mut want: Vec<(u32, ash::vk::DescriptorType)> = r
            .bindings
            .iter()
            .map(|(&var, &number)| (number, r.descriptor(var).1))
            .collect();
        want.sort_by_key(|&(n, _)| n);
        assert_eq!(got, want, "{}", kernel.name());
        let storage = got
            .iter()
            .filter(|(_, t)| *t == ash::vk::DescriptorType::STORAGE_BUFFER)
            .count();
        if storage > most.0 {
            most = (storage, kernel.name());
        }
    }
    assert_eq!(
        most.0 as u32,
        vkwave::render::required_storage_buffers(),
        "the device check asks for what the largest kernel binds ({})",
        most.1
    );
    assert!(
        most.0 <= 16,
        "{} binds {} storage buffers: more than the 16 that every Vulkan device allows per stage",
        most.1,
        most.0
    );
}

#[test]
fn specialization_constants_agree_with_the_shaders() {
    let mut checked = 0;
    for (kernel, r) in every_kernel() {
        for (&id, &spec) in &r.spec_ids {
            let name = &r.names[&id];
            let at = SPEC_CONSTANTS
                .iter()
                .position(|n| n == name)
                .unwrap_or_else(|| panic!("{}: {name} is not in SPEC_CONSTANTS", kernel.name()));
            assert_eq!(
                at as u32,
                spec,
                "{}: {name} has constant_id {spec} in GLSL, {at} in Rust",
                kernel.name()
            );
            checked += 1;
        }
    }
    assert!(checked >= SPEC_CONSTANTS.len());
    assert_eq!(
        vkwave::render::SceneFeatures::default().constants().len(),
        SPEC_CONSTANTS.len()
    );
}

/// Every kernel freezes (vk::spirv::freeze_specialization: the pipelines
/// are made from the frozen module, with no specialization info): no spec
/// constant or SpecId is left, the function bodies are the same words, and
/// a constant of the globals takes the value given (or its default).
#[test]
fn every_kernel_freezes_its_specialization() {
    use vkwave::render::SceneFeatures;
    const SPEC_OPS: [u32; 5] = [48, 49, 50, 51, 52];
    let bodies = |w: &[u32]| {
        let mut i = 5;
        while i < w.len() && w[i] & 0xffff != 54 {
            i += (w[i] >> 16) as usize;
        }
        w[i..].to_vec()
    };
    let plain = SceneFeatures::default().constants();
    let path = SceneFeatures {
        path: true,
        spheres: false,
        shapes: false,
        materials: vkwave::render::MaterialFeatures(5),
        shadow_slots: 8,
        ..SceneFeatures::default()
    }
    .constants();
    for kernel in Kernel::ALL {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(kernel.spirv())).unwrap();
        let r = reflect(kernel.spirv());
        for values in [&[][..], &plain[..], &path[..]] {
            let frozen = vkwave::vk::spirv::freeze_specialization(&words, values)
                .unwrap_or_else(|e| panic!("{}: {e}", kernel.name()));
            assert_eq!(bodies(&frozen), bodies(&words), "{}", kernel.name());
            let mut i = 5;
            while i < frozen.len() && frozen[i] & 0xffff != 54 {
                let (op, n) = (frozen[i] & 0xffff, (frozen[i] >> 16) as usize);
                assert!(
                    !SPEC_OPS.contains(&op),
                    "{}: opcode {op} left",
                    kernel.name()
                );
                assert!(
                    !(op == 71 && frozen[i + 2] == 1),
                    "{}: a SpecId decoration left",
                    kernel.name()
                );
                // A frozen bool constant: its value is the one asked for.
                if (op == 41 || op == 42) && r.spec_ids.contains_key(&frozen[i + 2]) {
                    let id = r.spec_ids[&frozen[i + 2]] as usize;
                    if let Some(&v) = values.get(id) {
                        assert_eq!(
                            op == 41,
                            v != 0,
                            "{}: {}",
                            kernel.name(),
                            SPEC_CONSTANTS[id]
                        );
                    }
                }
                i += n;
            }
        }
    }
}

/// A kernel's frozen module leaves out the constants its code does not
/// read, so variants that differ only in those are the same words and
/// share one pipeline (Renderer::ensure): the wavefront's shade kernel
/// traces no ray, so the structure and the shadow slots are not in it; its
/// generate kernel reads no scene feature at all. What a kernel does read
/// still makes a module of its own.
#[test]
fn variants_that_differ_in_what_a_kernel_does_not_read_are_one_module() {
    use vkwave::accel::AccelKind;
    use vkwave::render::{frozen_module, MaterialFeatures, SceneFeatures};
    let base = SceneFeatures {
        path: true,
        shapes: true,
        ..SceneFeatures::default()
    };
    let other_structure = SceneFeatures {
        accel: AccelKind::Kdtree,
        shadow_slots: 8,
        ..base
    };
    let whitted_lambert = SceneFeatures {
        path: false,
        fog: true,
        materials: MaterialFeatures(0),
        ..other_structure
    };
    let whitted = SceneFeatures {
        path: false,
        ..base
    };
    let no_shapes = SceneFeatures {
        shapes: false,
        ..base
    };
    // (kernel, the variant against `base`, whether the two are one module)
    let cases = [
        (Kernel::WfShade, other_structure, true),
        (Kernel::WfExtend, other_structure, false),
        (Kernel::Megakernel, other_structure, false),
        (Kernel::WfGenerate, whitted_lambert, true),
        (Kernel::WfShadow, whitted, true),
        (Kernel::WfShade, whitted, false),
        (Kernel::WfShadow, no_shapes, false),
    ];
    for (kernel, other, same) in cases {
        let a = frozen_module(kernel, base).unwrap();
        let b = frozen_module(kernel, other).unwrap();
        assert_eq!(a == b, same, "{}: {base} against {other}", kernel.name());
    }
}

/// Every kernel's workgroup is within what Vulkan guarantees on every
/// device (maxComputeWorkGroupSize 128 x 128 x 64, 128 invocations, 16 KiB
/// of shared memory), so none needs a fallback; the pipelines check the
/// device's own limits too (DeviceInfo::check_workgroup). Radiosity's
/// select pass ran 256 invocations before.
#[test]
fn every_workgroup_fits_the_limits_every_device_has() {
    let mut shared = 0;
    for kernel in Kernel::ALL {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(kernel.spirv())).unwrap();
        let frozen = vkwave::vk::spirv::freeze_specialization(&words, &[]).unwrap();
        let needs = vkwave::vk::spirv::workgroup_needs(&frozen).unwrap_or_else(|| {
            panic!(
                "{}: no LocalSize or an unsized shared variable",
                kernel.name()
            )
        });
        let [x, y, z] = needs.size;
        // What dispatches and limit checks count groups in.
        assert_eq!(kernel.local_size_x(), x, "{}", kernel.name());
        assert!(
            x <= 128 && y <= 128 && z <= 64,
            "{}: {:?}",
            kernel.name(),
            needs
        );
        assert!(
            x * y * z <= 128,
            "{}: {} invocations",
            kernel.name(),
            x * y * z
        );
        assert!(
            needs.shared_bytes <= 16384,
            "{}: {:?}",
            kernel.name(),
            needs
        );
        shared = shared.max(needs.shared_bytes);
    }
    // Radiosity select's three arrays of 128: floats, uints, vec3s (as 16).
    assert_eq!(shared, 128 * (4 + 4 + 16));
}

/// No kernel declares a capability that vkwave does not check the device
/// for: no 64-bit or 16-bit / 8-bit arithmetic or storage, no float atomics
/// (the counters are 32-bit integer atomics; radiance sums are 32.32 fixed
/// point in two uints). A kernel that wants one must add the device check
/// (DeviceInfo) with it, and this list.
#[test]
fn no_kernel_needs_an_unchecked_capability() {
    const UNCHECKED: [(u32, &str); 13] = [
        (8, "Float16Buffer"),
        (9, "Float16"),
        (10, "Float64"),
        (11, "Int64"),
        (12, "Int64Atomics"),
        (22, "Int16"),
        (39, "Int8"),
        (4433, "StorageBuffer16BitAccess"),
        (4448, "StorageBuffer8BitAccess"),
        (5612, "AtomicFloat32MinMaxEXT"),
        (6033, "AtomicFloat32AddEXT"),
        (6034, "AtomicFloat64AddEXT"),
        (6095, "AtomicFloat16AddEXT"),
    ];
    let mut seen = 0;
    for kernel in Kernel::ALL {
        let w = ash::util::read_spv(&mut std::io::Cursor::new(kernel.spirv())).unwrap();
        let mut i = 5;
        while i < w.len() {
            let (op, n) = (w[i] & 0xffff, (w[i] >> 16) as usize);
            if op == 17 {
                seen += 1;
                if let Some((_, name)) = UNCHECKED.iter().find(|(c, _)| *c == w[i + 1]) {
                    panic!("{} declares capability {name}", kernel.name());
                }
            }
            i += n.max(1);
        }
    }
    assert!(
        seen >= Kernel::ALL.len(),
        "every module declares Shader at least"
    );
}

#[test]
fn glsl_defines_agree_with_the_rust_constants() {
    let glsl = include_str!("../shaders/common/types.glsl");
    let define = |name: &str| -> u64 {
        let line = glsl
            .lines()
            .find(|l| l.split_whitespace().take(2).eq(["#define", name]))
            .unwrap_or_else(|| panic!("#define {name} in types.glsl"));
        let v = line
            .split_whitespace()
            .nth(2)
            .unwrap()
            .trim_end_matches('u');
        match v.strip_prefix("0x") {
            Some(hex) => u64::from_str_radix(hex, 16).unwrap(),
            None => v.parse().unwrap(),
        }
    };
    let stat = |off: usize| (off / 4) as u64;
    let pairs: Vec<(&str, u64)> = vec![
        ("NO_HIT", NO_HIT as u64),
        ("NO_INST", NO_INST as u64),
        ("INSTANCE_IDENTITY", INSTANCE_IDENTITY as u64),
        ("INSTANCE_MIRRORED", INSTANCE_MIRRORED as u64),
        ("PRIM_KIND_SHIFT", PRIM_KIND_SHIFT as u64),
        ("PRIM_INDEX_MASK", PRIM_INDEX_MASK as u64),
        ("PRIM_TRIANGLE", PRIM_TRIANGLE as u64),
        ("PRIM_SPHERE", PRIM_SPHERE as u64),
        ("PRIM_SHAPE", PRIM_SHAPE as u64),
        ("PRIM_PLANE", PRIM_PLANE as u64),
        ("SHAPE_ELLIPSOID", SHAPE_ELLIPSOID as u64),
        ("SHAPE_BOX", SHAPE_BOX as u64),
        ("SHAPE_CYLINDER", SHAPE_CYLINDER as u64),
        ("SHAPE_CONE", SHAPE_CONE as u64),
        ("SHAPE_DISK", SHAPE_DISK as u64),
        ("SHAPE_POLYGON", SHAPE_POLYGON as u64),
        ("FRAME_AOV", FRAME_AOV as u64),
        ("AOV_ROWS", AOV_ROWS as u64),
        ("FRAME_ONE_PATH", FRAME_ONE_PATH as u64),
        ("FRAME_ONE_LIGHT_SAMPLE", FRAME_ONE_LIGHT_SAMPLE as u64),
        ("FRAME_ADAPTIVE", FRAME_ADAPTIVE as u64),
        ("FRAME_GUIDE_ONLY", FRAME_GUIDE_ONLY as u64),
        ("FRAME_RADIOSITY_FLAT", FRAME_RADIOSITY_FLAT as u64),
        ("LIGHT_POINT", LIGHT_POINT as u64),
        ("LIGHT_SPOT", LIGHT_SPOT as u64),
        ("LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL as u64),
        ("MATERIAL_THIN", MATERIAL_THIN as u64),
        ("MATERIAL_UNLIT", MATERIAL_UNLIT as u64),
        ("MATERIAL_BLEND", MATERIAL_BLEND as u64),
        ("MATERIAL_ANISOTROPIC", MATERIAL_ANISOTROPIC as u64),
        ("MATERIAL_IRIDESCENT", MATERIAL_IRIDESCENT as u64),
        ("NO_TEXTURE", NO_TEXTURE as u64),
        ("RAY_PRIMARY", RAY_PRIMARY as u64),
        ("RAY_REFLECT", RAY_REFLECT as u64),
        ("RAY_REFRACT", RAY_REFRACT as u64),
        ("LEAF_BIT", LEAF_BIT as u64),
        ("LEAF_COUNT_SHIFT", LEAF_COUNT_SHIFT as u64),
        ("LEAF_COUNT_MASK", LEAF_COUNT_MASK as u64),
        ("LEAF_FIRST_MASK", LEAF_FIRST_MASK as u64),
        // The traversals' stacks and node encodings (src/accel).
        ("BVH_STACK_SIZE", vkwave::accel::BVH_STACK_SIZE as u64),
        ("OCTREE_STACK_SIZE", octree::OCTREE_STACK_SIZE as u64),
        ("OCTREE_LEAF", octree::OCTREE_LEAF as u64),
        ("KD_STACK_SIZE", kdtree::KD_STACK_SIZE as u64),
        ("KD_LEAF", kdtree::KD_LEAF as u64),
        ("ACCEL_BVH", AccelKind::Bvh.index() as u64),
        ("ACCEL_GRID", AccelKind::Grid.index() as u64),
        ("ACCEL_OCTREE", AccelKind::Octree.index() as u64),
        ("ACCEL_KDTREE", AccelKind::Kdtree.index() as u64),
        // The stats buffer's slots are GpuStats' fields.
        (
            "STAT_STACK_OVERFLOW",
            stat(offset_of!(GpuStats, stack_overflows)),
        ),
        (
            "STAT_PRIMARY_RAYS",
            stat(offset_of!(GpuStats, primary_rays)),
        ),
        ("STAT_SHADOW_RAYS", stat(offset_of!(GpuStats, shadow_rays))),
        ("STAT_NAN_SAMPLES", stat(offset_of!(GpuStats, nan_samples))),
        (
            "STAT_REFLECT_RAYS",
            stat(offset_of!(GpuStats, reflect_rays)),
        ),
        (
            "STAT_REFRACT_RAYS",
            stat(offset_of!(GpuStats, refract_rays)),
        ),
        (
            "STAT_QUEUE_OVERFLOW",
            stat(offset_of!(GpuStats, queue_overflows)),
        ),
        (
            "STAT_RAY_STACK_OVERFLOW",
            stat(offset_of!(GpuStats, ray_stack_overflows)),
        ),
        ("STAT_LIVE_PIXELS", stat(offset_of!(GpuStats, live_pixels))),
        ("STAT_PHOTONS", stat(offset_of!(GpuStats, photons))),
    ];
    for (name, rust) in pairs {
        assert_eq!(define(name), rust, "{name}: GLSL and Rust differ");
    }
}

#[test]
fn a_wrong_offset_is_caught() {
    // The reflection reads real offsets: GpuMaterial's second row is at 16.
    let r = reflect(Kernel::WfShade.spirv());
    let m = offsets_of(&r, "GpuMaterial");
    assert!(!m.is_empty());
    assert_eq!(m[0]["emission"], 16);
    assert_ne!(m[0]["emission"] as usize, offset_of!(GpuMaterial, params));
}

/// The kernel table (src/render/kernel_table.rs) is the one list: each row's
/// entry shader exists, its SPIR-V was compiled from that file (the debug
/// info names it), and no two kernels share a pass name.
#[test]
fn every_kernel_is_compiled_from_its_table_row() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut names = std::collections::HashSet::new();
    for &k in Kernel::ALL {
        let source = k.source();
        assert!(root.join(source).is_file(), "{k:?}: no shaders/{source}");
        let spv = k.spirv();
        assert!(
            spv.windows(source.len()).any(|w| w == source.as_bytes()),
            "{k:?}'s SPIR-V does not name shaders/{source}"
        );
        assert!(
            names.insert(k.name()),
            "two kernels are named '{}'",
            k.name()
        );
    }
    assert!(Kernel::ALL.len() >= 22);
}
