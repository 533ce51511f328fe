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
        index: 0,
    }
}

/// A scene of `atoms` (frame atom i is `atoms[i]`).
fn scene(size: u32, mut atoms: Vec<SceneAtom>) -> Scene {
    for (i, a) in atoms.iter_mut().enumerate() {
        a.index = i as u32;
    }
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
    let sk = draw(&s, SketchMode::Precise, &Layers::simple());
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
    let a = draw(
        &scene(256, vec![o, c]),
        SketchMode::Precise,
        &Layers::default(),
    )
    .full;
    let b = draw(
        &scene(256, vec![c, o]),
        SketchMode::Precise,
        &Layers::default(),
    )
    .full;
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
    let frame = |pts: &[[f32; 3]]| {
        let mut f = crate::structure::Frame::default();
        for p in pts {
            f.push(Vec3::from_array(*p), Element::new("C").unwrap(), "A", 1);
        }
        f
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
    let a = draw(&base, SketchMode::Precise, &Layers::default()).full;
    let b = draw(&with, SketchMode::Precise, &Layers::default()).full;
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
    let img = draw(&s, SketchMode::Compat, &Layers::default()).full;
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
    let precise = draw(&s, SketchMode::Precise, &Layers::default()).full;
    assert_ne!(px(&precise, 95, 128), px(&precise, 106, 128));
}

/// `Near` draws Precise's discs, with blue measured from the nearest atom
/// surface (here 100 − 1.7 = 98.3 Å) over the span to the farthest centre
/// (d_max = √(20² + 200²) = 200.998 Å). Near carbon's outer disc:
/// 255·1.7/102.698 = 4.22 → 4 (Precise: 255·100/200.998 = 126.87 → 127);
/// far carbon's outer disc: 255 in both.
#[test]
fn near_measures_blue_from_the_nearest_surface() {
    let s = scene(
        1024,
        vec![atom("C", 0.0, 0.0, 100.0), atom("C", 20.0, 0.0, 200.0)],
    );
    let layers = Layers {
        coverage: true,
        ..Layers::default()
    };
    let (near, precise) = (
        draw(&s, SketchMode::Near, &layers),
        draw(&s, SketchMode::Precise, &layers),
    );
    // The same footprint (the outline's grey is a depth, so R/G differ there).
    assert_eq!(near.coverage, precise.coverage);
    let (near, precise) = (near.full, precise.full);
    // 20 px right of the near atom's centre (radius 24.1 px, middle disc 16.1).
    assert_eq!(px(&near, 532, 512), [255, 255, 4]);
    assert_eq!(px(&precise, 532, 512), [255, 255, 127]);
    // 9.5 px right of the far atom's centre (u = 512 + 0.1·1418.5 = 653.85).
    assert_eq!(px(&near, 663, 512), [255, 255, 255]);
    assert_eq!(px(&precise, 663, 512), [255, 255, 255]);
}

/// `Surface` shows each pixel's nearest sphere surface. One carbon as in
/// `one_atom_hand_computed` (r = 12.000 px about (512, 512), d = 200.9458
/// Å): d_near = d − 1.7, the span is the 40 Å floor, so blue =
/// 255·1.7·(1 − √(1 − (ρ/r)²))/40 at ρ px from the centre.
#[test]
fn surface_blue_is_the_sphere_surface_depth() {
    let sk = one_carbon(SketchMode::Surface);
    let img = &sk.full;
    // ρ = 0.71 px: 0.019 → 0 (Near: the flat core disc, 255·1.7·(1 − √(8/9))/40 = 0.62 → 1).
    assert_eq!(px(img, 512, 512), [255, 255, 0]);
    // ρ = √(6.5² + 0.5²) = 6.519 px: 255·1.7·(1 − 0.8396)/40 = 1.74 → 2.
    assert_eq!(px(img, 518, 512), [255, 255, 2]);
    // ρ = 9.51 px: 255·1.7·(1 − 0.6099)/40 = 4.23 → 4 (Near: the outer disc, 10.84 → 11).
    assert_eq!(px(img, 521, 512), [255, 255, 4]);
    // 11.51 px out: the outline (grey 11), covered 0.989 → 10.9 → 11.
    assert_eq!(px(img, 523, 512), [11, 11, 11]);
    assert_eq!(px(img, 524, 512), [0, 0, 0]);
    // For one atom of this size the footprint, coverage and simple variant are Near's.
    assert_same_footprint_and_layers(&sk, &one_carbon(SketchMode::Near));
}

/// The carbon of `one_atom_hand_computed`, with the coverage and the simple sketch.
fn one_carbon(mode: SketchMode) -> Sketch {
    let layers = Layers {
        coverage: true,
        ..Layers::simple()
    };
    draw(
        &scene(1024, vec![atom("C", 0.0, 0.0, 200.9458)]),
        mode,
        &layers,
    )
}

fn assert_same_footprint_and_layers(a: &Sketch, b: &Sketch) {
    assert_eq!(a.coverage, b.coverage);
    assert_eq!(a.simple, b.simple);
    for (p, q) in a.full.pixels().zip(b.full.pixels()) {
        assert_eq!(p.0 == [0, 0, 0], q.0 == [0, 0, 0]);
    }
}

/// `Surface2` is `Surface` with blue 255·√(level/255): the same carbon's
/// levels 0.019, 1.74 and 4.23 become 2.2, 21.1 and 32.8, the outline grey
/// 10.84 becomes 52.6 (53, covered 0.989 → 52.4). The simple sketch (the
/// depth fade colorization reads) stays on the linear scale.
#[test]
fn surface2_blue_is_the_square_root_of_surface_s() {
    let sk = one_carbon(SketchMode::Surface2);
    let img = &sk.full;
    assert_eq!(px(img, 512, 512), [255, 255, 2]);
    assert_eq!(px(img, 518, 512), [255, 255, 21]);
    assert_eq!(px(img, 521, 512), [255, 255, 33]);
    assert_eq!(px(img, 523, 512), [52, 52, 52]);
    assert_eq!(px(img, 524, 512), [0, 0, 0]);
    let linear = one_carbon(SketchMode::Surface);
    assert_same_footprint_and_layers(&sk, &linear);
    for (a, b) in img.pixels().zip(linear.full.pixels()) {
        assert!(a.0[2] >= b.0[2]);
    }
}

/// `Surface4` is `Surface` with blue dithered before rounding: the same
/// footprint and layers, each blue within one level of `Surface`'s, and over
/// the carbon's face the same mean blue (where `Surface`'s rounding steps
/// become a pattern).
#[test]
fn surface4_dithers_surface_s_blue() {
    let sk = one_carbon(SketchMode::Surface4);
    let linear = one_carbon(SketchMode::Surface);
    assert_same_footprint_and_layers(&sk, &linear);
    let (mut sum_a, mut sum_b, mut n, mut changed) = (0i64, 0i64, 0i64, 0);
    for (a, b) in sk.full.pixels().zip(linear.full.pixels()) {
        assert_eq!(a.0[..2], b.0[..2]);
        assert!(a.0[2].abs_diff(b.0[2]) <= 1, "{a:?} against {b:?}");
        if a.0 == [255, 255, a.0[2]] {
            (sum_a, sum_b, n) = (sum_a + i64::from(a.0[2]), sum_b + i64::from(b.0[2]), n + 1);
        }
        changed += usize::from(a != b);
    }
    assert!(
        n > 300 && changed > 50,
        "{n} face pixels, {changed} changed"
    );
    let mean_diff = (sum_a - sum_b) as f64 / n as f64;
    assert!(mean_diff.abs() < 0.1, "mean blue moved by {mean_diff}");
}

/// Two overlapping atoms at about the same depth: the painted modes give
/// the nearer centre its whole disc, `Surface` splits them where their
/// spheres meet (near the midpoint, x ≈ 512), whatever the input order
/// (barring exact ties in depth).
#[test]
fn surface_splits_overlapping_atoms_where_the_spheres_meet() {
    // N 1.55 Å at x = −0.75 (u = 501.4, r = 22.0 px), O 1.52 Å at x = 0.75,
    // 0.01 Å farther (u = 522.6, r = 21.6 px).
    let (n, o) = (atom("N", -0.75, 0.0, 100.0), atom("O", 0.75, 0.0, 100.01));
    let a = draw(
        &scene(1024, vec![n, o]),
        SketchMode::Surface,
        &Layers::default(),
    )
    .full;
    let b = draw(
        &scene(1024, vec![o, n]),
        SketchMode::Surface,
        &Layers::default(),
    )
    .full;
    assert_eq!(a, b);
    let painted = draw(
        &scene(1024, vec![n, o]),
        SketchMode::Near,
        &Layers::default(),
    )
    .full;
    // x = 515.5: 14.1 px from N (ρ/r = 0.64: z = 100 − 1.55·0.77 = 98.81),
    // 7.1 px from O (ρ/r = 0.33: z = 100.01 − 1.52·0.94 = 98.58): O's.
    assert_eq!(px(&a, 515, 512)[..2], [0, 255]);
    assert_eq!(px(&painted, 515, 512)[..2], [255, 0]);
    // Mirrored, x = 508.5: N's (98.53 against 98.86) in both.
    assert_eq!(px(&a, 508, 512)[..2], [255, 0]);
    assert_eq!(px(&painted, 508, 512)[..2], [255, 0]);
    // Each side's blue grows away from the seam: the surface recedes towards each rim.
    assert!(px(&a, 505, 512)[2] < px(&a, 490, 512)[2]);
    assert!(px(&a, 525, 512)[2] < px(&a, 540, 512)[2]);
}

/// The pixels where `Surface3` differs from `Surface2`.
fn crease_pixels(atoms: Vec<SceneAtom>) -> Vec<(u32, u32, [u8; 3])> {
    let s = scene(1024, atoms);
    let (with, without) = (
        draw(&s, SketchMode::Surface3, &Layers::default()).full,
        draw(&s, SketchMode::Surface2, &Layers::default()).full,
    );
    with.enumerate_pixels()
        .filter(|&(x, y, p)| p.0 != px(&without, x, y))
        .map(|(x, y, p)| (x, y, p.0))
        .collect()
}

/// The N and O of `surface_splits_overlapping_atoms_where_the_spheres_meet`
/// (r ≈ 22 px, O 0.01 Å farther): `Surface3` adds one grey pixel per row
/// where their spheres meet, on the rear atom's (O's) side of the seam, and
/// nothing else; the input order does not matter.
#[test]
fn surface3_lines_where_two_spheres_intersect() {
    let (n, o) = (atom("N", -0.75, 0.0, 100.0), atom("O", 0.75, 0.0, 100.01));
    let line = crease_pixels(vec![n, o]);
    assert!(line.len() > 20, "{} crease pixels", line.len());
    assert_eq!(crease_pixels(vec![o, n]), line);
    let on_row = |y: u32| line.iter().filter(|p| p.1 == y).count();
    assert_eq!(on_row(512), 1);
    assert_eq!(on_row(500), 1);
    let plain = draw(
        &scene(1024, vec![n, o]),
        SketchMode::Surface2,
        &Layers::default(),
    )
    .full;
    for &(x, y, c) in &line {
        assert!(c[0] == c[1] && c[1] == c[2], "grey, not {c:?}");
        assert!((505..=520).contains(&x), "column {x}");
        // O's code (0, 255), or near the rims O's blended with its outline.
        let [r, g, _] = px(&plain, x, y);
        assert!(g > r, "O's pixel, not ({r}, {g})");
    }
}

/// The seam of two atoms one above the other lies on a band edge (row 512,
/// `BAND_ROWS` 64): the line is drawn across it, one pixel per column.
#[test]
fn surface3_lines_cross_band_edges() {
    let line = crease_pixels(vec![
        atom("C", 0.0, -0.75, 100.0),
        atom("C", 0.0, 0.75, 100.01),
    ]);
    assert_eq!(line.iter().filter(|p| p.0 == 512).count(), 1);
    assert_eq!(line.iter().filter(|p| p.0 == 520).count(), 1);
}

/// No line where one atom's rim lies over another that it does not
/// intersect (the rim outline marks that), nor between atoms of a few
/// pixels (they would be all line).
#[test]
fn surface3_lines_no_rims_and_no_small_atoms() {
    assert_eq!(
        crease_pixels(vec![atom("C", 0.0, 0.0, 100.0), atom("C", 1.0, 0.0, 105.0)]),
        vec![]
    );
    assert_eq!(
        crease_pixels(vec![
            atom("C", -0.75, 0.0, 1000.0),
            atom("C", 0.75, 0.0, 1000.01)
        ]),
        vec![]
    );
}

/// `Surface`'s culling (settled pixels, skipped depths, bands) changes
/// nothing: a few hundred atoms of mixed radii, across band and bitmask
/// word boundaries, against every atom tested at every pixel.
#[test]
fn surface_matches_a_brute_force_depth_test() {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut rand = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let elements = ["C", "N", "O", "H", "S", "K", "FE"];
    let atoms: Vec<SceneAtom> = (0..300)
        .map(|i| {
            let (x, y, z) = (
                rand() * 16.0 - 8.0,
                rand() * 16.0 - 8.0,
                40.0 + rand() * 20.0,
            );
            atom(elements[i % elements.len()], x, y, z)
        })
        .collect();
    let s = scene(192, atoms);
    let layers = Layers {
        coverage: true,
        ..Layers::default()
    };
    let sk = draw(&s, SketchMode::Surface, &layers);
    // The portable band loops draw the same bytes as their AVX2 build.
    surface::PORTABLE_ONLY.store(true, std::sync::atomic::Ordering::Relaxed);
    let portable = draw(&s, SketchMode::Surface, &layers);
    surface::PORTABLE_ONLY.store(false, std::sync::atomic::Ordering::Relaxed);
    assert!(portable.full == sk.full && portable.coverage == sk.coverage);
    let mut projected = disc::project_atoms(&s, None);
    projected.sort_by(|a, b| a.depth.total_cmp(&b.depth));
    let near = projected
        .iter()
        .map(|a| a.depth - a.vdw)
        .fold(f32::INFINITY, f32::min);
    let scale = encoding::DepthScale::new(SketchMode::Surface, s.d_max, || near);
    let coverage_img = sk.coverage.as_ref().unwrap();
    let mut shown = 0;
    for y in 0..192u32 {
        for x in 0..192u32 {
            let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
            let (mut cover, mut most) = (0.0f32, None);
            let (mut depth, mut nearest) = (f32::INFINITY, None);
            for a in &projected {
                let dist_sq = (cx - a.u).powi(2) + (cy - a.v).powi(2);
                let c = disc::coverage(a.radius_px, dist_sq.sqrt());
                if c > cover {
                    (cover, most) = (c, Some(a));
                }
                if dist_sq <= a.radius_px * a.radius_px {
                    let z = a.depth
                        - a.vdw
                            * (1.0 - dist_sq / (a.radius_px * a.radius_px))
                                .max(0.0)
                                .sqrt();
                    if z < depth {
                        (depth, nearest) = (z, Some(a));
                    }
                }
            }
            let want = match (nearest, most) {
                (Some(a), _) => surface::shade(a, depth, (cx, cy), cover, scale, 0.0),
                (None, Some(a)) => surface::shade(a, a.depth, (cx, cy), cover, scale, 0.0),
                (None, None) => [0, 0, 0],
            };
            assert_eq!(px(&sk.full, x, y), want, "pixel ({x}, {y})");
            assert_eq!(
                coverage_img.get_pixel(x, y).0[0],
                canvas::to_byte(cover * 255.0)
            );
            shown += usize::from(nearest.is_some());
        }
    }
    assert!(
        shown > 192 * 192 / 4,
        "the atoms fill a good part of the image ({shown} px)"
    );
}

/// The coverage layer is each pixel's anti-aliased area coverage, exactly
/// as the disc is drawn: for one atom, clamp(r − d + ½) at every pixel,
/// and nonzero exactly where the sketch is.
#[test]
fn coverage_is_the_discs_area_coverage() {
    let s = scene(1024, vec![atom("C", 0.0, 0.0, 200.9458)]);
    let layers = Layers {
        coverage: true,
        ..Layers::default()
    };
    let sk = draw(&s, SketchMode::Precise, &layers);
    let cov = sk.coverage.as_ref().unwrap();
    // r = 12.000 px about (512, 512) (see one_atom_hand_computed).
    let r = 1.7 / 200.9458 * s.projection.focal_px;
    for y in 490..534 {
        for x in 490..534 {
            let d = ((x as f32 + 0.5 - 512.0).powi(2) + (y as f32 + 0.5 - 512.0).powi(2)).sqrt();
            let want = ((r - d + 0.5).clamp(0.0, 1.0) * 255.0).round() as u8;
            let got = cov.get_pixel(x, y).0[0];
            assert!(got.abs_diff(want) <= 1, "({x}, {y}): {got} vs {want}");
        }
    }
    assert_eq!(cov.get_pixel(512, 512).0[0], 255);
    // 11.51 px out: 0.99 covered.
    assert_eq!(cov.get_pixel(523, 512).0[0], 252);
    assert_eq!(cov.get_pixel(524, 512).0[0], 0);
    for (c, p) in cov.pixels().zip(sk.full.pixels()) {
        assert_eq!(c.0[0] == 0, p.0 == [0, 0, 0]);
    }
    // Nothing asked, nothing drawn.
    let plain = draw(&s, SketchMode::Precise, &Layers::default());
    assert!(plain.coverage.is_none() && plain.simple.is_none() && plain.masks.is_empty());
}

/// A selection group's mask is the coverage of its atoms in the simple
/// sketch, in front of the rest: alone it equals the coverage of a sketch
/// of just those atoms; where a nearer atom of another group hides it, it
/// is gone; and the masks add up to the whole coverage.
#[test]
fn group_masks_are_the_visible_coverage_of_their_atoms() {
    // Group 1: two carbons left and right; group 2: an oxygen in front of
    // the right one, overlapping it; the middle nitrogen in no group.
    let atoms = vec![
        atom("C", -6.0, 0.0, 60.0),
        atom("C", 6.0, 0.0, 60.0),
        atom("O", 7.0, 0.5, 50.0),
        atom("N", 0.0, 4.0, 60.0),
    ];
    let groups = [1u8, 1, 2, 0];
    let layers = Layers {
        coverage: true,
        groups: Some(Groups {
            of_atom: &groups,
            count: 2,
        }),
        ..Layers::default()
    };
    let sk = draw(&scene(256, atoms.clone()), SketchMode::Precise, &layers);
    assert!(sk.simple.is_some(), "masks come with the simple sketch");
    let [m1, m2] = [&sk.masks[0], &sk.masks[1]];
    let coverage_of = |picked: &[usize]| {
        let only = picked.iter().map(|&i| atoms[i]).collect();
        let l = Layers {
            coverage: true,
            ..Layers::default()
        };
        draw(&scene(256, only), SketchMode::Precise, &l)
            .coverage
            .unwrap()
    };
    let left = coverage_of(&[0]);
    let right = coverage_of(&[1]);
    let front = coverage_of(&[2]);
    let all = sk.coverage.as_ref().unwrap();
    let (mut hidden, mut shown) = (0, 0);
    for (x, y, p) in m1.enumerate_pixels() {
        let (m1, m2) = (p.0[0], m2.get_pixel(x, y).0[0]);
        let (l, r, f) = (
            left.get_pixel(x, y).0[0],
            right.get_pixel(x, y).0[0],
            front.get_pixel(x, y).0[0],
        );
        // The oxygen is nearest: its mask is its own coverage everywhere.
        assert!(m2.abs_diff(f) <= 1, "({x}, {y}): {m2} vs {f}");
        if x < 128 {
            // The left carbon overlaps nothing but the nitrogen's far side.
            assert!(m1 <= l.saturating_add(1), "({x}, {y})");
        }
        if f == 255 && r > 0 {
            assert_eq!(m1, 0, "({x}, {y}): hidden by the oxygen");
            hidden += 1;
        }
        if f == 0 && r == 255 {
            assert!(m1 >= 254, "({x}, {y}): {m1}");
            shown += 1;
        }
        // The nitrogen is in no group: masks never exceed the coverage.
        assert!(m1 as u16 + m2 as u16 <= all.get_pixel(x, y).0[0] as u16 + 2);
    }
    assert!(hidden > 20 && shown > 20, "hidden {hidden}, shown {shown}");
    // Where only group atoms are, the masks add up to the coverage.
    let no_n = draw(
        &scene(256, atoms[..3].to_vec()),
        SketchMode::Precise,
        &layers,
    );
    for ((a, b), c) in no_n.masks[0]
        .pixels()
        .zip(no_n.masks[1].pixels())
        .zip(no_n.coverage.as_ref().unwrap().pixels())
    {
        assert!((a.0[0] as i32 + b.0[0] as i32 - c.0[0] as i32).abs() <= 1);
    }
    // The left carbon alone in its region: mask = its own coverage.
    for (x, y, p) in m1.enumerate_pixels().filter(|(x, _, _)| *x < 110) {
        assert!(
            p.0[0].abs_diff(left.get_pixel(x, y).0[0]) <= 1,
            "({x}, {y})"
        );
    }
}
