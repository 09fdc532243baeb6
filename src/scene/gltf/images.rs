//! Images: PNG, JPEG, WebP, DDS through `image`, KTX2 / Basis Universal
//! (KHR_texture_basisu) transcoded.

use super::*;

/// The first bytes of every KTX2 file.
pub(super) const KTX2_IDENTIFIER: &[u8] = &[
    0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32, 0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A,
];

/// The largest KTX2 image vkwave transcodes, in texels.
pub(super) const MAX_KTX2_TEXELS: u64 = 1 << 26;

/// A KTX2 / Basis Universal image (KHR_texture_basisu: ETC1S or UASTC),
/// level 0 transcoded to RGBA8 with the `basisu` crate (a pure-Rust port of
/// the reference transcoder), inside a panic guard; the texels are what the
/// file stores (sRGB or linear as the material's slot reads them, as for a
/// PNG).
pub(super) fn decode_ktx2(
    bytes: &[u8],
    name: &str,
) -> std::result::Result<(u32, u32, Vec<u8>), String> {
    let fail = |why: String| {
        format!(
            "{name} (KTX2, {} bytes) does not decode: {why}",
            bytes.len()
        )
    };
    let out = std::panic::catch_unwind(|| -> std::result::Result<_, String> {
        let t = basisu::Transcoder::new(bytes).map_err(|e| format!("{e:?}"))?;
        let (w, h) = t.base_dimensions();
        if w == 0 || h == 0 || w as u64 * h as u64 > MAX_KTX2_TEXELS {
            return Err(format!("{w} x {h} texels"));
        }
        let rgba = t
            .transcode(0, basisu::TargetFormat::Rgba32, basisu::DecodeFlags::NONE)
            .map_err(|e| format!("{e:?}"))?;
        if rgba.len() != 4 * w as usize * h as usize {
            return Err(format!("{} bytes for {w} x {h} texels", rgba.len()));
        }
        Ok((w, h, rgba))
    });
    match out {
        Ok(r) => r.map_err(fail),
        Err(_) => Err(fail("the transcoder failed on it".into())),
    }
}

/// Why an image did not load.
pub(super) enum ImageError {
    /// The file is wrong (a bad data URI or buffer view) or an image file
    /// beside it cannot be read: the file is refused.
    Broken(String),
    /// The bytes are there but are no image vkwave decodes (an unknown or
    /// damaged format, UASTC HDR, no pixels): the textures using it are
    /// dropped with a warning, as viewers do.
    Undecodable(String),
}

impl<'a> Loader<'a> {
    /// Decodes `img` to 8-bit RGBA: its bytes from a data URI, a file beside
    /// the glTF or a buffer view, in any format the `image` crate reads
    /// (PNG, JPEG, WebP, DDS, ...), recognised by content: the mimeType is
    /// only a hint, as files often get it wrong.
    pub(super) fn decode_image(
        &self,
        img: &gltf::Image<'_>,
        base: &Path,
    ) -> std::result::Result<Image, ImageError> {
        use ImageError::{Broken, Undecodable};
        let name = match img.name() {
            Some(n) => format!("images[{}] '{n}'", img.index()),
            None => format!("images[{}]", img.index()),
        };
        let (bytes, mime): (std::borrow::Cow<'_, [u8]>, Option<&str>) = match img.source() {
            gltf::image::Source::View { view, .. } if self.buffer_absent(&view) => {
                return Err(Undecodable(format!(
                    "{name} is in buffers[{}], which has no uri and no GLB binary chunk",
                    view.buffer().index()
                )));
            }
            gltf::image::Source::View { view, mime_type } => (
                self.view_bytes(&view, 0, view.length(), &name)
                    .map_err(|e| Broken(e.to_string()))?
                    .into(),
                Some(mime_type),
            ),
            gltf::image::Source::Uri { uri, mime_type } => match uri.strip_prefix("data:") {
                Some(rest) => {
                    let (bytes, mime) = data_uri(rest, &name).map_err(Broken)?;
                    (bytes.into(), mime.or(mime_type))
                }
                None => {
                    let file = base.join(json::percent_decode(uri));
                    let bytes = std::fs::read(&file).map_err(|e| {
                        Broken(format!("{name}: cannot read {}: {e}", file.display()))
                    })?;
                    (bytes.into(), mime_type)
                }
            },
        };
        if bytes.starts_with(KTX2_IDENTIFIER) || mime == Some("image/ktx2") {
            return decode_ktx2(&bytes, &name)
                .map(|(width, height, rgba8)| Image {
                    name: img.name().map(String::from).unwrap_or(name),
                    width,
                    height,
                    rgba8,
                })
                .map_err(Undecodable);
        }
        let hinted = match mime {
            Some("image/png") => Some(image::ImageFormat::Png),
            Some("image/jpeg") => Some(image::ImageFormat::Jpeg),
            Some("image/webp") => Some(image::ImageFormat::WebP),
            Some("image/vnd-ms.dds") => Some(image::ImageFormat::Dds),
            _ => None,
        };
        let decoded = match (image::guess_format(&bytes), hinted) {
            (Ok(f), _) | (Err(_), Some(f)) => image::load_from_memory_with_format(&bytes, f),
            (Err(e), None) => Err(e),
        }
        .map_err(|e| {
            Undecodable(format!(
                "{name} ({}, {} bytes) does not decode: {e}",
                mime.unwrap_or("no mimeType"),
                bytes.len()
            ))
        })?;
        let rgba = decoded.to_rgba8();
        if rgba.width() == 0 || rgba.height() == 0 {
            return Err(Undecodable(format!("{name} has no pixels")));
        }
        Ok(Image {
            name: img.name().map(String::from).unwrap_or(name),
            width: rgba.width(),
            height: rgba.height(),
            rgba8: rgba.into_raw(),
        })
    }
}
