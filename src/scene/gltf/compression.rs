//! EXT_meshopt_compression: compressed buffer views decoded into their
//! fallback buffers (Draco is draco.rs).

/// The largest EXT_meshopt_compression fallback buffer vkwave allocates.
pub(super) const MAX_FALLBACK_BYTES: usize = 1 << 31;

/// EXT_meshopt_compression: each compressed buffer view is decoded (with
/// meshoptimizer, through the `meshopt` crate) into the bytes the view
/// names in its own buffer (the fallback), so accessors read it as usual.
/// Every parameter meshoptimizer asserts on is checked first.
pub(super) fn decode_meshopt(
    document: &gltf::Document,
    buffers: &mut [gltf::buffer::Data],
) -> std::result::Result<(), String> {
    for view in document.views() {
        let Some(ext) = view.extension_value("EXT_meshopt_compression") else {
            continue;
        };
        let what = format!(
            "bufferViews[{}].extensions.EXT_meshopt_compression",
            view.index()
        );
        let num = |k: &str| ext.get(k).and_then(serde_json::Value::as_u64);
        let text = |k: &str| ext.get(k).and_then(serde_json::Value::as_str);
        let (Some(src), Some(length), Some(stride), Some(count)) = (
            num("buffer"),
            num("byteLength"),
            num("byteStride"),
            num("count"),
        ) else {
            return Err(format!(
                "{what} needs buffer, byteLength, byteStride and count"
            ));
        };
        let (src, offset, length, stride, count) = (
            src as usize,
            num("byteOffset").unwrap_or(0) as usize,
            length as usize,
            stride as usize,
            count as usize,
        );
        let mode = text("mode").unwrap_or("");
        let filter = text("filter").unwrap_or("NONE");
        let out_len = count
            .checked_mul(stride)
            .filter(|&n| n <= view.length())
            .ok_or_else(|| {
                format!(
                    "{what}: {count} x {stride} bytes do not fit the view's {} bytes",
                    view.length()
                )
            })?;
        let ok_stride = match mode {
            "ATTRIBUTES" => stride > 0 && stride <= 256 && stride % 4 == 0,
            "TRIANGLES" => (stride == 2 || stride == 4) && count % 3 == 0,
            "INDICES" => stride == 2 || stride == 4,
            _ => return Err(format!("{what}: unknown mode '{mode}'")),
        };
        let ok_filter = match (mode, filter) {
            (_, "NONE") => true,
            ("ATTRIBUTES", "OCTAHEDRAL") => stride == 4 || stride == 8,
            ("ATTRIBUTES", "QUATERNION") => stride == 8,
            ("ATTRIBUTES", "EXPONENTIAL") => true,
            _ => false,
        };
        if !ok_stride || !ok_filter {
            return Err(format!(
                "{what}: mode {mode} with filter {filter} and byteStride {stride} (count {count}) is not valid"
            ));
        }
        let encoded = buffers
            .get(src)
            .and_then(|b| b.0.get(offset..offset.checked_add(length)?))
            .ok_or_else(|| format!("{what}: bytes {offset}..+{length} are past buffer {src}"))?
            .to_vec();
        let mut decoded = vec![0u8; out_len];
        let dst = decoded.as_mut_ptr().cast::<std::ffi::c_void>();
        // SAFETY: `decoded` holds count x stride bytes and `encoded` its
        // length; meshoptimizer's decoders are safe on untrusted input and
        // the parameters it asserts on were checked above.
        let rc = unsafe {
            use meshopt::ffi;
            match mode {
                "ATTRIBUTES" => {
                    ffi::meshopt_decodeVertexBuffer(dst, count, stride, encoded.as_ptr(), length)
                }
                "TRIANGLES" => {
                    ffi::meshopt_decodeIndexBuffer(dst, count, stride, encoded.as_ptr(), length)
                }
                _ => ffi::meshopt_decodeIndexSequence(dst, count, stride, encoded.as_ptr(), length),
            }
        };
        if rc != 0 {
            return Err(format!(
                "{what}: the compressed data does not decode (meshoptimizer error {rc})"
            ));
        }
        // SAFETY: as above; the filters rewrite count x stride bytes in place.
        unsafe {
            use meshopt::ffi;
            match filter {
                "OCTAHEDRAL" => ffi::meshopt_decodeFilterOct(dst, count, stride),
                "QUATERNION" => ffi::meshopt_decodeFilterQuat(dst, count, stride),
                "EXPONENTIAL" => ffi::meshopt_decodeFilterExp(dst, count, stride),
                _ => {}
            }
        }
        let target = &mut buffers[view.buffer().index()].0;
        let at = view.offset();
        target
            .get_mut(at..at + out_len)
            .ok_or_else(|| {
                format!(
                    "{what}: its view runs past buffer {}",
                    view.buffer().index()
                )
            })?
            .copy_from_slice(&decoded);
    }
    Ok(())
}
