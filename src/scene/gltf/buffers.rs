//! Buffers and accessors: data URIs, external files and the GLB chunk;
//! every accessor read bounds-checked, any component type, sparse or not.

use super::*;

/// The most elements one accessor may have (32M: a 512 MiB read).
pub(super) const MAX_ACCESSOR_ELEMENTS: usize = 1 << 25;

/// The bytes and media type of a data URI (after its `data:`), base64 or
/// percent-encoded.
pub(super) fn data_uri<'u>(
    rest: &'u str,
    what: &str,
) -> std::result::Result<(Vec<u8>, Option<&'u str>), String> {
    let (header, data) = rest
        .split_once(',')
        .ok_or_else(|| format!("{what}: a data URI without a comma"))?;
    let bytes = if header.ends_with(";base64") {
        use base64::Engine as _;
        base64::engine::general_purpose::STANDARD
            .decode(data.trim())
            .map_err(|e| format!("{what}: bad base64 in its data URI: {e}"))?
    } else {
        json::percent_decode(data).into_bytes()
    };
    Ok((bytes, header.split(';').next().filter(|m| !m.is_empty())))
}

/// The file's buffers: data URIs, files beside it, the GLB BIN chunk, and
/// EXT_meshopt_compression fallback buffers (no uri, nothing stored: zeros
/// here, filled by decode_meshopt from the compressed views). A buffer with
/// no uri and no GLB chunk to be is absent (empty, with a warning): only
/// what reads it fails, naming itself (`view_bytes`), so a file whose scene
/// does not need it still loads.
pub(super) fn load_buffers(
    document: &gltf::Document,
    base: &Path,
    mut blob: Option<Vec<u8>>,
    warnings: &mut Vec<String>,
) -> std::result::Result<Vec<gltf::buffer::Data>, String> {
    let mut out = Vec::new();
    for b in document.buffers() {
        let what = format!("buffers[{}]", b.index());
        let fallback = b
            .extension_value("EXT_meshopt_compression")
            .and_then(|e| e.get("fallback"))
            .and_then(serde_json::Value::as_bool)
            .unwrap_or(false);
        let mut data = match b.source() {
            gltf::buffer::Source::Uri(uri) => match uri.strip_prefix("data:") {
                Some(rest) => data_uri(rest, &what)?.0,
                None => {
                    let file = base.join(json::percent_decode(uri));
                    std::fs::read(&file)
                        .map_err(|e| format!("{what}: cannot read {}: {e}", file.display()))?
                }
            },
            gltf::buffer::Source::Bin => match blob.take() {
                Some(bin) => bin,
                None if fallback => {
                    if b.length() > MAX_FALLBACK_BYTES {
                        return Err(format!(
                            "{what}: a meshopt fallback buffer of {} bytes, more than the {MAX_FALLBACK_BYTES} vkwave allocates",
                            b.length()
                        ));
                    }
                    vec![0; b.length()]
                }
                None => {
                    warnings.push(format!(
                        "{what} has no uri and the file has no (other) GLB binary chunk: whatever reads it is not loaded"
                    ));
                    out.push(gltf::buffer::Data(Vec::new()));
                    continue;
                }
            },
        };
        if data.len() < b.length() {
            return Err(format!(
                "{what}: byteLength is {} but it holds {} bytes",
                b.length(),
                data.len()
            ));
        }
        while data.len() % 4 != 0 {
            data.push(0);
        }
        out.push(gltf::buffer::Data(data));
    }
    Ok(out)
}

