//! What a SPIR-V module binds: its descriptor set 0 bindings and their
//! types, read from the module (glslang drops the blocks a shader does not
//! use), so that each pipeline's layout holds only what its kernel reads.
//! And the module with its specialization constants frozen into constants
//! (`freeze_specialization`), so that every driver prunes a variant's dead
//! code before it inlines, not only those that fold spec constants early,
//! and variants that differ only in constants a kernel does not read are
//! the same module.

use ash::vk;

const OP_TYPE_IMAGE: u32 = 25;
const OP_TYPE_POINTER: u32 = 32;
const OP_VARIABLE: u32 = 59;
const OP_DECORATE: u32 = 71;
const OP_FUNCTION: u32 = 54;
const DECORATION_BLOCK: u32 = 2;
const DECORATION_BUFFER_BLOCK: u32 = 3;
const DECORATION_BINDING: u32 = 33;
const DECORATION_DESCRIPTOR_SET: u32 = 34;
const STORAGE_UNIFORM_CONSTANT: u32 = 0;
const STORAGE_UNIFORM: u32 = 2;
const DIM_BUFFER: u32 = 5;
const STORAGE_STORAGE_BUFFER: u32 = 12;

/// The module's instructions after its 5-word header, each as (opcode,
/// operand words); None when the words are not SPIR-V or an instruction's
/// word count runs past the end.
fn instructions(words: &[u32]) -> Option<Vec<(u32, &[u32])>> {
    if words.len() < 5 || words[0] != 0x0723_0203 {
        return None;
    }
    let mut out = Vec::new();
    let mut i = 5;
    while i < words.len() {
        let (op, n) = (words[i] & 0xffff, (words[i] >> 16) as usize);
        if n == 0 || i + n > words.len() {
            return None;
        }
        out.push((op, &words[i + 1..i + n]));
        i += n;
    }
    Some(out)
}

/// The (binding, descriptor type) of every uniform and storage buffer and
/// uniform texel buffer the module declares in descriptor set 0, sorted by
/// binding; None when the words are not SPIR-V.
pub fn buffer_bindings(words: &[u32]) -> Option<Vec<(u32, vk::DescriptorType)>> {
    let mut binding = std::collections::HashMap::new();
    let mut set = std::collections::HashMap::new();
    let mut buffer_block = std::collections::HashSet::new();
    let mut pointee = std::collections::HashMap::new();
    // OpTypeImage results with Dim Buffer, and whether they are storage
    // (Sampled 2) or sampled texel buffers.
    let mut texel_images = std::collections::HashMap::new();
    let mut vars = Vec::new();
    for (op, ops) in instructions(words)? {
        match op {
            OP_DECORATE if ops.len() >= 2 => match ops[1] {
                DECORATION_BINDING if ops.len() >= 3 => {
                    binding.insert(ops[0], ops[2]);
                }
                DECORATION_DESCRIPTOR_SET if ops.len() >= 3 => {
                    set.insert(ops[0], ops[2]);
                }
                DECORATION_BUFFER_BLOCK => {
                    buffer_block.insert(ops[0]);
                }
                DECORATION_BLOCK => {}
                _ => {}
            },
            // OpTypeImage result, sampled type, dim, depth, arrayed, ms, sampled.
            OP_TYPE_IMAGE if ops.len() >= 7 && ops[2] == DIM_BUFFER => {
                texel_images.insert(ops[0], ops[6] == 2);
            }
            // OpTypePointer result, storage class, pointee type.
            OP_TYPE_POINTER if ops.len() >= 3 => {
                pointee.insert(ops[0], ops[2]);
            }
            // OpVariable result type, result, storage class.
            OP_VARIABLE if ops.len() >= 3 => vars.push((ops[0], ops[1], ops[2])),
            OP_FUNCTION => break,
            _ => {}
        }
    }
    let mut out: Vec<(u32, vk::DescriptorType)> = vars
        .into_iter()
        .filter(|(_, v, _)| set.get(v).copied().unwrap_or(0) == 0)
        .filter_map(|(ty, v, class)| {
            let b = *binding.get(&v)?;
            let block = pointee.get(&ty).copied().unwrap_or(0);
            let kind = match class {
                STORAGE_STORAGE_BUFFER => vk::DescriptorType::STORAGE_BUFFER,
                STORAGE_UNIFORM if buffer_block.contains(&block) => {
                    vk::DescriptorType::STORAGE_BUFFER
                }
                STORAGE_UNIFORM => vk::DescriptorType::UNIFORM_BUFFER,
                STORAGE_UNIFORM_CONSTANT => match texel_images.get(&block)? {
                    true => vk::DescriptorType::STORAGE_TEXEL_BUFFER,
                    false => vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
                },
                _ => return None,
            };
            Some((b, kind))
        })
        .collect();
    out.sort_by_key(|&(b, _)| b);
    Some(out)
}

