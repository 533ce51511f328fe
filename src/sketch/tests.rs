//! Pixels of small scenes checked against hand-computed values.

use glam::Vec3;
use image::RgbImage;

use super::*;
use crate::geometry::{self, ElementClass};
use crate::scene::{Scene, SceneAtom};
use crate::structure::Element;
use crate::viewport::Viewport;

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
    // Pixel centre at (523.5, 512.5), 11.51 px out: within the outline
    // [11, 12] (grey 255), covered 12 − 11.51 + 0.5 = 0.989 → 252.2.
    assert_eq!(px(img, 523, 512), [252, 252, 252]);
    // 12.51 px out: outside the atom; the outline stays inside.
    assert_eq!(px(img, 524, 512), [0, 0, 0]);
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
    // The footprint is the disc: the simple sketch (no outline) and the
    // full sketch cover the same pixels.
    for (a, b) in img.pixels().zip(simple.pixels()) {
        assert_eq!(a.0 == [0, 0, 0], b.0 == [0, 0, 0]);
    }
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
    assert!(
        ring[0] == ring[1] && ring[1] == ring[2] && ring[0] > 100,
        "{ring:?}"
    );
    // Precise mode keeps the sub-pixel centre instead.
    let precise = draw(&s, SketchMode::Precise, false).full;
    assert_ne!(px(&precise, 95, 128), px(&precise, 106, 128));
}
