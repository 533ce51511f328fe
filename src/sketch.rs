//! The sketch: the generator's input image. Each atom is three concentric
//! anti-aliased discs (a spherical gradient) with a depth-grey outline,
//! painted far to near. Red/green encode the element class, blue the depth
//! (B = 255·d/d_max: near is dark, as in the original code).
//!
//! Two modes, versioned so a model is never fed a sketch it was not trained
//! on:
//! - `Precise` (this project's models): sub-pixel centres and radii, and the
//!   gradient's depth offsets in Å (vdw·√(1−f²)), so the drawing matches the
//!   3D scene to a fraction of a pixel and does not change with image size.
//! - `Compat` (the original's quirks): centres truncated to integers, disc
//!   radii floored, depth offsets taken in pixels. For original-style models.

use image::RgbImage;
use serde::{Deserialize, Serialize};

use crate::geometry::{self, ElementClass};
use crate::scene::Scene;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SketchMode {
    #[default]
    Precise,
    Compat,
}

impl SketchMode {
    /// The string a model's manifest entry records.
    pub fn version(self) -> &'static str {
        match self {
            SketchMode::Precise => "p2p-precise-1",
            SketchMode::Compat => "p2p-compat-1",
        }
    }

    pub fn from_version(v: &str) -> Option<SketchMode> {
        [SketchMode::Precise, SketchMode::Compat]
            .into_iter()
            .find(|m| m.version() == v)
    }
}

/// Red/green code of an element class.
pub fn element_code(class: ElementClass) -> (u8, u8) {
    match class {
        ElementClass::C | ElementClass::Other => (255, 255),
        ElementClass::N => (255, 0),
        ElementClass::O => (0, 255),
        ElementClass::H => (0, 128),
        ElementClass::P => (128, 128),
        ElementClass::S | ElementClass::Se => (128, 0),
        ElementClass::HeavyHalideAlkali => (64, 0),
        ElementClass::LightHalide => (0, 64),
        ElementClass::Metal => (64, 64),
    }
}

pub struct Sketch {
    pub full: RgbImage,
    /// Largest disc only, no outline: the colorization mask and depth.
    pub simple: Option<RgbImage>,
}

/// Gradient steps: disc k has radius f·r with f = 1, 2/3, 1/3.
const STEPS: [f32; 3] = [1.0, 2.0 / 3.0, 1.0 / 3.0];

/// One atom's drawing parameters, ready for the pixel loop.
struct Disc {
    cx: f32,
    cy: f32,
    /// Radii of the three discs, largest first.
    r: [f32; 3],
    /// Colours of the three discs (same R/G, blue per depth step).
    c: [[f32; 3]; 3],
    grey: f32,
}

fn quantize(v: f32) -> f32 {
    v.round().clamp(0.0, 255.0)
}

fn disc(scene: &Scene, i: usize, mode: SketchMode) -> Disc {
    let a = &scene.atoms[i];
    let proj = &scene.projection;
    let (u, v) = proj.project(a.pos);
    let r_px = proj.radius_px(a.radius, a.pos.z);
    let d = geometry::depth(a.pos);
    let scale = 255.0 / scene.d_max;
    let (rr, gg) = element_code(a.class);
    let (rr, gg) = (rr as f32, gg as f32);
    let mut r = [0.0; 3];
    let mut c = [[0.0; 3]; 3];
    for (k, f) in STEPS.iter().enumerate() {
        let lift = (1.0 - f * f).sqrt();
        let (rk, dk) = match mode {
            SketchMode::Precise => (f * r_px, d - a.radius * lift),
            SketchMode::Compat => ((f * r_px).floor(), d - r_px * lift),
        };
        r[k] = rk;
        c[k] = [rr, gg, quantize(dk * scale)];
    }
    let (cx, cy) = match mode {
        SketchMode::Precise => (u, v),
        SketchMode::Compat => (u.trunc(), v.trunc()),
    };
    Disc {
        cx,
        cy,
        r,
        c,
        grey: quantize(d * scale),
    }
}

