//! The sketch: the generator's input image. Each atom is three concentric
//! anti-aliased discs (a spherical gradient) with a depth-grey outline,
//! painted far to near. Red/green encode the element class, blue the depth
//! (B = 255·d/d_max: near is dark, as in the original code). Pixels are
//! composited in floating point and rounded once.
//!
//! Two modes, versioned so a model is never fed a sketch it was not trained
//! on:
//! - `Precise` (this project's models): sub-pixel centres and radii, the
//!   gradient's depth offsets in Å (vdw·√(1−f²)) and the outline drawn just
//!   inside the disc, so the drawing matches the 3D scene (its footprint is
//!   exactly the projected atoms) and does not change with image size.
//! - `Compat` (the original's quirks): centres truncated to integers, disc
//!   radii floored, depth offsets taken in pixels, the outline stroked on
//!   the disc edge. For original-style models.

use image::RgbImage;
use rayon::prelude::*;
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

/// Gradient steps: disc k has radius f·r with f = 1, 2/3, 1/3, and its
/// surface is √(1 − f²) of a radius nearer than the atom centre.
const STEPS: [f32; 3] = [1.0, 2.0 / 3.0, 1.0 / 3.0];
const LIFTS: [f32; 3] = [0.0, 0.745_356, 0.942_809];

/// One atom's drawing parameters, ready for the pixel loop.
struct Disc {
    cx: f32,
    cy: f32,
    /// Radii of the three discs, largest first.
    r: [f32; 3],
    /// Colours of the three discs (same R/G, blue per depth step).
    c: [[f32; 3]; 3],
    grey: f32,
    /// Outline inside the disc (precise: the atom's footprint is exactly
    /// its disc) or centred on its edge (compat: the canvas stroke, which
    /// reaches half a pixel past the atom).
    inner_outline: bool,
}

fn quantize(v: f32) -> f32 {
    round_byte(v.max(0.0)) as f32
}

/// An atom projected to the image, compact so that sorting and binning a
/// million of them stay sequential in memory.
#[derive(Clone, Copy)]
struct Projected {
    /// Shading depth (Å).
    d: f32,
    u: f32,
    v: f32,
    r_px: f32,
    /// Van der Waals radius (Å).
    vdw: f32,
    code: (u8, u8),
}

fn project(scene: &Scene) -> Vec<Projected> {
    let proj = &scene.projection;
    scene
        .atoms
        .iter()
        .map(|a| {
            let (u, v) = proj.project(a.pos);
            Projected {
                d: geometry::depth(a.pos),
                u,
                v,
                r_px: proj.radius_px(a.radius, a.pos.z),
                vdw: a.radius,
                code: element_code(a.class),
            }
        })
        .collect()
}

fn disc(a: &Projected, d_max: f32, mode: SketchMode) -> Disc {
    let scale = 255.0 / d_max;
    let (rr, gg) = (a.code.0 as f32, a.code.1 as f32);
    let mut r = [0.0; 3];
    let mut c = [[0.0; 3]; 3];
    for (k, (f, lift)) in STEPS.iter().zip(LIFTS).enumerate() {
        let (rk, dk) = match mode {
            SketchMode::Precise => (f * a.r_px, a.d - a.vdw * lift),
            SketchMode::Compat => ((f * a.r_px).floor(), a.d - a.r_px * lift),
        };
        r[k] = rk;
        c[k] = [rr, gg, quantize(dk * scale)];
    }
    let (cx, cy) = match mode {
        SketchMode::Precise => (a.u, a.v),
        SketchMode::Compat => (a.u.trunc(), a.v.trunc()),
    };
    Disc {
        cx,
        cy,
        r,
        c,
        grey: quantize(a.d * scale),
        inner_outline: mode == SketchMode::Precise,
    }
}

/// Area coverage of a pixel whose centre is `dist` from a disc of radius
/// `radius` (a one-pixel linear ramp across the edge).
#[inline(always)]
fn cov(radius: f32, dist: f32) -> f32 {
    (radius - dist + 0.5).clamp(0.0, 1.0)
}

/// Rows per band. The image is drawn one band at a time so the band's
/// float canvas (16 bytes a pixel: 1 MiB at 1024 px wide) stays in cache.
const BAND: usize = 64;
/// Remaining transmittance under which a pixel counts as opaque: whatever
/// lies behind could change it by less than half a level of 255.
const OPAQUE_BELOW: f32 = 0.5 / 255.0;

