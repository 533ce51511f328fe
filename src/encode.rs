//! Image encoding with the `image` crate's encoders, one function per
//! format: PNG (the default), lossless WebP and JPEG. PNG and WebP carry
//! alpha (transparent backgrounds); JPEG has none.

use image::codecs::jpeg::JpegEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::codecs::webp::WebPEncoder;
use image::{ImageBuffer, ImageEncoder, PixelWithColorType, RgbImage, RgbaImage};
use serde::{Deserialize, Serialize};

use crate::error::Error;

/// An output image format.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    #[default]
    Png,
    /// Lossless WebP.
    Webp,
    Jpeg,
}

/// JPEG quality when none is given, and the range accepted.
pub const DEFAULT_JPEG_QUALITY: u8 = 90;
pub const JPEG_QUALITY: std::ops::RangeInclusive<u8> = 1..=100;

impl Format {
    /// Every format, in the order content negotiation prefers them.
    pub const ALL: [Format; 3] = [Format::Png, Format::Webp, Format::Jpeg];

    /// The option value ("png", "webp", "jpeg").
    pub fn name(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Webp => "webp",
            Format::Jpeg => "jpeg",
        }
    }

    pub fn media_type(self) -> &'static str {
        match self {
            Format::Png => "image/png",
            Format::Webp => "image/webp",
            Format::Jpeg => "image/jpeg",
        }
    }

    /// The format of a file name extension (case-insensitive).
    pub fn from_extension(ext: &str) -> Option<Format> {
        match ext.to_ascii_lowercase().as_str() {
            "png" => Some(Format::Png),
            "webp" => Some(Format::Webp),
            "jpg" | "jpeg" => Some(Format::Jpeg),
            _ => None,
        }
    }

    pub fn has_alpha(self) -> bool {
        self != Format::Jpeg
    }
}

/// A format with its settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub struct Encoding {
    pub format: Format,
    /// JPEG quality (1–100); `None` for the lossless formats.
    pub quality: Option<u8>,
}

impl Default for Encoding {
    fn default() -> Self {
        Encoding {
            format: Format::Png,
            quality: None,
        }
    }
}

impl Encoding {
    /// Checks a format and quality: quality only for JPEG, within
    /// [`JPEG_QUALITY`] (default [`DEFAULT_JPEG_QUALITY`]).
    pub fn new(format: Format, quality: Option<u32>) -> Result<Encoding, Error> {
        let quality = match (format, quality) {
            (Format::Jpeg, None) => Some(DEFAULT_JPEG_QUALITY),
            (Format::Jpeg, Some(q)) => Some(
                u8::try_from(q)
                    .ok()
                    .filter(|q| JPEG_QUALITY.contains(q))
                    .ok_or_else(|| Error::Options {
                        option: "quality",
                        message: format!(
                            "must be between {} and {}, got {q}",
                            JPEG_QUALITY.start(),
                            JPEG_QUALITY.end()
                        ),
                    })?,
            ),
            (_, Some(_)) => {
                return Err(Error::Options {
                    option: "quality",
                    message: format!("applies to JPEG only; {} is lossless", format.name()),
                });
            }
            (_, None) => None,
        };
        Ok(Encoding { format, quality })
    }
}

/// Pixels to encode: opaque, or with alpha.
#[derive(Clone, Copy)]
pub enum Pixels<'a> {
    Rgb(&'a RgbImage),
    Rgba(&'a RgbaImage),
}

/// Encodes in the chosen format; JPEG of pixels with alpha is refused.
pub fn encode(pixels: Pixels, encoding: Encoding) -> Result<Vec<u8>, Error> {
    match (encoding.format, pixels) {
        (Format::Png, Pixels::Rgb(img)) => png(img),
        (Format::Png, Pixels::Rgba(img)) => png(img),
        (Format::Webp, Pixels::Rgb(img)) => webp(img),
        (Format::Webp, Pixels::Rgba(img)) => webp(img),
        (Format::Jpeg, Pixels::Rgb(img)) => {
            jpeg(img, encoding.quality.unwrap_or(DEFAULT_JPEG_QUALITY))
        }
        (Format::Jpeg, Pixels::Rgba(_)) => Err(Error::Options {
            option: "format",
            message: "JPEG has no alpha channel; a transparent background needs png or webp".into(),
        }),
    }
}

fn failed(e: image::ImageError) -> Error {
    Error::Encode(e.to_string())
}

/// Encodes as PNG: fast deflate with the Paeth filter. Measured on real
/// renders (`cargo bench --bench encode`, chalk 1024²): Paeth gives the
/// adaptive filter's size (687 KiB) in 3.8 ms instead of 4.5; default
/// compression saves 6 % for 145 ms.
pub fn png<P: PixelWithColorType<Subpixel = u8>>(
    img: &ImageBuffer<P, Vec<u8>>,
) -> Result<Vec<u8>, Error> {
    let mut out = Vec::with_capacity(img.as_raw().len() / 2);
    PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Paeth)
        .write_image(img.as_raw(), img.width(), img.height(), P::COLOR_TYPE)
        .map_err(failed)?;
    Ok(out)
}

