//! What a SPIR-V module binds: its descriptor set 0 bindings and their
//! types, read from the module (glslang drops the blocks a shader does not
//! use), so that each pipeline's layout holds only what its kernel reads.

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

/// The (binding, descriptor type) of every uniform and storage buffer and
/// uniform texel buffer the module declares in descriptor set 0, sorted by
/// binding; None when the words are not SPIR-V.
pub fn buffer_bindings(words: &[u32]) -> Option<Vec<(u32, vk::DescriptorType)>> {
    if words.len() < 5 || words[0] != 0x0723_0203 {
        return None;
    }
    let mut binding = std::collections::HashMap::new();
    let mut set = std::collections::HashMap::new();
    let mut buffer_block = std::collections::HashSet::new();
    let mut pointee = std::collections::HashMap::new();
    // OpTypeImage results with Dim Buffer, and whether they are storage
    // (Sampled 2) or sampled texel buffers.
    let mut texel_images = std::collections::HashMap::new();
    let mut vars = Vec::new();
    let mut i = 5;
    while i < words.len() {
        let (op, n) = (words[i] & 0xffff, (words[i] >> 16) as usize);
        if n == 0 || i + n > words.len() {
            return None;
        }
        let ops = &words[i + 1..i + n];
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
        i += n;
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
