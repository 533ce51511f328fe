//! Colorization after inference (the original's formula): a per-pixel
//! weight w = grey(output) · mask · (1 − depth) · strength, optionally
//! blurred, then output + (colour − output)·w. The mask is the simple
//! sketch's footprint for the whole molecule (`color`), or a selection's
//! coverage (`colors`, `color_by`; see `selection`).

use image::{GrayImage, RgbImage};

use crate::error::Error;

pub const DEFAULT_STRENGTH: f32 = 0.5;
pub const DEFAULT_BLEND: f32 = 8.0;
/// Larger blends only smear the tint and cost time quadratically.
pub const MAX_BLEND: f32 = 64.0;

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Colorize {
    pub color: [u8; 3],
    pub strength: f32,
    pub blend: f32,
}

/// Which input of a tint was wrong, so each caller can name its own field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    Color,
    Strength,
    Blend,
}

impl Field {
    /// The whole-molecule option of this input.
    pub fn option(self) -> &'static str {
        match self {
            Field::Color => "color",
            Field::Strength => "color_strength",
            Field::Blend => "color_blend",
        }
    }
}

/// Parses `#RRGGBB`, `RRGGBB`, `#RGB` or `RGB`; the error says what was
/// expected.
pub fn parse_hex(s: &str) -> Result<[u8; 3], String> {
    let hex = s.trim().trim_start_matches('#');
    let bad = || format!("expected a hex colour like #33aa55 or 3a5, got {s:?}");
    if !hex.chars().all(|c| c.is_ascii_hexdigit()) {
        return Err(bad());
    }
    let digit = |i: usize, n: usize| u8::from_str_radix(&hex[i..i + n], 16).map_err(|_| bad());
    match hex.len() {
        6 => Ok([digit(0, 2)?, digit(2, 2)?, digit(4, 2)?]),
        3 => Ok([digit(0, 1)? * 17, digit(1, 1)? * 17, digit(2, 1)? * 17]),
        _ => Err(bad()),
    }
}

/// [`parse_hex`] for the `color` option.
pub fn parse_color(s: &str) -> Result<[u8; 3], Error> {
    parse_hex(s).map_err(|message| Error::Options {
        option: "color",
        message,
    })
}

impl Colorize {
    /// The whole-molecule tint of the `color`, `color_strength` and
    /// `color_blend` options.
    pub fn new(color: &str, strength: Option<f32>, blend: Option<f32>) -> Result<Colorize, Error> {
        Colorize::checked(color, strength, blend).map_err(|(field, message)| Error::Options {
            option: field.option(),
            message,
        })
    }

    /// Validates a tint (defaults for what is absent); the error names the
    /// input that is wrong and says what was expected.
    pub fn checked(
        color: &str,
        strength: Option<f32>,
        blend: Option<f32>,
    ) -> Result<Colorize, (Field, String)> {
        let (strength, blend) = strength_and_blend(strength, blend)?;
        Ok(Colorize {
            color: parse_hex(color).map_err(|m| (Field::Color, m))?,
            strength,
            blend,
        })
    }
}

/// A tint's strength and blend, defaults for what is absent, checked.
pub fn strength_and_blend(
    strength: Option<f32>,
    blend: Option<f32>,
) -> Result<(f32, f32), (Field, String)> {
    let strength = strength.unwrap_or(DEFAULT_STRENGTH);
    let blend = blend.unwrap_or(DEFAULT_BLEND);
    if !(0.0..=1.0).contains(&strength) {
        return Err((
            Field::Strength,
            format!("must be between 0 and 1, got {strength}"),
        ));
    }
    if !(0.0..=MAX_BLEND).contains(&blend) {
        return Err((
            Field::Blend,
            format!("must be between 0 and {MAX_BLEND}, got {blend}"),
        ));
    }
    Ok((strength, blend))
}

/// Where a tint applies.
#[derive(Clone, Copy, Debug)]
pub enum Mask<'a> {
    /// The whole molecule: the original's mask, 1 wherever the simple
    /// sketch has an atom.
    Molecule,
    /// A selection: its coverage (255 = all of the pixel).
    Selection(&'a GrayImage),
}

fn grey(px: &[u8]) -> f32 {
    (px[0] as f32 + px[1] as f32 + px[2] as f32) / 3.0 / 255.0
}