const OP_TYPE_BOOL: u32 = 20;
const OP_TYPE_INT: u32 = 21;
const OP_TYPE_FLOAT: u32 = 22;
const OP_TYPE_VECTOR: u32 = 23;
const OP_TYPE_MATRIX: u32 = 24;
const OP_TYPE_ARRAY: u32 = 28;
const OP_TYPE_STRUCT: u32 = 30;
const OP_EXECUTION_MODE: u32 = 16;
const OP_EXECUTION_MODE_ID: u32 = 331;
const MODE_LOCAL_SIZE: u32 = 17;
const MODE_LOCAL_SIZE_ID: u32 = 38;
const STORAGE_WORKGROUP: u32 = 4;
const OP_CONSTANT_TRUE: u32 = 41;
const OP_CONSTANT_FALSE: u32 = 42;
const OP_CONSTANT: u32 = 43;
const OP_SPEC_CONSTANT_TRUE: u32 = 48;
const OP_SPEC_CONSTANT_FALSE: u32 = 49;
const OP_SPEC_CONSTANT: u32 = 50;
const OP_SPEC_CONSTANT_COMPOSITE: u32 = 51;
const OP_SPEC_CONSTANT_OP: u32 = 52;
const DECORATION_SPEC_ID: u32 = 1;

/// `words` with every specialization constant replaced by a constant:
/// constant_id i takes `values[i]` (a bool is true when non-zero; an id past
/// the end keeps its default), and each OpSpecConstantOp is evaluated from
/// them. The pipeline is then made without specialization info.
///
/// Why: SwiftShader runs spirv-opt's performance passes on the module, in
/// which dead-branch elimination (before the exhaustive inlining) only
/// folds OpConstantTrue / OpConstantFalse conditions; with spec constants
/// left as such, it inlined and compiled every integrator and every
/// feature of the megakernel (no Whitted Cornell megakernel in 15 minutes
/// and 11 GiB, 32 s with one traversal fewer). Frozen, each driver sees a
/// variant's own code. An OpSpecConstantOp whose operation is not
/// evaluated here is an error naming it, never left half-frozen. Frozen
/// constants that nothing reads are left out (`without_unused_constants`).
pub fn freeze_specialization(words: &[u32], values: &[u32]) -> Result<Vec<u32>, String> {
    let insts = instructions(words).ok_or("not SPIR-V")?;
    let mut spec_id = std::collections::HashMap::new();
    for &(op, ops) in &insts {
        if op == OP_DECORATE && ops.len() >= 3 && ops[1] == DECORATION_SPEC_ID {
            spec_id.insert(ops[0], ops[2]);
        }
        if op == OP_FUNCTION {
            break;
        }
    }
    let mut bools = std::collections::HashSet::new();
    let mut int32 = std::collections::HashSet::new();
    // The value of each scalar constant so far (bools as 0 / 1).
    let mut known: std::collections::HashMap<u32, u32> = std::collections::HashMap::new();
    let mut out = words[..5].to_vec();
    let mut emit = |op: u32, ops: &[u32]| {
        out.push(((ops.len() as u32 + 1) << 16) | op);
        out.extend_from_slice(ops);
    };
    // The result ids of the constants frozen here.
    let mut frozen = std::collections::HashSet::new();
    let mut in_functions = false;
    for &(op, ops) in &insts {
        in_functions |= op == OP_FUNCTION;
        if !in_functions
            && matches!(
                op,
                OP_SPEC_CONSTANT_TRUE
                    | OP_SPEC_CONSTANT_FALSE
                    | OP_SPEC_CONSTANT
                    | OP_SPEC_CONSTANT_OP
            )
            && ops.len() >= 2
        {
            frozen.insert(ops[1]);
        }
        if in_functions {
            emit(op, ops);
            continue;
        }
        match op {
            OP_DECORATE if ops.len() >= 2 && ops[1] == DECORATION_SPEC_ID => {}
            OP_TYPE_BOOL if !ops.is_empty() => {
                bools.insert(ops[0]);
                emit(op, ops);
            }
            OP_TYPE_INT if ops.len() >= 2 => {
                if ops[1] == 32 {
                    int32.insert(ops[0]);
                }
                emit(op, ops);
            }
            OP_CONSTANT_TRUE | OP_CONSTANT_FALSE if ops.len() >= 2 => {
                known.insert(ops[1], u32::from(op == OP_CONSTANT_TRUE));
                emit(op, ops);
            }
            OP_CONSTANT if ops.len() == 3 => {
                known.insert(ops[1], ops[2]);
                emit(op, ops);
            }
            OP_SPEC_CONSTANT_TRUE | OP_SPEC_CONSTANT_FALSE if ops.len() >= 2 => {
                let default = u32::from(op == OP_SPEC_CONSTANT_TRUE);
                let v = spec_value(&spec_id, values, ops[1], default) != 0;
                known.insert(ops[1], u32::from(v));
                emit(bool_op(v), &ops[..2]);
            }
            OP_SPEC_CONSTANT if ops.len() == 3 => {
                let v = spec_value(&spec_id, values, ops[1], ops[2]);
                known.insert(ops[1], v);
                emit(OP_CONSTANT, &[ops[0], ops[1], v]);
            }
            OP_SPEC_CONSTANT if ops.len() >= 3 => {
                return Err(format!("spec constant %{} is wider than 32 bits", ops[1]));
            }
            OP_SPEC_CONSTANT_COMPOSITE => {
                return Err("OpSpecConstantComposite is not frozen here".to_string());
            }
            OP_SPEC_CONSTANT_OP if ops.len() >= 3 => {
                let (ty, id, inner) = (ops[0], ops[1], ops[2]);
                let args: Vec<u32> = ops[3..]
                    .iter()
                    .map(|a| {
                        known
                            .get(a)
                            .copied()
                            .ok_or(format!("operand %{a} of %{id} is not a scalar constant"))
                    })
                    .collect::<Result<_, _>>()?;
                let v = eval_spec_op(inner, &args).ok_or(format!(
                    "OpSpecConstantOp %{id}: operation {inner} is not evaluated here"
                ))?;
                if bools.contains(&ty) {
                    known.insert(id, u32::from(v != 0));
                    emit(bool_op(v != 0), &[ty, id]);
                } else if int32.contains(&ty) {
                    known.insert(id, v);
                    emit(OP_CONSTANT, &[ty, id, v]);
                } else {
                    return Err(format!(
                        "OpSpecConstantOp %{id} is neither a bool nor a 32-bit integer"
                    ));
                }
            }
            _ => emit(op, ops),
        }
    }
    Ok(without_unused_constants(&out, &frozen))
}

