//! Transparent backgrounds. The generator paints every molecule over white;
//! a transparent render takes its alpha from the sketch's coverage of the
//! atoms (exact, anti-aliased as drawn: `Sketch::coverage`) and
//! un-composites the colour from that white: a pixel of coverage a and
//! rendered colour c has the foreground (c − (1 − a)·255)/a, so the PNG
//! over white is the render again. A style with a floor shadow keeps it
//! outside the molecule as partial black, alpha = 1 − luminance/255, so the
//! shadow darkens whatever the image is placed on.

use image::{GrayImage, RgbImage, RgbaImage};
use serde::{Deserialize, Serialize};

/// What is behind the molecule.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum Background {
    /// The generator's white (RGB output).
    #[default]
    White,
    /// Alpha from the atoms' coverage (RGBA output: PNG or WebP).
    Transparent,
}

/// Styles whose renders hold a floor shadow around the molecule (the
/// teacher's shadow-catching floor, `floor=True` in
/// training/teacher/styles.py).
pub const FLOOR_SHADOW_STYLES: &[&str] = &["chalk_shadow"];

pub fn casts_floor_shadow(style: &str) -> bool {
    FLOOR_SHADOW_STYLES.contains(&style)
}

/// Luminance weights of sRGB (Rec. 709) primaries.
const LUMA: [f32; 3] = [0.2126, 0.7152, 0.0722];

fn luminance(px: &[u8]) -> f32 {
    (0..3).map(|k| LUMA[k] * px[k] as f32).sum()
}

fn to_byte(v: f32) -> u8 {
    (v + 0.5).clamp(0.0, 255.0) as u8
}

/// The render with a transparent background: alpha from `coverage`, colour
/// un-composited from white; with `floor_shadow`, uncovered pixels are
/// black with the shadow's darkness as alpha.
pub fn cut_out(render: &RgbImage, coverage: &GrayImage, floor_shadow: bool) -> RgbaImage {
    let (w, h) = render.dimensions();
    let mut out = RgbaImage::new(w, h);
    for ((o, c), &a8) in out
        .as_mut()
        .chunks_exact_mut(4)
        .zip(render.as_raw().chunks_exact(3))
        .zip(coverage.as_raw())
    {
        if a8 == 0 {
            if floor_shadow {
                o[3] = to_byte(255.0 - luminance(c));
            }
            continue;
        }
        let a = a8 as f32 / 255.0;
        for k in 0..3 {
            o[k] = to_byte((c[k] as f32 - (1.0 - a) * 255.0) / a);
        }
        o[3] = a8;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Composites an RGBA pixel over an opaque background colour.
    fn over(px: [u8; 4], bg: [u8; 3]) -> [f32; 3] {
        let a = px[3] as f32 / 255.0;
        [0, 1, 2].map(|k| px[k] as f32 * a + bg[k] as f32 * (1.0 - a))
    }

    #[test]
    fn uncomposites_from_white_and_keeps_the_shadow_as_black() {
        // Pixels: fully covered; half covered (a grey 100 over white gives
        // c = 177.5 → 178); uncovered white; uncovered shadow (grey 155).
        let render = RgbImage::from_raw(
            4,
            1,
            vec![90, 120, 200, 178, 178, 178, 255, 255, 255, 155, 155, 155],
        )
        .unwrap();
        let coverage = GrayImage::from_raw(4, 1, vec![255, 128, 0, 0]).unwrap();
        let plain = cut_out(&render, &coverage, false);
        assert_eq!(plain.get_pixel(0, 0).0, [90, 120, 200, 255]);
        // (178 − (1 − 128/255)·255)/(128/255) = 101.6 → 102.
        assert_eq!(plain.get_pixel(1, 0).0, [102, 102, 102, 128]);
        assert_eq!(plain.get_pixel(2, 0).0, [0, 0, 0, 0]);
        assert_eq!(plain.get_pixel(3, 0).0, [0, 0, 0, 0]);
        let shadow = cut_out(&render, &coverage, true);
        // Inside the molecule the coverage rules, shadow or not.
        assert_eq!(shadow.get_pixel(1, 0).0, plain.get_pixel(1, 0).0);
        assert_eq!(shadow.get_pixel(2, 0).0, [0, 0, 0, 0]);
        // 1 − 155/255 → alpha 100, black.
        assert_eq!(shadow.get_pixel(3, 0).0, [0, 0, 0, 100]);
        // Over white every pixel is the render again, to a grey level.
        for x in 0..4 {
            let back = over(shadow.get_pixel(x, 0).0, [255; 3]);
            let want = render.get_pixel(x, 0).0;
            for k in 0..3 {
                assert!(
                    (back[k] - want[k] as f32).abs() <= 1.0,
                    "pixel {x}: {back:?} vs {want:?}"
                );
            }
        }
        // Colours beyond what white can un-composite clamp, never wrap.
        let dark = RgbImage::from_raw(1, 1, vec![10, 10, 10]).unwrap();
        let thin = GrayImage::from_raw(1, 1, vec![25]).unwrap();
        assert_eq!(
            cut_out(&dark, &thin, false).get_pixel(0, 0).0,
            [0, 0, 0, 25]
        );
        assert!(casts_floor_shadow("chalk_shadow") && !casts_floor_shadow("chalk"));
    }
}