/// Area coverage of a pixel whose centre is `dist` from a disc of radius
/// `radius` (a one-pixel linear ramp across the edge).
#[inline(always)]
fn cov(radius: f32, dist: f32) -> f32 {
    (radius - dist + 0.5).clamp(0.0, 1.0)
}

#[inline(always)]
fn blend(dst: &mut [f32; 3], src: &[f32; 3], a: f32) {
    for k in 0..3 {
        dst[k] += (src[k] - dst[k]) * a;
    }
}

/// Draws the scene's sketch (and its simple variant when `simple`).
pub fn draw(scene: &Scene, mode: SketchMode, simple: bool) -> Sketch {
    let size = scene.projection.size;
    let mut full = RgbImage::new(size, size);
    let mut simple_img = simple.then(|| RgbImage::new(size, size));
    // Painter's algorithm: farthest first. A stable radix sort keeps input
    // order among equal depths and is O(n) for million-atom scenes.
    let mut order: Vec<(f32, u32)> = scene
        .atoms
        .iter()
        .enumerate()
        .map(|(i, a)| (-geometry::depth(a.pos), i as u32))
        .collect();
    radsort::sort_by_key(&mut order, |e| e.0);
    let s = size as i64;
    let stride = size as usize * 3;
    for &(_, i) in &order {
        let dsc = disc(scene, i as usize, mode);
        let outer = dsc.r[0] + 1.0;
        let inner = dsc.r[2] - 0.5;
        let inner2 = if inner > 0.0 { inner * inner } else { -1.0 };
        let outer2 = outer * outer;
        let x0 = ((dsc.cx - outer).floor() as i64).clamp(0, s) as usize;
        let x1 = ((dsc.cx + outer).ceil() as i64).clamp(0, s) as usize;
        let y0 = ((dsc.cy - outer).floor() as i64).clamp(0, s) as usize;
        let y1 = ((dsc.cy + outer).ceil() as i64).clamp(0, s) as usize;
        let core = dsc.c[2].map(|v| v as u8);
        let grey = [dsc.grey; 3];
        for y in y0..y1 {
            let dy = y as f32 + 0.5 - dsc.cy;
            let row = &mut full.as_mut()[y * stride..(y + 1) * stride];
            for x in x0..x1 {
                let dx = x as f32 + 0.5 - dsc.cx;
                let dd = dx * dx + dy * dy;
                if dd >= outer2 {
                    continue;
                }
                let px = &mut row[x * 3..x * 3 + 3];
                if dd <= inner2 {
                    px.copy_from_slice(&core);
                } else {
                    let dist = dd.sqrt();
                    let mut acc = [px[0] as f32, px[1] as f32, px[2] as f32];
                    blend(&mut acc, &dsc.c[0], cov(dsc.r[0], dist));
                    let ring = cov(dsc.r[0] + 0.5, dist) - cov(dsc.r[0] - 0.5, dist);
                    blend(&mut acc, &grey, ring);
                    blend(&mut acc, &dsc.c[1], cov(dsc.r[1], dist));
                    blend(&mut acc, &dsc.c[2], cov(dsc.r[2], dist));
                    for k in 0..3 {
                        px[k] = acc[k].round() as u8;
                    }
                }
            }
            if let Some(img) = simple_img.as_mut() {
                let row = &mut img.as_mut()[y * stride..(y + 1) * stride];
                for x in x0..x1 {
                    let dx = x as f32 + 0.5 - dsc.cx;
                    let a = cov(dsc.r[0], (dx * dx + dy * dy).sqrt());
                    if a <= 0.0 {
                        continue;
                    }
                    let px = &mut row[x * 3..x * 3 + 3];
                    let mut acc = [px[0] as f32, px[1] as f32, px[2] as f32];
                    blend(&mut acc, &dsc.c[0], a);
                    for k in 0..3 {
                        px[k] = acc[k].round() as u8;
                    }
                }
            }
        }
    }
    Sketch {
        full,
        simple: simple_img,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SceneAtom;
    use crate::structure::Element;
    use crate::viewport::Viewport;
    use glam::Vec3;

    fn atom(el: &str, x: f32, y: f32, z: f32) -> SceneAtom {
        let element = Element::new(el).unwrap();
        SceneAtom {
            pos: Vec3::new(x, y, z),
            radius: geometry::vdw_radius(element.as_str()),
            element,
            class: ElementClass::of(element.as_str()),
        }
    }

    fn scene(size: u32, atoms: Vec<SceneAtom>) -> Scene {
        let d_max = atoms.iter().map(|a| a.pos.length()).fold(0.0, f32::max);
        Scene {
            projection: geometry::Projection::new(size),
            atoms_total: atoms.len(),
            atoms_off_canvas: 0,
            atoms,
            d_max,
            viewport: Viewport::default(),
        }
    }

    fn px(img: &RgbImage, x: u32, y: u32) -> [u8; 3] {
        img.get_pixel(x, y).0
    }

    /// One carbon at z = 200.9458 Å in a 1024² image: focal 1418.5 px, so
    /// r = 1.7 / 200.9458 · 1418.5 = 12.000 px, centred on (512, 512).
    /// d = d_max, so the outer disc's blue is 255 and the outline grey 255.
    /// Core: B = 255·(1 − 1.7·√(8/9)/200.9458) = 252.97 → 253.
    /// Middle: B = 255·(1 − 1.7·√(5/9)/200.9458) = 253.39 → 253; the
    /// outer disc (8–12 px from the centre) has B = 255.
    #[test]
    fn one_atom_hand_computed() {
        let s = scene(1024, vec![atom("C", 0.0, 0.0, 200.9458)]);
        let sk = draw(&s, SketchMode::Precise, true);
        let img = &sk.full;
        assert_eq!(px(img, 512, 512), [255, 255, 253]);
        assert_eq!(px(img, 511, 511), [255, 255, 253]);
        // Pixel centre 6.5 px right of the centre: inside the middle disc
        // (radius 8), outside the core (radius 4).
        assert_eq!(px(img, 518, 512), [255, 255, 253]);
        // 9.5 px right: the outer disc only.
        assert_eq!(px(img, 521, 512), [255, 255, 255]);
        // Pixel centre at (524.5, 512.5), 12.51 px out: the disc covers 0,
        // the outline (grey 255) 12.5 − 12.51 + 0.5 = 0.49 → 124.95 → 125.
        assert_eq!(px(img, 524, 512), [125, 125, 125]);
        // Far outside: background.
        assert_eq!(px(img, 530, 512), [0, 0, 0]);
        assert_eq!(px(img, 0, 0), [0, 0, 0]);
        // The simple variant: one disc, blue 255, no outline.
        let simple = sk.simple.as_ref().unwrap();
        assert_eq!(px(simple, 512, 512), [255, 255, 255]);
        assert_eq!(px(simple, 521, 512), [255, 255, 255]);
        assert_eq!(px(simple, 524, 512), [0, 0, 0]);
        // Symmetric about the centre (centre at a pixel corner).
        assert_eq!(px(img, 500, 512), px(img, 523, 512));
        assert_eq!(px(img, 512, 500), px(img, 512, 523));
    }

    /// An oxygen in front of a carbon: where they overlap the oxygen wins,
    /// whatever the input order; blue is scaled by the farther atom.
    #[test]
    fn near_atom_paints_over_far_atom() {
        // O at z=100 centred; C at z=120, 2 Å right.
        let o = atom("O", 0.0, 0.0, 100.0);
        let c = atom("C", 2.0, 0.0, 120.0);
        let a = draw(&scene(256, vec![o, c]), SketchMode::Precise, false).full;
        let b = draw(&scene(256, vec![c, o]), SketchMode::Precise, false).full;
        assert_eq!(a, b);
        // d_max = |(2, 0, 120)| = 120.01667; O core blue
        // = 255·(100 − 1.52·√(8/9))/120.01667 = 209.43 → 209.
        assert_eq!(px(&a, 128, 128), [0, 255, 209]);
        // O radius at 256²: 1.52/100·354.625 = 5.39 px (discs 5.39, 3.59,
        // 1.80). Pixel x = 130 (centre 130.5, 2.55 px out) is in O's middle
        // disc, which also overlaps C: O wins,
        // B = 255·(100 − 1.52·√(5/9))/120.01667 = 210.06 → 210.
        assert_eq!(px(&a, 130, 128), [0, 255, 210]);
        // C centre at u = 2/120·354.625 + 128 = 133.91, radius 5.02 px
        // (middle disc 3.35). Pixel x = 136 is 8.5 px from O (outside it)
        // and 2.64 px from C, in C's middle disc:
        // B = 255·(120.01667 − 1.7·√(5/9))/120.01667 = 252.31 → 252.
        assert_eq!(px(&a, 136, 128), [255, 255, 252]);
    }

    #[test]
    fn off_canvas_atoms_do_not_change_the_image() {
        let frame = |pts: &[[f32; 3]]| crate::structure::Frame {
            positions: pts.iter().map(|p| Vec3::from_array(*p)).collect(),
            elements: pts.iter().map(|_| Element::new("C").unwrap()).collect(),
        };
        let v = Viewport::default();
        // Two atoms symmetric about the centroid, plus a far-away pair whose
        // centroid is the same, so centring does not move the first two.
        let base = Scene::build(&frame(&[[-5.0, 0.0, 0.0], [5.0, 0.0, 0.0]]), &v, 256);
        let with = Scene::build(
            &frame(&[
                [-5.0, 0.0, 0.0],
                [5.0, 0.0, 0.0],
                [-900.0, 0.0, 0.0],
                [900.0, 0.0, 0.0],
            ]),
            &v,
            256,
        );
        assert_eq!(with.atoms_off_canvas, 2);
        assert_eq!(base.atoms_off_canvas, 0);
        assert_eq!(base.d_max, with.d_max);
        let a = draw(&base, SketchMode::Precise, false).full;
        let b = draw(&with, SketchMode::Precise, false).full;
        assert_eq!(a, b);
    }

    /// Compat mode truncates the centre and floors radii: an atom whose
    /// projected centre is at x = 100.9 is drawn centred on x = 100.
    #[test]
    fn compat_truncates_centres_and_floors_radii() {
        let p = geometry::Projection::new(256);
        let z = 100.0;
        let x = (100.9 - 128.0) * z / p.focal_px;
        let s = scene(256, vec![atom("N", x, 0.0, z)]);
        let img = draw(&s, SketchMode::Compat, false).full;
        // r = 1.55/100·354.625 = 5.497 → outer disc radius 5, core 1.
        // Symmetric about x = 100 (pixels 99 and 100 straddle it).
        assert_eq!(px(&img, 99, 128), px(&img, 100, 128));
        assert_eq!(px(&img, 95, 128), px(&img, 104, 128));
        assert_eq!(px(&img, 100, 128)[..2], [255, 0]);
        // Pixel centre 105.5 is 5.5 px out: on the outline ring of radius 5.
        let ring = px(&img, 105, 128);
        assert!(ring[0] == ring[1] && ring[1] == ring[2] && ring[0] > 100, "{ring:?}");
        // Precise mode keeps the sub-pixel centre instead.
        let precise = draw(&s, SketchMode::Precise, false).full;
        assert_ne!(px(&precise, 95, 128), px(&precise, 106, 128));
    }

    #[test]
    fn element_codes_and_versions() {
        assert_eq!(element_code(ElementClass::of("SE")), (128, 0));
        assert_eq!(element_code(ElementClass::of("ZN")), (64, 64));
        assert_eq!(element_code(ElementClass::of("XX")), (255, 255));
        assert_eq!(SketchMode::from_version("p2p-precise-1"), Some(SketchMode::Precise));
        assert_eq!(SketchMode::from_version("nope"), None);
    }
}