const OP_NAME: u32 = 5;
const OP_DECORATE_ID: u32 = 332;

/// `words` without the constants of `candidates` that nothing refers to
/// (their OpName and decorations go with them).
///
/// Why: a kernel reads only some of the specialization constants (the
/// extend kernel no material part, the shade kernel no structure). Frozen
/// and kept, an unread constant still made each of its values a module of
/// its own, which the driver compiled again from scratch (its shader cache
/// is keyed by the module); without them, variants that differ only in
/// what a kernel does not read are the same words, so the renderer makes
/// one pipeline for them (`Renderer::ensure`) and the driver's cache hits
/// across processes. Any word equal to an id counts as a reference, so a
/// literal that happens to match keeps a constant, never the reverse.
fn without_unused_constants(
    words: &[u32],
    candidates: &std::collections::HashSet<u32>,
) -> Vec<u32> {
    let Some(insts) = instructions(words) else {
        return words.to_vec();
    };
    let defines = |op: u32, ops: &[u32]| {
        matches!(op, OP_CONSTANT_TRUE | OP_CONSTANT_FALSE | OP_CONSTANT)
            && ops.len() >= 2
            && candidates.contains(&ops[1])
    };
    let mut referenced: std::collections::HashSet<u32> = std::collections::HashSet::new();
    for &(op, ops) in &insts {
        let uses: &[u32] = match op {
            OP_NAME | OP_DECORATE => &[],
            OP_DECORATE_ID => ops.get(1..).unwrap_or(&[]),
            _ if defines(op, ops) => &ops[..1],
            _ => ops,
        };
        referenced.extend(uses.iter().copied().filter(|w| candidates.contains(w)));
    }
    let unused = |id: u32| candidates.contains(&id) && !referenced.contains(&id);
    let mut out = words[..5].to_vec();
    for &(op, ops) in &insts {
        let drop = match op {
            OP_NAME | OP_DECORATE | OP_DECORATE_ID => ops.first().is_some_and(|&t| unused(t)),
            _ => defines(op, ops) && unused(ops[1]),
        };
        if !drop {
            out.push(((ops.len() as u32 + 1) << 16) | op);
            out.extend_from_slice(ops);
        }
    }
    out
}

