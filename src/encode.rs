//! PNG encoding (the `image` crate's encoder).

use image::ImageEncoder;
use image::RgbImage;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};

use crate::error::Error;

/// Encodes an RGB image as PNG: fast deflate with the Paeth filter.
/// Measured on real renders (`cargo bench --bench encode`, chalk 1024²):
/// Paeth gives the adaptive filter's size (687 KiB) in 3.8 ms instead of
/// 4.5; default compression saves 6 % for 145 ms.
pub fn png(img: &RgbImage) -> Result<Vec<u8>, Error> {
    let mut out = Vec::with_capacity(img.as_raw().len() / 2);
    PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Paeth)
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| Error::Encode(e.to_string()))?;
    Ok(out)
}