impl<'a> Loader<'a> {
    pub(super) fn document_accessor(&self, i: usize) -> Option<gltf::Accessor<'a>> {
        self.document.accessors().nth(i)
    }

    /// Whether `view` lies in a buffer that has no uri and no GLB chunk
    /// (load_buffers: absent).
    pub(super) fn buffer_absent(&self, view: &gltf::buffer::View<'_>) -> bool {
        let data = self.buffers.get(view.buffer().index());
        view.length() > 0
            && matches!(view.buffer().source(), gltf::buffer::Source::Bin)
            && data.is_none_or(|b| b.0.is_empty())
    }

    /// The bytes of `len` from `offset` in buffer view `view`, bounds-checked
    /// against the view and its buffer.
    pub(super) fn view_bytes(
        &self,
        view: &gltf::buffer::View<'_>,
        offset: usize,
        len: usize,
        name: &str,
    ) -> Result<&[u8]> {
        let buffer = view.buffer().index();
        let data = self.buffers.get(buffer).map(|b| &b.0[..]).unwrap_or(&[]);
        if self.buffer_absent(view) {
            return Err(self.err(format!(
                "{name} reads buffer view {}, in buffers[{buffer}], which has no uri and no GLB binary chunk",
                view.index()
            )));
        }
        let view_end = view.offset() as u64 + view.length() as u64;
        if view_end > data.len() as u64 {
            return Err(self.err(format!(
                "{name}: buffer view {} covers bytes {}..{view_end} of buffer {buffer}, which has {} bytes",
                view.index(),
                view.offset(),
                data.len()
            )));
        }
        let end = offset as u64 + len as u64;
        if end > view.length() as u64 {
            return Err(self.err(format!(
                "{name}: needs bytes {offset}..{end} of buffer view {}, which has {}",
                view.index(),
                view.length()
            )));
        }
        let start = view.offset() + offset;
        Ok(&data[start..start + len])
    }

    /// Reads any numeric accessor as floats (up to 4 components, the rest 0):
    /// float, or integer components converted as the spec says (normalized
    /// ones to [0, 1] / [-1, 1], others by value), which covers
    /// KHR_mesh_quantization; an accessor without a buffer view is zeros;
    /// sparse substitutions are applied. Every read is bounds-checked.
    pub(super) fn read_floats(
        &self,
        acc: &gltf::Accessor<'_>,
        what: &str,
    ) -> Result<Vec<[f32; 4]>> {
        self.read_elements::<4>(acc, what)
    }

    /// A MAT4 accessor of floats (skin inverse bind matrices), column-major.
    pub(super) fn read_mat4s(&self, acc: &gltf::Accessor<'_>, what: &str) -> Result<Vec<Mat4>> {
        if acc.dimensions() != Dimensions::Mat4 || acc.data_type() != DataType::F32 {
            return Err(self.err(format!(
                "accessor {} ({what}) is {:?} of {:?}, expected MAT4 of floats",
                acc.index(),
                acc.dimensions(),
                acc.data_type()
            )));
        }
        let m = self.read_elements::<16>(acc, what)?;
        if let Some(i) = m.iter().position(|c| c.iter().any(|x| !x.is_finite())) {
            return Err(self.err(format!(
                "accessor {} ({what}): matrix {i} is not finite",
                acc.index()
            )));
        }
        Ok(m.iter().map(Mat4::from_cols_array).collect())
    }

    /// [`Self::read_floats`] for elements of up to N components (matrices of
    /// floats too: their columns are not padded).
    pub(super) fn read_elements<const N: usize>(
        &self,
        acc: &gltf::Accessor<'_>,
        what: &str,
    ) -> Result<Vec<[f32; N]>> {
        let name = match acc.name() {
            Some(n) => format!("accessor {} '{n}' ({what})", acc.index()),
            None => format!("accessor {} ({what})", acc.index()),
        };
        let dims = acc.dimensions().multiplicity();
        if dims > N {
            return Err(self.err(format!("{name} is {:?}, not a vector", acc.dimensions())));
        }
        let ty = acc.data_type();
        let comp = ty.size();
        let normalized = acc.normalized();
        let elem = dims * comp;
        let decode = |b: &[u8]| -> [f32; N] {
            let mut out = [0.0f32; N];
            for (c, o) in out.iter_mut().enumerate().take(dims) {
                let x = &b[c * comp..(c + 1) * comp];
                *o = match ty {
                    DataType::F32 => f32::from_le_bytes([x[0], x[1], x[2], x[3]]),
                    DataType::U8 if normalized => x[0] as f32 / 255.0,
                    DataType::U8 => x[0] as f32,
                    DataType::I8 if normalized => (x[0] as i8 as f32 / 127.0).max(-1.0),
                    DataType::I8 => x[0] as i8 as f32,
                    DataType::U16 if normalized => {
                        u16::from_le_bytes([x[0], x[1]]) as f32 / 65535.0
                    }
                    DataType::U16 => u16::from_le_bytes([x[0], x[1]]) as f32,
                    DataType::I16 if normalized => {
                        (i16::from_le_bytes([x[0], x[1]]) as f32 / 32767.0).max(-1.0)
                    }
                    DataType::I16 => i16::from_le_bytes([x[0], x[1]]) as f32,
                    DataType::U32 => u32::from_le_bytes([x[0], x[1], x[2], x[3]]) as f32,
                };
            }
            out
        };
        let count = acc.count();
        // With a buffer view the buffer bounds the count; without one (or
        // with a sparse count) only this limit does.
        if count > MAX_ACCESSOR_ELEMENTS {
            return Err(self.err(format!(
                "{name} has {count} elements, more than the {MAX_ACCESSOR_ELEMENTS} vkwave reads"
            )));
        }
        let mut out = vec![[0.0f32; N]; count];
        if let Some(view) = acc.view() {
            let stride = view.stride().unwrap_or(elem);
            if stride < elem {
                return Err(self.err(format!(
                    "{name}: byte stride {stride} is less than its {elem}-byte elements"
                )));
            }
            let len = stride * (count - 1) + elem;
            let bytes = self.view_bytes(&view, acc.offset(), len, &name)?;
            for (i, o) in out.iter_mut().enumerate() {
                *o = decode(&bytes[i * stride..i * stride + elem]);
            }
        }
        if let Some(sparse) = acc.sparse() {
            let n = sparse.count();
            let ix = sparse.indices();
            let isize = match ix.index_type() {
                gltf::accessor::sparse::IndexType::U8 => 1,
                gltf::accessor::sparse::IndexType::U16 => 2,
                gltf::accessor::sparse::IndexType::U32 => 4,
            };
            let what_ix = format!("{name} sparse indices");
            let ib = self.view_bytes(&ix.view(), ix.offset(), n * isize, &what_ix)?;
            let vals = sparse.values();
            let what_v = format!("{name} sparse values");
            let vb = self.view_bytes(&vals.view(), vals.offset(), n * elem, &what_v)?;
            for k in 0..n {
                let b = &ib[k * isize..(k + 1) * isize];
                let i = match isize {
                    1 => b[0] as usize,
                    2 => u16::from_le_bytes([b[0], b[1]]) as usize,
                    _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
                };
                let slot = out.get_mut(i).ok_or_else(|| {
                    self.err(format!(
                        "{name}: sparse index {i} is past its {count} elements"
                    ))
                })?;
                *slot = decode(&vb[k * elem..(k + 1) * elem]);
            }
        }
        Ok(out)
    }

    /// Reads an index accessor (unsigned integer scalars, sparse or not).
    pub(super) fn read_indices(&self, acc: &gltf::Accessor<'_>, what: &str) -> Result<Vec<u32>> {
        if !matches!(
            acc.data_type(),
            DataType::U8 | DataType::U16 | DataType::U32
        ) || acc.dimensions() != Dimensions::Scalar
            || acc.normalized()
        {
            return Err(self.err(format!(
                "accessor {} ({what}) is {:?} of {:?}, expected unsigned integer scalars",
                acc.index(),
                acc.dimensions(),
                acc.data_type()
            )));
        }
        // u32 values above 2^24 do not survive f32: read those exactly.
        if acc.data_type() == DataType::U32 && acc.sparse().is_none() {
            if let Some(view) = acc.view() {
                let stride = view.stride().unwrap_or(4).max(4);
                let count = acc.count();
                let bytes = self.view_bytes(&view, acc.offset(), stride * (count - 1) + 4, what)?;
                return Ok((0..count)
                    .map(|i| {
                        let b = &bytes[i * stride..i * stride + 4];
                        u32::from_le_bytes([b[0], b[1], b[2], b[3]])
                    })
                    .collect());
            }
        }
        Ok(self
            .read_floats(acc, what)?
            .into_iter()
            .map(|v| v[0] as u32)
            .collect())
    }
}

/// Triangle index triples for a primitive mode.
pub fn assemble(mode: Mode, indices: &[u32]) -> Vec<[u32; 3]> {
    let n = indices.len();
    match mode {
        Mode::Triangles => indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
        Mode::TriangleStrip if n >= 3 => (0..n - 2)
            .map(|i| {
                if i % 2 == 0 {
                    [indices[i], indices[i + 1], indices[i + 2]]
                } else {
                    [indices[i + 1], indices[i], indices[i + 2]]
                }
            })
            .collect(),
        Mode::TriangleFan if n >= 3 => (1..n - 1)
            .map(|i| [indices[0], indices[i], indices[i + 1]])
            .collect(),
        _ => Vec::new(),
    }
}