/// The colour-intensity matrix w (row-major, one value per pixel).
pub fn weights(output: &RgbImage, simple: &RgbImage, mask: Mask, c: &Colorize) -> Vec<f32> {
    let w: Vec<f32> = output
        .as_raw()
        .chunks_exact(3)
        .zip(simple.as_raw().chunks_exact(3))
        .enumerate()
        .map(|(i, (o, p))| {
            let mask = match mask {
                Mask::Molecule if p.iter().any(|&v| v > 0) => 1.0,
                Mask::Molecule => 0.0,
                Mask::Selection(m) => m.as_raw()[i] as f32 / 255.0,
            };
            grey(o) * mask * (1.0 - p[2] as f32 / 255.0) * c.strength
        })
        .collect();
    if c.blend > 0.0 {
        let size = output.width() as usize;
        let radius = (output.width() as f32 * c.blend / 1024.0).ceil() as usize;
        blur(&w, size, output.height() as usize, radius)
    } else {
        w
    }
}

/// Reflect-padded index (edge not repeated: −1 → 1).
fn reflect(i: isize, n: usize) -> usize {
    let n = n as isize;
    if n == 1 {
        return 0;
    }
    let period = 2 * (n - 1);
    let m = i.rem_euclid(period);
    (if m < n { m } else { period - m }) as usize
}

/// The smallest box [x0, x1) × [y0, y1) holding every nonzero value.
fn nonzero_box(src: &[f32], w: usize) -> Option<(usize, usize, usize, usize)> {
    let mut b: Option<(usize, usize, usize, usize)> = None;
    for (y, row) in src.chunks_exact(w).enumerate() {
        let (Some(first), Some(last)) = (
            row.iter().position(|v| *v != 0.0),
            row.iter().rposition(|v| *v != 0.0),
        ) else {
            continue;
        };
        b = Some(match b {
            None => (first, last + 1, y, y + 1),
            Some((x0, x1, y0, _)) => (x0.min(first), x1.max(last + 1), y0, y + 1),
        });
    }
    b
}

/// Normalised blur with weights exp(−d²/(0.5ρ)²) over offsets with d ≤ ρ.
/// Only pixels within ρ of a nonzero value can become nonzero (a reflected
/// tap lands no farther away than the tap), so the work is confined to
/// that box: a selection's mask usually covers a small part of the image.
fn blur(src: &[f32], w: usize, h: usize, radius: usize) -> Vec<f32> {
    if radius == 0 {
        return src.to_vec();
    }
    let mut out = vec![0.0f32; w * h];
    let Some((x0, x1, y0, y1)) = nonzero_box(src, w) else {
        return out;
    };
    let (ox0, ox1) = (x0.saturating_sub(radius), (x1 + radius).min(w));
    let (oy0, oy1) = (y0.saturating_sub(radius), (y1 + radius).min(h));
    let (bw, bh) = (ox1 - ox0, oy1 - oy0);
    let r = radius as isize;
    let pw = bw + 2 * radius;
    // Padded copy of the box so the tap loop below runs over contiguous rows.
    let mut pad = vec![0.0f32; pw * (bh + 2 * radius)];
    for py in 0..bh + 2 * radius {
        let sy = reflect((oy0 + py) as isize - r, h);
        for px in 0..pw {
            pad[py * pw + px] = src[sy * w + reflect((ox0 + px) as isize - r, w)];
        }
    }
    let sigma2 = (0.5 * radius as f32).powi(2);
    let mut taps = Vec::new();
    for dy in -r..=r {
        for dx in -r..=r {
            let d2 = (dx * dx + dy * dy) as f32;
            if d2 <= (radius * radius) as f32 {
                taps.push((dy, dx, (-d2 / sigma2).exp()));
            }
        }
    }
    let total: f32 = taps.iter().map(|t| t.2).sum();
    for &(dy, dx, wt) in &taps {
        let wt = wt / total;
        for y in 0..bh {
            let row = &pad[(y as isize + r + dy) as usize * pw + (r + dx) as usize..][..bw];
            for (o, s) in out[(oy0 + y) * w + ox0..][..bw].iter_mut().zip(row) {
                *o += wt * s;
            }
        }
    }
    out
}