fn bool_op(v: bool) -> u32 {
    if v {
        OP_CONSTANT_TRUE
    } else {
        OP_CONSTANT_FALSE
    }
}

fn spec_value(
    spec_id: &std::collections::HashMap<u32, u32>,
    values: &[u32],
    id: u32,
    default: u32,
) -> u32 {
    spec_id
        .get(&id)
        .and_then(|&c| values.get(c as usize))
        .copied()
        .unwrap_or(default)
}

/// One OpSpecConstantOp operation on 32-bit integers and bools (0 / 1), as
/// the SPIR-V spec defines it; None for an operation not listed here.
fn eval_spec_op(op: u32, a: &[u32]) -> Option<u32> {
    let s = |i: usize| a[i] as i32;
    let b = |v: bool| Some(u32::from(v));
    match (op, a.len()) {
        (126, 1) => Some(s(0).wrapping_neg() as u32), // SNegate
        (128, 2) => Some(a[0].wrapping_add(a[1])),    // IAdd
        (130, 2) => Some(a[0].wrapping_sub(a[1])),    // ISub
        (132, 2) => Some(a[0].wrapping_mul(a[1])),    // IMul
        (164, 2) => b(a[0] == a[1]),                  // LogicalEqual
        (165, 2) => b(a[0] != a[1]),                  // LogicalNotEqual
        (166, 2) => b(a[0] != 0 || a[1] != 0),        // LogicalOr
        (167, 2) => b(a[0] != 0 && a[1] != 0),        // LogicalAnd
        (168, 1) => b(a[0] == 0),                     // LogicalNot
        (169, 3) => Some(if a[0] != 0 { a[1] } else { a[2] }), // Select
        (170, 2) => b(a[0] == a[1]),                  // IEqual
        (171, 2) => b(a[0] != a[1]),                  // INotEqual
        (172, 2) => b(a[0] > a[1]),                   // UGreaterThan
        (173, 2) => b(s(0) > s(1)),                   // SGreaterThan
        (174, 2) => b(a[0] >= a[1]),                  // UGreaterThanEqual
        (175, 2) => b(s(0) >= s(1)),                  // SGreaterThanEqual
        (176, 2) => b(a[0] < a[1]),                   // ULessThan
        (177, 2) => b(s(0) < s(1)),                   // SLessThan
        (178, 2) => b(a[0] <= a[1]),                  // ULessThanEqual
        (179, 2) => b(s(0) <= s(1)),                  // SLessThanEqual
        (194, 2) => Some(a[0].checked_shr(a[1]).unwrap_or(0)), // ShiftRightLogical
        (195, 2) => Some((s(0) >> a[1].min(31)) as u32), // ShiftRightArithmetic
        (196, 2) => Some(a[0].checked_shl(a[1]).unwrap_or(0)), // ShiftLeftLogical
        (197, 2) => Some(a[0] | a[1]),                // BitwiseOr
        (198, 2) => Some(a[0] ^ a[1]),                // BitwiseXor
        (199, 2) => Some(a[0] & a[1]),                // BitwiseAnd
        (200, 1) => Some(!a[0]),                      // Not
        _ => None,
    }
}