/// One band of the image, painted front to back: per pixel the
/// accumulated colour `c` and the remaining transmittance `t`. Compositing
/// each atom *under* what is already there is the same "over" operation as
/// the original's far-to-near painting (over is associative), but opaque
/// pixels need no more work, which is what makes deep and million-atom
/// scenes cheap: most atoms are hidden. A bit per pixel marks opacity, so
/// hidden runs are skipped 64 pixels at a time.
struct Canvas {
    width: usize,
    /// First image row of the band, and its height.
    y0: usize,
    rows: usize,
    c: Vec<[f32; 3]>,
    t: Vec<f32>,
    /// Words of `opaque` per row.
    words: usize,
    /// Bit x of row y set once pixel (x, y) is opaque.
    opaque: Vec<u64>,
}

/// Bits of word `w` (pixels 64w .. 64w + 63) that fall in [lo, hi), for
/// lo / 64 ≤ w ≤ (hi − 1) / 64.
#[inline(always)]
fn word_bits(w: usize, lo: usize, hi: usize) -> u64 {
    let base = w * 64;
    let start = lo.saturating_sub(base);
    let end = (hi - base).min(64);
    let upto = if end == 64 {
        u64::MAX
    } else {
        (1u64 << end) - 1
    };
    upto & (u64::MAX << start)
}

impl Canvas {
    fn new(width: usize) -> Canvas {
        let words = width.div_ceil(64);
        Canvas {
            width,
            y0: 0,
            rows: 0,
            c: vec![[0.0; 3]; width * BAND],
            t: vec![1.0; width * BAND],
            words,
            opaque: vec![0; words * BAND],
        }
    }

    /// Clears the canvas for image rows [y0, y0 + rows).
    fn reset(&mut self, y0: usize, rows: usize) {
        self.y0 = y0;
        self.rows = rows;
        self.c.fill([0.0; 3]);
        self.t.fill(1.0);
        self.opaque.fill(0);
    }

    /// Adds a layer with premultiplied colour `p` and coverage `a` under
    /// pixel `x` of band row `y`.
    #[inline(always)]
    fn under(&mut self, x: usize, y: usize, p: [f32; 3], a: f32) {
        let i = y * self.width + x;
        let t = self.t[i];
        if a <= 0.0 {
            return;
        }
        let c = &mut self.c[i];
        for k in 0..3 {
            c[k] += t * p[k];
        }
        let rest = t * (1.0 - a);
        // Below half a grey level nothing behind can show: call it opaque
        // so the pixel can be skipped from now on.
        if rest < OPAQUE_BELOW {
            self.t[i] = 0.0;
            self.opaque[y * self.words + x / 64] |= 1u64 << (x % 64);
        } else {
            self.t[i] = rest;
        }
    }

    /// Whether every pixel of the half-open box (image coordinates, rows
    /// within the band) is already opaque.
    fn hidden(&self, x0: usize, x1: usize, y0: usize, y1: usize) -> bool {
        let (y0, y1) = (y0 - self.y0, y1 - self.y0);
        if x0 >= x1 {
            return true;
        }
        (y0..y1).all(|y| {
            let row = &self.opaque[y * self.words..];
            (x0 / 64..=(x1 - 1) / 64).all(|w| {
                let want = word_bits(w, x0, x1);
                row[w] & want == want
            })
        })
    }

    /// Writes the band into its rows of the image (background black),
    /// rounding once.
    fn write_into(&self, out: &mut [u8]) {
        // A flat loop over channels so the compiler vectorises it (a
        // saturating `as u8` does not vectorise; it was 20% of the time).
        for (o, v) in out.iter_mut().zip(self.c.as_flattened()) {
            // max/min (not clamp) also map NaN to 0: always in range.
            #[allow(clippy::manual_clamp)]
            let x = (v + 0.5).max(0.0).min(255.0);
            // SAFETY: x is finite and within [0, 255], representable in i32.
            *o = unsafe { x.to_int_unchecked::<i32>() } as u8;
        }
    }
}

/// Rounds a non-negative value half up to a byte (saturating). Casts go
/// through i32 (one instruction; `f32::round` is a libm call on baseline
/// x86-64 and float→usize a long sequence, both were hot here).
#[inline(always)]
fn round_byte(v: f32) -> u8 {
    ((v + 0.5) as i32).clamp(0, 255) as u8
}

/// Floor and ceiling clamped to [0, size] (coordinates are far below
/// i32::MAX; casts saturate anyway).
#[inline(always)]
fn floor_clamped(v: f32, size: usize) -> usize {
    let t = v as i32;
    let f = if (t as f32) > v { t - 1 } else { t };
    f.clamp(0, size as i32) as usize
}

#[inline(always)]
fn ceil_clamped(v: f32, size: usize) -> usize {
    let t = v as i32;
    let c = if (t as f32) < v { t + 1 } else { t };
    c.clamp(0, size as i32) as usize
}