/// Applies the tint to the generator output.
pub fn apply(output: &RgbImage, simple: &RgbImage, c: &Colorize) -> RgbImage {
    apply_all(output, simple, &[(Mask::Molecule, *c)])
}

/// Applies tints in order, each over the ones before. Every weight is
/// computed from the generator output, so a tint does not shade by the
/// colours of earlier ones.
pub fn apply_all(output: &RgbImage, simple: &RgbImage, tints: &[(Mask, Colorize)]) -> RgbImage {
    let mut out = output.clone();
    for (mask, c) in tints {
        let w = weights(output, simple, *mask, c);
        for (px, wt) in out.as_mut().chunks_exact_mut(3).zip(w) {
            for k in 0..3 {
                let o = px[k] as f32;
                px[k] = (o + (c.color[k] as f32 - o) * wt).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_colours() {
        assert_eq!(parse_color("#ff8000").unwrap(), [255, 128, 0]);
        assert_eq!(parse_color("FF8000").unwrap(), [255, 128, 0]);
        assert_eq!(parse_color("#f80").unwrap(), [255, 136, 0]);
        assert!(parse_color("#ff80").is_err());
        assert!(parse_color("red").is_err());
        assert!(parse_color("#ééé").is_err());
        assert!(Colorize::new("#fff", Some(1.5), None).is_err());
        assert!(Colorize::new("#fff", None, Some(-1.0)).is_err());
    }

    /// Output uniformly grey 200; the simple sketch is near (blue 0) on the
    /// left half, far (blue 255) in the top-right quarter and background in
    /// the bottom-right quarter. Red tint, strength 0.5, no blur.
    /// Left: w = 200/255 · 1 · 1 · 0.5 = 0.39216 →
    /// R = 200 + 55·w = 221.57 → 222, G = B = 200 − 200·w = 121.57 → 122.
    #[test]
    fn known_pixels_without_blur() {
        let out = RgbImage::from_pixel(8, 8, image::Rgb([200, 200, 200]));
        let mut simple = RgbImage::new(8, 8);
        for y in 0..8 {
            for x in 0..8 {
                if x < 4 {
                    simple.put_pixel(x, y, image::Rgb([255, 255, 0]));
                } else if y < 4 {
                    simple.put_pixel(x, y, image::Rgb([0, 255, 255]));
                }
            }
        }
        let c = Colorize::new("#ff0000", Some(0.5), Some(0.0)).unwrap();
        let res = apply(&out, &simple, &c);
        assert_eq!(res.get_pixel(0, 0).0, [222, 122, 122]);
        assert_eq!(res.get_pixel(6, 1).0, [200, 200, 200]); // farthest: no tint
        assert_eq!(res.get_pixel(6, 6).0, [200, 200, 200]); // background
        // Strength 1 on a white output near the camera: full colour.
        let white = RgbImage::from_pixel(8, 8, image::Rgb([255, 255, 255]));
        let c = Colorize::new("00ff00", Some(1.0), Some(0.0)).unwrap();
        assert_eq!(apply(&white, &simple, &c).get_pixel(1, 1).0, [0, 255, 0]);
    }

    /// A selection's mask scales the weight by its coverage; tints apply in
    /// order, each weighted by the generator output, later over earlier.
    #[test]
    fn selection_masks_weight_the_tint_and_later_tints_go_over() {
        let out = RgbImage::from_pixel(4, 1, image::Rgb([200, 200, 200]));
        let simple = RgbImage::from_pixel(4, 1, image::Rgb([255, 255, 0]));
        let mask = GrayImage::from_raw(4, 1, vec![255, 128, 0, 255]).unwrap();
        let red = Colorize::new("#ff0000", Some(0.5), Some(0.0)).unwrap();
        let w = weights(&out, &simple, Mask::Selection(&mask), &red);
        // 200/255 · 0.5 = 0.39216, times the coverage.
        assert!((w[0] - 0.392_16).abs() < 1e-5 && (w[1] - 0.392_16 * 128.0 / 255.0).abs() < 1e-5);
        assert_eq!(w[2], 0.0);
        let res = apply_all(&out, &simple, &[(Mask::Selection(&mask), red)]);
        assert_eq!(res.get_pixel(0, 0).0, [222, 122, 122]);
        assert_eq!(res.get_pixel(2, 0).0, [200, 200, 200]);
        // Blue over the whole molecule, then red over pixel 0 and 3 only.
        let only = GrayImage::from_raw(4, 1, vec![255, 0, 0, 255]).unwrap();
        let blue = Colorize::new("#0000ff", Some(0.5), Some(0.0)).unwrap();
        let both = apply_all(
            &out,
            &simple,
            &[(Mask::Molecule, blue), (Mask::Selection(&only), red)],
        );
        // Pixel 1: blue only = 122,122,222. Pixel 0: red over it with the
        // same weight: 122 + (255 − 122)·0.39216 = 174.2, 122·0.608 = 74.2,
        // 222·0.608 = 134.9.
        assert_eq!(both.get_pixel(1, 0).0, [122, 122, 222]);
        assert_eq!(both.get_pixel(0, 0).0, [174, 74, 135]);
    }

    #[test]
    fn blur_is_normalised_and_smooths_edges() {
        // Constant field stays constant, including at reflected borders.
        let flat = vec![0.25f32; 32 * 32];
        assert!(
            blur(&flat, 32, 32, 3)
                .iter()
                .all(|v| (v - 0.25).abs() < 1e-6)
        );
        // A step becomes a monotone ramp centred on the edge.
        let step: Vec<f32> = (0..64 * 4)
            .map(|i| if i % 64 < 32 { 1.0 } else { 0.0 })
            .collect();
        let b = blur(&step, 64, 4, 8);
        let row = &b[64..128];
        assert!(row.windows(2).all(|p| p[0] >= p[1] - 1e-6));
        assert!((row[31] + row[32] - 1.0).abs() < 1e-5);
        assert!(row[31] < 1.0 && row[32] > 0.0);
        assert_eq!(reflect(-1, 5), 1);
        assert_eq!(reflect(5, 5), 3);
        // Confined to the box around the nonzero values, the blur equals
        // the blur of every pixel, reflections at the border included.
        let mut blob = vec![0.0f32; 40 * 30];
        for (x, y) in [(1, 2), (2, 2), (2, 3), (20, 28), (39, 10)] {
            blob[y * 40 + x] = 0.5 + x as f32 / 80.0;
        }
        let every_pixel = |src: &[f32], r: isize| -> Vec<f32> {
            let s2 = (0.5 * r as f32).powi(2);
            let offsets: Vec<(isize, isize, f32)> = (-r..=r)
                .flat_map(|dy| (-r..=r).map(move |dx| (dy, dx)))
                .filter(|(dy, dx)| dy * dy + dx * dx <= r * r)
                .map(|(dy, dx)| (dy, dx, (-((dy * dy + dx * dx) as f32) / s2).exp()))
                .collect();
            let total: f32 = offsets.iter().map(|o| o.2).sum();
            (0..30 * 40)
                .map(|i| {
                    let (x, y) = ((i % 40) as isize, (i / 40) as isize);
                    offsets
                        .iter()
                        .map(|&(dy, dx, wt)| {
                            wt / total * src[reflect(y + dy, 30) * 40 + reflect(x + dx, 40)]
                        })
                        .sum()
                })
                .collect()
        };
        let (fast, slow) = (blur(&blob, 40, 30, 3), every_pixel(&blob, 3));
        assert!(fast.iter().zip(&slow).all(|(a, b)| (a - b).abs() < 1e-6));
        assert!(fast[0] > 0.0 && fast[10 * 40 + 20] == 0.0);
        assert!(blur(&vec![0.0; 64], 8, 8, 2).iter().all(|v| *v == 0.0));
        // Blend radius: ceil(S·b/1024) = ceil(256·8/1024) = 2 → the tint
        // reaches 2 px past the mask edge but not 3.
        let out = RgbImage::from_pixel(256, 4, image::Rgb([255, 255, 255]));
        let mut simple = RgbImage::new(256, 4);
        for y in 0..4 {
            for x in 0..128 {
                simple.put_pixel(x, y, image::Rgb([255, 255, 0]));
            }
        }
        let c = Colorize::new("#000000", Some(1.0), Some(8.0)).unwrap();
        let w = weights(&out, &simple, Mask::Molecule, &c);
        assert!(w[129] > 0.0 && w[130] == 0.0, "{} {}", w[129], w[130]);
    }
}