/// What a compute module asks of the device's workgroup limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WorkgroupNeeds {
    /// Its LocalSize (x, y, z).
    pub size: [u32; 3],
    /// Its workgroup (shared) variables' bytes, each vector of 3 counted
    /// as 4 and no packing assumed: at least what the driver allocates.
    pub shared_bytes: u32,
}

/// The workgroup size and shared memory of a (frozen) compute module; None
/// when it is not SPIR-V or declares no LocalSize.
pub fn workgroup_needs(words: &[u32]) -> Option<WorkgroupNeeds> {
    let insts = instructions(words)?;
    let mut constants = std::collections::HashMap::new();
    let mut bytes: std::collections::HashMap<u32, u64> = std::collections::HashMap::new();
    let mut pointee = std::collections::HashMap::new();
    let mut size = None;
    let mut size_ids = None;
    let mut shared = 0u64;
    for &(op, ops) in &insts {
        match op {
            OP_EXECUTION_MODE if ops.len() >= 5 && ops[1] == MODE_LOCAL_SIZE => {
                size = Some([ops[2], ops[3], ops[4]]);
            }
            OP_EXECUTION_MODE_ID if ops.len() >= 5 && ops[1] == MODE_LOCAL_SIZE_ID => {
                size_ids = Some([ops[2], ops[3], ops[4]]);
            }
            OP_CONSTANT if ops.len() == 3 => {
                constants.insert(ops[1], ops[2] as u64);
            }
            OP_TYPE_BOOL if !ops.is_empty() => {
                bytes.insert(ops[0], 4);
            }
            OP_TYPE_INT | OP_TYPE_FLOAT if ops.len() >= 2 => {
                bytes.insert(ops[0], ops[1] as u64 / 8);
            }
            OP_TYPE_VECTOR | OP_TYPE_MATRIX if ops.len() >= 3 => {
                let n = if op == OP_TYPE_VECTOR && ops[2] == 3 {
                    4
                } else {
                    ops[2] as u64
                };
                if let Some(&each) = bytes.get(&ops[1]) {
                    bytes.insert(ops[0], each * n);
                }
            }
            OP_TYPE_ARRAY if ops.len() >= 3 => {
                if let (Some(&each), Some(&n)) = (bytes.get(&ops[1]), constants.get(&ops[2])) {
                    bytes.insert(ops[0], each * n);
                }
            }
            OP_TYPE_STRUCT if !ops.is_empty() => {
                let sum = ops[1..]
                    .iter()
                    .map(|m| bytes.get(m).copied())
                    .sum::<Option<u64>>();
                if let Some(sum) = sum {
                    bytes.insert(ops[0], sum);
                }
            }
            OP_TYPE_POINTER if ops.len() >= 3 => {
                pointee.insert(ops[0], ops[2]);
            }
            // (A workgroup variable of a type sized here: scalars, vectors,
            // matrices, arrays and structs of them; None for any other.)
            OP_VARIABLE if ops.len() >= 3 && ops[2] == STORAGE_WORKGROUP => {
                shared += *bytes.get(pointee.get(&ops[0])?)?;
            }
            OP_FUNCTION => break,
            _ => {}
        }
    }
    let size = match (size, size_ids) {
        (Some(s), _) => s,
        (None, Some(ids)) => {
            let v = |id: u32| constants.get(&id).map(|&c| c as u32);
            [v(ids[0])?, v(ids[1])?, v(ids[2])?]
        }
        (None, None) => return None,
    };
    Some(WorkgroupNeeds {
        size,
        shared_bytes: shared.min(u32::MAX as u64) as u32,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inst(op: u32, ops: &[u32]) -> Vec<u32> {
        let mut v = vec![((ops.len() as u32 + 1) << 16) | op];
        v.extend_from_slice(ops);
        v
    }

    /// OpCompositeConstruct: a function-body instruction that reads ids.
    const OP_COMPOSITE_CONSTRUCT: u32 = 80;

    /// %1 bool, %2 uint; %3 = spec true (id 0), %4 = spec uint 127 (id 1),
    /// %5 = uint 8, %6 = uint 0, %7 = %4 & %5, %8 = %7 != %6, %9 = !%3,
    /// %10 = spec false (id 7: past the values, keeps its default); the
    /// function body reads all of them.
    fn module() -> Vec<u32> {
        module_reading(&[3, 4, 7, 8, 9, 10])
    }

    /// The same module, its body reading only `ids`; %3 and %8 are named.
    fn module_reading(ids: &[u32]) -> Vec<u32> {
        let mut w = vec![0x0723_0203, 0x0001_0500, 0, 13, 0];
        w.extend(inst(OP_NAME, &[3, u32::from_le_bytes(*b"A\0\0\0")]));
        w.extend(inst(OP_NAME, &[8, u32::from_le_bytes(*b"B\0\0\0")]));
        w.extend(inst(OP_DECORATE, &[3, DECORATION_SPEC_ID, 0]));
        w.extend(inst(OP_DECORATE, &[4, DECORATION_SPEC_ID, 1]));
        w.extend(inst(OP_DECORATE, &[10, DECORATION_SPEC_ID, 7]));
        w.extend(inst(OP_TYPE_BOOL, &[1]));
        w.extend(inst(OP_TYPE_INT, &[2, 32, 0]));
        w.extend(inst(OP_SPEC_CONSTANT_TRUE, &[1, 3]));
        w.extend(inst(OP_SPEC_CONSTANT, &[2, 4, 127]));
        w.extend(inst(OP_CONSTANT, &[2, 5, 8]));
        w.extend(inst(OP_CONSTANT, &[2, 6, 0]));
        w.extend(inst(OP_SPEC_CONSTANT_OP, &[2, 7, 199, 4, 5]));
        w.extend(inst(OP_SPEC_CONSTANT_OP, &[1, 8, 171, 7, 6]));
        w.extend(inst(OP_SPEC_CONSTANT_OP, &[1, 9, 168, 3]));
        w.extend(inst(OP_SPEC_CONSTANT_FALSE, &[1, 10]));
        w.extend(inst(OP_FUNCTION, &[1, 11, 0, 2]));
        let mut reads = vec![2, 12];
        reads.extend_from_slice(ids);
        w.extend(inst(OP_COMPOSITE_CONSTRUCT, &reads));
        w
    }

    fn frozen(values: &[u32]) -> Vec<(u32, Vec<u32>)> {
        let out = freeze_specialization(&module(), values).unwrap();
        instructions(&out)
            .unwrap()
            .into_iter()
            .map(|(op, ops)| (op, ops.to_vec()))
            .collect()
    }

    #[test]
    fn spec_constants_and_their_operations_become_constants() {
        let got = frozen(&[0, 12]);
        assert!(got
            .iter()
            .all(|(op, ops)| *op != OP_DECORATE || ops[1] != DECORATION_SPEC_ID));
        assert!(got.contains(&(OP_CONSTANT_FALSE, vec![1, 3])));
        assert!(got.contains(&(OP_CONSTANT, vec![2, 4, 12])));
        assert!(got.contains(&(OP_CONSTANT, vec![2, 7, 8])));
        assert!(got.contains(&(OP_CONSTANT_TRUE, vec![1, 8])));
        assert!(got.contains(&(OP_CONSTANT_TRUE, vec![1, 9])));
        assert!(got.contains(&(OP_CONSTANT_FALSE, vec![1, 10])));
        // The function and everything after the globals pass through.
        assert_eq!(got[got.len() - 2], (OP_FUNCTION, vec![1, 11, 0, 2]));

        let got = frozen(&[1, 7]);
        assert!(got.contains(&(OP_CONSTANT_TRUE, vec![1, 3])));
        assert!(got.contains(&(OP_CONSTANT, vec![2, 7, 0])));
        assert!(got.contains(&(OP_CONSTANT_FALSE, vec![1, 8])));
        assert!(got.contains(&(OP_CONSTANT_FALSE, vec![1, 9])));
        // No values: every constant keeps its default.
        let got = frozen(&[]);
        assert!(got.contains(&(OP_CONSTANT_TRUE, vec![1, 3])));
        assert!(got.contains(&(OP_CONSTANT, vec![2, 4, 127])));
        assert!(got.contains(&(OP_CONSTANT_TRUE, vec![1, 8])));
    }

    #[test]
    fn frozen_constants_nothing_reads_are_left_out_with_their_names() {
        let frozen_reading = |ids: &[u32], values: &[u32]| {
            freeze_specialization(&module_reading(ids), values).unwrap()
        };
        // The body reads %8 (from %4 through %7) and %9 (from %3).
        let got = frozen_reading(&[8, 9], &[1, 12]);
        let defined: Vec<u32> = instructions(&got)
            .unwrap()
            .iter()
            .filter(|(op, _)| [OP_CONSTANT, OP_CONSTANT_TRUE, OP_CONSTANT_FALSE].contains(op))
            .map(|(_, ops)| ops[1])
            .collect();
        // Plain constants stay; of the frozen ones only %8 and %9.
        assert_eq!(defined, vec![5, 6, 8, 9]);
        let named: Vec<u32> = instructions(&got)
            .unwrap()
            .iter()
            .filter(|(op, _)| *op == OP_NAME)
            .map(|(_, ops)| ops[0])
            .collect();
        assert_eq!(named, vec![8]);
        // So values of %3 and %4 that give %8 and %9 the same values give
        // the same module (127 & 8 and 12 & 8 are both non-zero) ...
        assert_eq!(got, frozen_reading(&[8, 9], &[1, 127]));
        assert_eq!(got, frozen_reading(&[8, 9], &[1, 12, 5, 5, 5, 5, 5, 1]));
        // ... and values that change what the body reads do not.
        assert_ne!(got, frozen_reading(&[8, 9], &[1, 7]));
        assert_ne!(got, frozen_reading(&[8, 9], &[0, 12]));
        // A module that reads %4 itself keeps it, with its value.
        let got = frozen_reading(&[4], &[1, 12]);
        assert!(instructions(&got)
            .unwrap()
            .contains(&(OP_CONSTANT, &[2, 4, 12][..])));
        assert_ne!(got, frozen_reading(&[4], &[1, 13]));
    }

    #[test]
    fn an_operation_not_evaluated_is_an_error_naming_it() {
        let mut w = module();
        // FAdd (129) on the uint spec constant.
        let f = w.iter().position(|&x| x & 0xffff == OP_FUNCTION).unwrap();
        w.splice(f..f, inst(OP_SPEC_CONSTANT_OP, &[2, 12, 129, 4, 5]));
        let err = freeze_specialization(&w, &[]).unwrap_err();
        assert!(err.contains("operation 129"), "{err}");
        assert!(freeze_specialization(&[1, 2, 3], &[]).is_err());
    }

    #[test]
    fn spec_operations_follow_the_spirv_definitions() {
        assert_eq!(
            eval_spec_op(195, &[(-8i32) as u32, 1]),
            Some((-4i32) as u32)
        );
        assert_eq!(eval_spec_op(194, &[0x8000_0000, 31]), Some(1));
        assert_eq!(eval_spec_op(173, &[(-1i32) as u32, 0]), Some(0));
        assert_eq!(eval_spec_op(172, &[(-1i32) as u32, 0]), Some(1));
        assert_eq!(eval_spec_op(169, &[0, 5, 6]), Some(6));
        assert_eq!(eval_spec_op(126, &[3]), Some((-3i32) as u32));
        assert_eq!(eval_spec_op(200, &[0]), Some(u32::MAX));
        assert_eq!(eval_spec_op(129, &[1, 2]), None);
    }
}
