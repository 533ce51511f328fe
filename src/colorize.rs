//! Colorization after inference (the original's formula): a per-pixel
//! weight w = grey(output) · mask(simple sketch) · (1 − depth) · strength,
//! optionally blurred, then output + (colour − output)·w.

use image::RgbImage;

use crate::error::Error;

pub const DEFAULT_STRENGTH: f32 = 0.5;
pub const DEFAULT_BLEND: f32 = 8.0;
/// Larger blends only smear the tint and cost time quadratically.
pub const MAX_BLEND: f32 = 64.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Colorize {
    pub color: [u8; 3],
    pub strength: f32,
    pub blend: f32,
}

/// Parses `#RRGGBB`, `RRGGBB`, `#RGB` or `RGB`.
pub fn parse_color(s: &str) -> Result<[u8; 3], Error> {
    let hex = s.trim().trim_start_matches('#');
    let bad = || Error::Options {
        option: "color",
        message: format!("expected a hex colour like #33aa55 or 3a5, got {s:?}"),
    };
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

impl Colorize {
    pub fn new(color: &str, strength: Option<f32>, blend: Option<f32>) -> Result<Colorize, Error> {
        let strength = strength.unwrap_or(DEFAULT_STRENGTH);
        let blend = blend.unwrap_or(DEFAULT_BLEND);
        if !(0.0..=1.0).contains(&strength) {
            return Err(Error::Options {
                option: "color_strength",
                message: format!("must be between 0 and 1, got {strength}"),
            });
        }
        if !(0.0..=MAX_BLEND).contains(&blend) {
            return Err(Error::Options {
                option: "color_blend",
                message: format!("must be between 0 and {MAX_BLEND}, got {blend}"),
            });
        }
        Ok(Colorize {
            color: parse_color(color)?,
            strength,
            blend,
        })
    }
}

fn grey(px: &[u8]) -> f32 {
    (px[0] as f32 + px[1] as f32 + px[2] as f32) / 3.0 / 255.0
}

/// The colour-intensity matrix w (row-major, one value per pixel).
pub fn weights(output: &RgbImage, simple: &RgbImage, c: &Colorize) -> Vec<f32> {
    let w: Vec<f32> = output
        .as_raw()
        .chunks_exact(3)
        .zip(simple.as_raw().chunks_exact(3))
        .map(|(o, p)| {
            let mask = if p.iter().any(|&v| v > 0) { 1.0 } else { 0.0 };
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

/// Normalised blur with weights exp(−d²/(0.5ρ)²) over offsets with d ≤ ρ.
fn blur(src: &[f32], w: usize, h: usize, radius: usize) -> Vec<f32> {
    if radius == 0 {
        return src.to_vec();
    }
    let r = radius as isize;
    let pw = w + 2 * radius;
    // Padded copy so the tap loop below runs over contiguous rows.
    let mut pad = vec![0.0f32; pw * (h + 2 * radius)];
    for py in 0..h + 2 * radius {
        let sy = reflect(py as isize - r, h);
        for px in 0..pw {
            pad[py * pw + px] = src[sy * w + reflect(px as isize - r, w)];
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
    let mut out = vec![0.0f32; w * h];
    for &(dy, dx, wt) in &taps {
        let wt = wt / total;
        for y in 0..h {
            let row = &pad[(y as isize + r + dy) as usize * pw + (r + dx) as usize..][..w];
            for (o, s) in out[y * w..(y + 1) * w].iter_mut().zip(row) {
                *o += wt * s;
            }
        }
    }
    out
}

/// Applies the tint to the generator output.
pub fn apply(output: &RgbImage, simple: &RgbImage, c: &Colorize) -> RgbImage {
    let w = weights(output, simple, c);
    let mut out = output.clone();
    for (px, wt) in out.as_mut().chunks_exact_mut(3).zip(w) {
        for k in 0..3 {
            let o = px[k] as f32;
            px[k] = (o + (c.color[k] as f32 - o) * wt).round().clamp(0.0, 255.0) as u8;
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
        let w = weights(&out, &simple, &c);
        assert!(w[129] > 0.0 && w[130] == 0.0, "{} {}", w[129], w[130]);
    }
}
