//! PNG encoding (the `image` crate's encoder).

use image::ImageEncoder;
use image::RgbImage;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};

use crate::error::Error;

/// Encodes an RGB image as PNG. Fast compression with adaptive filtering:
/// renders are photographic, so heavier compression buys little and costs
/// tens of milliseconds at 1024².
pub fn png(img: &RgbImage) -> Result<Vec<u8>, Error> {
    let mut out = Vec::with_capacity(img.as_raw().len() / 2);
    PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Adaptive)
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| Error::Encode(e.to_string()))?;
    Ok(out)
}