/// Encodes as lossless WebP (the `image` crate's encoder has no lossy
/// mode).
pub fn webp<P: PixelWithColorType<Subpixel = u8>>(
    img: &ImageBuffer<P, Vec<u8>>,
) -> Result<Vec<u8>, Error> {
    let mut out = Vec::with_capacity(img.as_raw().len() / 2);
    WebPEncoder::new_lossless(&mut out)
        .write_image(img.as_raw(), img.width(), img.height(), P::COLOR_TYPE)
        .map_err(failed)?;
    Ok(out)
}

/// Encodes as baseline JPEG at `quality` (1–100).
pub fn jpeg(img: &RgbImage, quality: u8) -> Result<Vec<u8>, Error> {
    let mut out = Vec::with_capacity(img.as_raw().len() / 8);
    JpegEncoder::new_with_quality(&mut out, quality)
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgb8,
        )
        .map_err(failed)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth gradient with a hard edge, like a render.
    fn picture() -> RgbImage {
        RgbImage::from_fn(64, 48, |x, y| {
            if x > 40 {
                image::Rgb([255, 255, 255])
            } else {
                image::Rgb([(x * 4) as u8, (y * 5) as u8, 128])
            }
        })
    }

    #[test]
    fn each_format_decodes_to_what_was_encoded() {
        let img = picture();
        for (format, lossless) in [
            (Format::Png, true),
            (Format::Webp, true),
            (Format::Jpeg, false),
        ] {
            let bytes = encode(Pixels::Rgb(&img), Encoding::new(format, None).unwrap()).unwrap();
            assert_eq!(
                image::guess_format(&bytes).unwrap(),
                match format {
                    Format::Png => image::ImageFormat::Png,
                    Format::Webp => image::ImageFormat::WebP,
                    Format::Jpeg => image::ImageFormat::Jpeg,
                }
            );
            let back = image::load_from_memory(&bytes).unwrap().to_rgb8();
            assert_eq!(back.dimensions(), img.dimensions());
            let worst = back
                .as_raw()
                .iter()
                .zip(img.as_raw())
                .map(|(a, b)| a.abs_diff(*b))
                .max()
                .unwrap();
            if lossless {
                assert_eq!(worst, 0, "{format:?}");
            } else {
                assert!(worst > 0 && worst < 40, "{format:?}: {worst}");
            }
        }
        // Alpha survives PNG and WebP.
        let rgba = RgbaImage::from_fn(16, 16, |x, y| {
            image::Rgba([x as u8 * 9, y as u8 * 9, 7, (x * 16 + y) as u8])
        });
        for format in [Format::Png, Format::Webp] {
            let bytes = encode(Pixels::Rgba(&rgba), Encoding::new(format, None).unwrap()).unwrap();
            assert_eq!(
                image::load_from_memory(&bytes).unwrap().to_rgba8(),
                rgba,
                "{format:?}"
            );
        }
        let e = encode(
            Pixels::Rgba(&rgba),
            Encoding::new(Format::Jpeg, None).unwrap(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("no alpha channel"), "{e}");
    }

    #[test]
    fn quality_is_for_jpeg_within_1_to_100_and_lowers_the_size() {
        assert_eq!(Encoding::new(Format::Jpeg, None).unwrap().quality, Some(90));
        assert!(Encoding::new(Format::Jpeg, Some(0)).is_err());
        assert!(Encoding::new(Format::Jpeg, Some(101)).is_err());
        assert!(Encoding::new(Format::Jpeg, Some(300)).is_err());
        let e = Encoding::new(Format::Webp, Some(80))
            .unwrap_err()
            .to_string();
        assert!(e.contains("applies to JPEG only"), "{e}");
        let img = picture();
        let size = |q| jpeg(&img, q).unwrap().len();
        assert!(size(20) < size(95));
        assert_eq!(Format::from_extension("JPG"), Some(Format::Jpeg));
        assert_eq!(Format::from_extension("tiff"), None);
    }
}
