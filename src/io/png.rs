//! PNG output (8-bit sRGB) through the `image` crate, written atomically.

use std::path::Path;

/// Encodes `rgb` (rows of `width` RGB bytes, top row first) as PNG.
pub fn encode_rgb8(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, String> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| e.to_string())?;
    Ok(out)
}

/// Writes `rgb` as a PNG file at `path` (atomically).
pub fn write_rgb8(path: &Path, rgb: &[u8], width: u32, height: u32) -> std::io::Result<()> {
    let bytes = encode_rgb8(rgb, width, height).map_err(std::io::Error::other)?;
    super::write_atomic(path, &bytes)
}