/// Pixel range [lo, hi) whose centres x + 0.5 lie within `h` of `cx`,
/// clipped to the canvas (empty when lo ≥ hi).
#[inline(always)]
fn span(cx: f32, h: f32, size: usize) -> (usize, usize) {
    let lo = ceil_clamped(cx - h - 0.5, size);
    // floor(v) + 1: the first pixel past the range.
    let hi = floor_clamped(cx + h + 0.5, size);
    (lo, hi)
}

impl Disc {
    /// The atom's own colour and coverage at distance `dist` from its
    /// centre: disc 3, outline, disc 2, disc 1 composited over nothing.
    #[inline(always)]
    fn layers(&self, dist: f32) -> ([f32; 3], f32) {
        let r = &self.r;
        let mut p = [0.0f32; 3];
        let mut a;
        if self.inner_outline {
            // Outline in [r − 1, r]: it shares the disc's coverage.
            let (inside, all) = (cov(r[0] - 1.0, dist), cov(r[0], dist));
            for k in 0..3 {
                p[k] = self.c[0][k] * inside + self.grey * (all - inside);
            }
            a = all;
        } else {
            let a3 = cov(r[0], dist);
            let ring = cov(r[0] + 0.5, dist) - cov(r[0] - 0.5, dist);
            a = a3 + (1.0 - a3) * ring;
            for k in 0..3 {
                p[k] = self.c[0][k] * a3;
                p[k] += (self.grey - p[k]) * ring;
            }
        }
        // Near the rim the inner discs are absent, except on small atoms.
        if dist < r[1] + 0.5 {
            for (col, al) in [(&self.c[1], cov(r[1], dist)), (&self.c[2], cov(r[2], dist))] {
                for k in 0..3 {
                    p[k] += (col[k] - p[k]) * al;
                }
                a += (1.0 - a) * al;
            }
        }
        (p, a)
    }

    /// Blue inside the solid part (alpha 1, no outline): the three gradient
    /// discs only. Flat bands skip the square root.
    #[inline(always)]
    fn inner_blue(&self, dd: f32, bands: &[f32; 4]) -> f32 {
        let [b3, b2, b1] = [self.c[0][2], self.c[1][2], self.c[2][2]];
        if dd <= bands[0] {
            return b1;
        }
        if dd >= bands[3] {
            return b3;
        }
        if dd >= bands[1] && dd <= bands[2] {
            return b2;
        }
        let dist = dd.sqrt();
        let b = b3 + (b2 - b3) * cov(self.r[1], dist);
        b + (b1 - b) * cov(self.r[2], dist)
    }
}

/// Draws the scene's sketch (and its simple variant when `simple`).
pub fn draw(scene: &Scene, mode: SketchMode, simple: bool) -> Sketch {
    let size = scene.projection.size as usize;
    let atoms = project(scene);
    // Bin atoms by the bands their discs touch (counting sort, input order).
    let bands = size.div_ceil(BAND);
    let band_range = |a: &Projected| {
        let outer = a.r_px + 2.0;
        let y0 = floor_clamped(a.v - outer, size);
        let y1 = ceil_clamped(a.v + outer, size);
        (y0 / BAND, y1.div_ceil(BAND))
    };
    let mut start = vec![0u32; bands + 1];
    for a in &atoms {
        let (b0, b1) = band_range(a);
        for b in b0..b1 {
            start[b + 1] += 1;
        }
    }
    for b in 0..bands {
        start[b + 1] += start[b];
    }
    let mut fill = start.clone();
    let mut binned = vec![0u32; start[bands] as usize];
    for (i, a) in atoms.iter().enumerate() {
        let (b0, b1) = band_range(a);
        for b in b0..b1 {
            binned[fill[b] as usize] = i as u32;
            fill[b] += 1;
        }
    }

    let mut full_img = RgbImage::new(size as u32, size as u32);
    let mut simple_img = simple.then(|| RgbImage::new(size as u32, size as u32));
    // Bands are independent: draw them in parallel, each worker reusing
    // its canvases.
    let band_bytes = BAND * size * 3;
    let full_rows = full_img.as_mut().par_chunks_mut(band_bytes);
    let simple_rows: Vec<Option<&mut [u8]>> = match simple_img.as_mut() {
        Some(img) => img.as_mut().chunks_mut(band_bytes).map(Some).collect(),
        None => (0..bands).map(|_| None).collect(),
    };
    full_rows.zip(simple_rows).enumerate().for_each_init(
        || {
            (
                Canvas::new(size),
                simple.then(|| Canvas::new(size)),
                Vec::new(),
            )
        },
        |(full, simple_canvas, order), (b, (out, simple_out))| {
            let (by0, rows) = (b * BAND, (size - b * BAND).min(BAND));
            full.reset(by0, rows);
            if let Some(sc) = simple_canvas.as_mut() {
                sc.reset(by0, rows);
            }
            // Front to back (nearest first). The stable radix sort keeps
            // input order among equal depths; sorting per band keeps it in
            // cache and in parallel.
            // Whole records are sorted, not indices, so drawing reads them
            // sequentially (random reads of a million atoms miss cache).
            order.clear();
            order.extend(
                binned[start[b] as usize..start[b + 1] as usize]
                    .iter()
                    .map(|&i| atoms[i as usize]),
            );
            radsort::sort_by_key(order, |a: &Projected| a.d);
            for a in order.iter() {
                let d = disc(a, scene.d_max, mode);
                draw_disc(&d, full, simple_canvas.as_mut());
            }
            full.write_into(out);
            if let (Some(sc), Some(o)) = (simple_canvas.as_ref(), simple_out) {
                sc.write_into(o);
            }
        },
    );
    Sketch {
        full: full_img,
        simple: simple_img,
    }
}

/// Calls `f(canvas, x)` for the pixels of band row `y` in [lo, hi) that
/// are not yet opaque, 64 at a time from the opacity bits.
#[inline(always)]
fn for_open(
    canvas: &mut Canvas,
    y: usize,
    lo: usize,
    hi: usize,
    mut f: impl FnMut(&mut Canvas, usize),
) {
    if lo >= hi {
        return;
    }
    for w in lo / 64..=(hi - 1) / 64 {
        let mut open = !canvas.opaque[y * canvas.words + w] & word_bits(w, lo, hi);
        while open != 0 {
            let x = w * 64 + open.trailing_zeros() as usize;
            open &= open - 1;
            f(canvas, x);
        }
    }
}

/// Paints one atom's part within the current band.
fn draw_disc(d: &Disc, full: &mut Canvas, mut simple: Option<&mut Canvas>) {
    let width = full.width;
    // Extent of the footprint, and the radius inside which the atom is
    // opaque with no outline.
    let (outer, solid) = if d.inner_outline {
        (d.r[0] + 0.5, d.r[0] - 1.5)
    } else {
        (d.r[0] + 1.0, d.r[0] - 1.0)
    };
    let band_end = full.y0 + full.rows;
    let y0 = floor_clamped(d.cy - outer, band_end).max(full.y0);
    let y1 = ceil_clamped(d.cy + outer, band_end).max(full.y0);
    let x0 = floor_clamped(d.cx - outer, width);
    let x1 = ceil_clamped(d.cx + outer, width);
    let simple_hidden = simple.as_ref().is_none_or(|c| c.hidden(x0, x1, y0, y1));
    if simple_hidden && full.hidden(x0, x1, y0, y1) {
        return;
    }
    let outer2 = outer * outer;
    let solid2 = if solid > 0.0 { solid * solid } else { -1.0 };
    let sq = |v: f32| if v > 0.0 { v * v } else { -1.0 };
    let bands = [
        sq(d.r[2] - 0.5),
        (d.r[2] + 0.5).powi(2),
        sq(d.r[1] - 0.5),
        (d.r[1] + 0.5).powi(2),
    ];
    let [rr, gg, _] = d.c[0];
    for y in y0..y1 {
        let dy = y as f32 + 0.5 - d.cy;
        let dy2 = dy * dy;
        if dy2 >= outer2 {
            continue;
        }
        let (lo, hi) = span(d.cx, (outer2 - dy2).sqrt(), width);
        // Only open (not yet opaque) pixels are visited; each is shaded as
        // solid inside r_solid and with the full edge layers outside.
        let by = y - full.y0;
        for_open(full, by, lo, hi, |full: &mut Canvas, x: usize| {
            let dx = x as f32 + 0.5 - d.cx;
            let dd = dx * dx + dy2;
            if dd <= solid2 {
                full.under(x, by, [rr, gg, d.inner_blue(dd, &bands)], 1.0);
            } else {
                let (p, a) = d.layers(dd.sqrt());
                full.under(x, by, p, a);
            }
        });
        if let Some(sc) = simple.as_deref_mut() {
            for_open(sc, by, lo, hi, |sc: &mut Canvas, x: usize| {
                let dx = x as f32 + 0.5 - d.cx;
                let a = cov(d.r[0], (dx * dx + dy2).sqrt());
                sc.under(x, by, d.c[0].map(|v| v * a), a);
            });
        }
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

    #[test]
    fn element_codes_and_versions() {
        assert_eq!(element_code(ElementClass::of("SE")), (128, 0));
        assert_eq!(element_code(ElementClass::of("ZN")), (64, 64));
        assert_eq!(element_code(ElementClass::of("XX")), (255, 255));
        assert_eq!(
            SketchMode::from_version("p2p-precise-1"),
            Some(SketchMode::Precise)
        );
        assert_eq!(SketchMode::from_version("nope"), None);
    }
}
