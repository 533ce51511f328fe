//! `Surface` (p2p-surface-1): the full sketch as the visible sphere
//! surfaces, depth-tested per pixel. Painting whole discs far to near puts
//! the line where two overlapping atoms meet on the front atom's rim;
//! bonded atoms overlap by about half a radius, so in close-ups that line
//! is many pixels from where the teacher's spheres intersect, and what the
//! front disc hides of the other sphere is lost to the generator. Here
//! each pixel shows the atom whose surface, z = d − vdw·√(1 − (ρ/r)²), is
//! nearest among those covering the pixel centre, with that depth as its
//! blue: the intersections fall where the spheres meet and the shading's
//! shape is in the input. Element code, depth scale (`Near`'s) and the
//! 1 px depth-grey outline inside each atom's rim are as in the painted
//! modes, and as there the inner two thirds of an atom (their inner discs)
//! keep its element colour, so atoms of a few pixels are not all outline.
//! The silhouette against the background is anti-aliased with the largest
//! coverage of any atom at the pixel (the painted modes add up overlapping
//! partial edges, so small atoms and crossing edges differ slightly);
//! edges between atoms are exact per pixel.

use rayon::prelude::*;

use super::canvas::{BAND_ROWS, PixelBits, WORD_BITS, to_byte};
use super::disc::{
    DISC_FRACTIONS, EDGE_HALF_WIDTH, OUTLINE_WIDTH, ProjectedAtom, coverage, square_or_never,
};
use super::encoding::{DepthScale, MAX_LEVEL, quantize_level};

const NONE: u32 = u32::MAX;

/// Tests set this to draw with the portable loops on an AVX2 machine too.
#[cfg(test)]
pub(super) static PORTABLE_ONLY: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// Whether to run the band loops' AVX2 build (the CPU has it; cached by std).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn use_avx2() -> bool {
    #[cfg(test)]
    if PORTABLE_ONLY.load(std::sync::atomic::Ordering::Relaxed) {
        return false;
    }
    std::arch::is_x86_feature_detected!("avx2")
}

/// One band of rows: per pixel the nearest surface among the atoms that
/// cover its centre, and the atom covering most of it (for the
/// anti-aliased rim, where no centre is covered).
pub(super) struct SurfaceBand {
    width: usize,
    first_row: usize,
    rows: usize,
    depth: Vec<f32>,
    nearest: Vec<u32>,
    cover: Vec<f32>,
    most_cover: Vec<u32>,
    /// Pixels no later atom can change.
    settled: PixelBits,
    /// Per atom of the band (nearest first), the nearest point of every
    /// atom after it: a covered pixel whose surface is at least as near is
    /// final.
    later_front: Vec<f32>,
}

impl SurfaceBand {
    pub(super) fn new(width: usize) -> SurfaceBand {
        let n = width * BAND_ROWS;
        SurfaceBand {
            width,
            first_row: 0,
            rows: 0,
            depth: vec![f32::INFINITY; n],
            nearest: vec![NONE; n],
            cover: vec![0.0; n],
            most_cover: vec![NONE; n],
            settled: PixelBits::new(width),
            later_front: Vec::new(),
        }
    }

    /// Clears the band for image rows [first_row, first_row + rows), to
    /// draw `atoms` (sorted nearest first) in order.
    pub(super) fn reset(&mut self, first_row: usize, rows: usize, atoms: &[ProjectedAtom]) {
        self.first_row = first_row;
        self.rows = rows;
        self.depth.fill(f32::INFINITY);
        self.nearest.fill(NONE);
        self.cover.fill(0.0);
        self.most_cover.fill(NONE);
        self.settled.clear();
        self.later_front.clear();
        self.later_front.resize(atoms.len(), f32::INFINITY);
        for k in (1..atoms.len()).rev() {
            let front = atoms[k].depth - atoms[k].vdw;
            // f32::min ignores a NaN depth, which then never settles anything.
            self.later_front[k - 1] = self.later_front[k].min(front);
        }
    }

    /// Adds atom `k` of the band's list: `rows` and `(x0, x1)` are the
    /// image rows (within the band) and columns of its footprint's box,
    /// `span(y)` the columns it reaches in row y.
    pub(super) fn add(
        &mut self,
        k: u32,
        atom: &ProjectedAtom,
        footprint: (std::ops::Range<usize>, (usize, usize)),
        span: impl Fn(usize) -> (usize, usize),
    ) {
        #[cfg(target_arch = "x86_64")]
        if use_avx2() {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.add_avx2(k, atom, footprint, span) };
        }
        self.add_with(k, atom, footprint, span)
    }

    /// `add` compiled for AVX2: the run loop is vectorised 8 wide (on
    /// SSE2 the compiler judges it not worth vectorising). No FMA, so the
    /// results are the portable code's, bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn add_avx2(
        &mut self,
        k: u32,
        atom: &ProjectedAtom,
        footprint: (std::ops::Range<usize>, (usize, usize)),
        span: impl Fn(usize) -> (usize, usize),
    ) {
        self.add_with(k, atom, footprint, span)
    }

    #[inline(always)]
    fn add_with(
        &mut self,
        k: u32,
        atom: &ProjectedAtom,
        (rows, (x0, x1)): (std::ops::Range<usize>, (usize, usize)),
        span: impl Fn(usize) -> (usize, usize),
    ) {
        debug_assert!(rows.start >= self.first_row && rows.end <= self.first_row + self.rows);
        let (row0, row1) = (rows.start - self.first_row, rows.end - self.first_row);
        if self.settled.all_set(x0, x1, row0, row1) {
            return;
        }
        let r = atom.radius_px;
        let mut run = Run {
            k,
            u: atom.u,
            dy_sq: 0.0,
            r,
            // Below −1 when r ≤ 0: such an atom covers no pixel centre.
            r_sq: square_or_never(r),
            inv_r_sq: if r > 0.0 { 1.0 / (r * r) } else { 0.0 },
            solid_sq: square_or_never(r - EDGE_HALF_WIDTH),
            depth: atom.depth,
            vdw: atom.vdw,
            front: atom.depth - atom.vdw,
            settled_at: self.later_front[k as usize],
        };
        for y in rows {
            let (lo, hi) = span(y);
            if lo >= hi {
                continue;
            }
            let dy = y as f32 + 0.5 - atom.v;
            run.dy_sq = dy * dy;
            let row = y - self.first_row;
            let at = row * self.width;
            // Each word's open pixels as one run, settled ones included:
            // what they hold is final, so the run leaves them as they are,
            // and a run without per-pixel branches is vectorised.
            for w in PixelBits::words(lo, hi) {
                let Some((a, b)) = self.settled.unset_extent(row, w, lo, hi) else {
                    continue;
                };
                let bits = run.apply(
                    a,
                    &mut self.depth[at + a..at + b],
                    &mut self.nearest[at + a..at + b],
                    &mut self.cover[at + a..at + b],
                    &mut self.most_cover[at + a..at + b],
                );
                self.settled.set_word(row, w, bits);
            }
        }
    }

    /// Writes which atom each pixel of the band shows (`ProjectedAtom::id`;
    /// `NONE` where no atom covers the pixel centre) into its rows of `out`.
    pub(super) fn write_ids_into(&self, atoms: &[ProjectedAtom], out: &mut [u32]) {
        let n = self.rows * self.width;
        for (o, &k) in out[..n].iter_mut().zip(&self.nearest[..n]) {
            *o = if k == NONE {
                NONE
            } else {
                atoms[k as usize].id
            };
        }
    }

    /// Writes the band into its rows of the RGB image (background black)
    /// and, if asked, of the coverage.
    pub(super) fn write_into(
        &self,
        atoms: &[ProjectedAtom],
        scale: DepthScale,
        out: &mut [u8],
        coverage_out: Option<&mut [u8]>,
    ) {
        #[cfg(target_arch = "x86_64")]
        if use_avx2() {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.write_into_avx2(atoms, scale, out, coverage_out) };
        }
        self.write_with(atoms, scale, out, coverage_out)
    }

    /// `write_into` compiled for AVX2 (no FMA: the same bytes).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn write_into_avx2(
        &self,
        atoms: &[ProjectedAtom],
        scale: DepthScale,
        out: &mut [u8],
        coverage_out: Option<&mut [u8]>,
    ) {
        self.write_with(atoms, scale, out, coverage_out)
    }

    /// Shades each row as runs of pixels that one atom shows the same way
    /// (at their own surface depth, or on its rim at its centre's), so the
    /// atom is loop-invariant and the run loop vectorises.
    #[inline(always)]
    fn write_with(
        &self,
        atoms: &[ProjectedAtom],
        scale: DepthScale,
        out: &mut [u8],
        mut coverage_out: Option<&mut [u8]>,
    ) {
        let width = self.width;
        for row in 0..self.rows {
            let y = (self.first_row + row) as f32 + 0.5;
            let at = row * width;
            let (nearest, most_cover) = (
                &self.nearest[at..at + width],
                &self.most_cover[at..at + width],
            );
            let mut x = 0;
            while x < width {
                let (n, m) = (nearest[x], most_cover[x]);
                if n == NONE && m == NONE {
                    x += 1;
                    continue;
                }
                let end = x
                    + 1
                    + (x + 1..width)
                        .take_while(|&j| nearest[j] == n && (n != NONE || most_cover[j] == m))
                        .count();
                let (a, b) = (at + x, at + end);
                let run = ShadeRun {
                    atom: &atoms[if n != NONE { n } else { m } as usize],
                    rim: n == NONE,
                    y,
                    x0: x,
                    scale,
                };
                run.write(&self.depth[a..b], &self.cover[a..b], &mut out[3 * a..3 * b]);
                if let Some(o) = coverage_out.as_deref_mut() {
                    for (o, &alpha) in o[a..b].iter_mut().zip(&self.cover[a..b]) {
                        *o = to_byte(alpha * MAX_LEVEL);
                    }
                }
                x = end;
            }
        }
    }
}

/// Atoms whose projected radius is under this (px) get no crease lines: at
/// a few pixels wide an atom would be all line (as for the rim outline,
/// whose inner discs keep small atoms' colour).
const CREASE_MIN_RADIUS_PX: f32 = 4.0;

/// `Surface3`: a 1 px line in the outline's depth grey where two spheres
/// intersect. A pixel gets it when a 4-neighbour shows another atom, each
/// atom's disc covers the other's pixel centre (their surfaces cross between
/// the two pixels: one atom's rim over another, where the nearer disc does
/// not reach the neighbour, is the rim outline's), and its own atom is the
/// farther of the two (centre depth, then list order), so the line is one
/// pixel wide, on the rear sphere. `ids` is the whole image's
/// `SurfaceBand::write_ids_into`, so lines cross band edges unbroken.
pub(super) fn draw_creases(
    atoms: &[ProjectedAtom],
    ids: &[u32],
    size: usize,
    scale: DepthScale,
    full: &mut [u8],
) {
    let covers = |a: &ProjectedAtom, x: usize, y: usize| {
        let (dx, dy) = (x as f32 + 0.5 - a.u, y as f32 + 0.5 - a.v);
        dx * dx + dy * dy <= square_or_never(a.radius_px)
    };
    let behind = |a: &ProjectedAtom, b: &ProjectedAtom| {
        a.depth > b.depth || (a.depth == b.depth && a.id > b.id)
    };
    full.par_chunks_mut(3 * size)
        .enumerate()
        .for_each(|(y, row)| {
            for x in 0..size {
                let i = y * size + x;
                let Some(a) = atoms.get(ids[i] as usize) else {
                    continue;
                };
                if a.radius_px < CREASE_MIN_RADIUS_PX {
                    continue;
                }
                let neighbours = [
                    (x > 0).then(|| (x - 1, y)),
                    (x + 1 < size).then(|| (x + 1, y)),
                    (y > 0).then(|| (x, y - 1)),
                    (y + 1 < size).then(|| (x, y + 1)),
                ];
                let crease = neighbours.into_iter().flatten().any(|(qx, qy)| {
                    let q = ids[qy * size + qx];
                    q != a.id
                        && atoms.get(q as usize).is_some_and(|b| {
                            b.radius_px >= CREASE_MIN_RADIUS_PX
                                && covers(b, x, y)
                                && covers(a, qx, qy)
                                && behind(a, b)
                        })
                });
                if crease {
                    // A covered pixel centre: wholly covered, so alpha is 1.
                    let grey = to_byte(quantize_level(scale.level(a.depth)));
                    row[3 * x..3 * x + 3].fill(grey);
                }
            }
        });
}

/// Pixels of one image row that one atom shows, from column `x0` on: at
/// their surface depths, or (`rim`: no atom covers their centres) at the
/// atom's centre depth, the surface at ρ = r.
struct ShadeRun<'a> {
    atom: &'a ProjectedAtom,
    rim: bool,
    y: f32,
    x0: usize,
    scale: DepthScale,
}

impl ShadeRun<'_> {
    /// `shade` for each pixel of the run, into its RGB bytes.
    #[inline(always)]
    fn write(&self, depth: &[f32], cover: &[f32], out: &mut [u8]) {
        // Two loops, so the undithered modes' loop has no dither work in it.
        if self.scale.dithers() {
            self.write_with::<true>(depth, cover, out)
        } else {
            self.write_with::<false>(depth, cover, out)
        }
    }

    #[inline(always)]
    fn write_with<const DITHER: bool>(&self, depth: &[f32], cover: &[f32], out: &mut [u8]) {
        let atom = self.atom;
        let n = depth.len();
        let (cover, out) = (&cover[..n], &mut out[..3 * n]);
        // As in `Run::apply`: i32 columns convert in vector registers.
        let x0 = self.x0 as i32;
        let row = self.y as i32; // the row's centre is at +0.5
        for j in 0..n {
            let col = x0 + j as i32;
            let px = col as f32 + 0.5;
            let z = if self.rim { atom.depth } else { depth[j] };
            let offset = if DITHER {
                DepthScale::dither_offset(col, row)
            } else {
                0.0
            };
            let color = shade(atom, z, (px, self.y), cover[j], self.scale, offset);
            out[3 * j..3 * j + 3].copy_from_slice(&color);
        }
    }
}

/// One atom's row segment in the depth test: its parameters, with the
/// row's squared distance from the centre.
struct Run {
    k: u32,
    u: f32,
    dy_sq: f32,
    r: f32,
    r_sq: f32,
    inv_r_sq: f32,
    /// Inside this the pixel is wholly covered (no square root needed).
    solid_sq: f32,
    depth: f32,
    vdw: f32,
    /// The atom's nearest point: a pixel whose surface is nearer keeps it.
    front: f32,
    /// The nearest point of every later atom: a covered pixel at least as
    /// near is final.
    settled_at: f32,
}

impl Run {
    /// Updates the pixels from image column `x0` on (the slices, one per
    /// pixel, within one bitmask word) and returns which are final, as
    /// that word's bits.
    #[inline(always)]
    fn apply(
        &self,
        x0: usize,
        depth: &mut [f32],
        nearest: &mut [u32],
        cover: &mut [f32],
        most_cover: &mut [u32],
    ) -> u64 {
        let shift = x0 % WORD_BITS;
        let n = depth.len();
        let (nearest, cover, most_cover) =
            (&mut nearest[..n], &mut cover[..n], &mut most_cover[..n]);
        // Columns fit i32 (sketches are at most 4096 wide:
        // `pipeline::SKETCH_SIZES`), and i32 converts to f32 in vector
        // registers; usize does not.
        let x0 = x0 as i32;
        for i in 0..n {
            let dx = (x0 + i as i32) as f32 + 0.5 - self.u;
            let dist_sq = dx * dx + self.dy_sq;
            // The largest coverage of any atom anti-aliases the rim (c ≤ 1,
            // so a wholly covered pixel never changes). Both square roots
            // are taken for every pixel: selects vectorise, branches not.
            let dist = dist_sq.sqrt();
            let c = if dist_sq <= self.solid_sq {
                1.0
            } else {
                coverage(self.r, dist)
            };
            let take = c > cover[i];
            cover[i] = if take { c } else { cover[i] };
            most_cover[i] = if take { self.k } else { most_cover[i] };
            // Only atoms covering the pixel centre take part in the depth
            // test, so an edge between atoms has no seam.
            let z = self.depth - self.vdw * (1.0 - dist_sq * self.inv_r_sq).max(0.0).sqrt();
            let nearer = (dist_sq <= self.r_sq) & (self.front < depth[i]) & (z < depth[i]);
            depth[i] = if nearer { z } else { depth[i] };
            nearest[i] = if nearer { self.k } else { nearest[i] };
        }
        let mut bits = 0u64;
        for i in 0..n {
            let done = (cover[i] >= 1.0) & (depth[i] <= self.settled_at);
            bits |= u64::from(done) << (shift + i);
        }
        bits
    }
}

/// The colour of the pixel centred at `(px, py)` where `atom` is shown,
/// its surface at depth `z`, the atoms covering `alpha` of the pixel;
/// `offset` is added to its blue level before rounding (`Surface4`'s dither).
#[inline(always)]
pub(super) fn shade(
    atom: &ProjectedAtom,
    z: f32,
    (px, py): (f32, f32),
    alpha: f32,
    scale: DepthScale,
    offset: f32,
) -> [u8; 3] {
    let (dx, dy) = (px - atom.u, py - atom.v);
    let outline = outline_share(atom.radius_px, dx * dx + dy * dy);
    let own = [
        atom.code.0 as f32,
        atom.code.1 as f32,
        (scale.level(z) + offset).max(0.0),
    ];
    let grey = quantize_level(scale.level(atom.depth));
    own.map(|v| to_byte((v + (grey - v) * outline) * alpha))
}

/// How much of a pixel `dist_sq` px² from the centre of an atom of radius
/// `r` px shows the outline: its share of the atom's own coverage in the
/// ring [r − 1, r], less what the inner disc (2r/3) paints over it, as the
/// painted modes composite them. None well inside the rim. Computed whole
/// and then selected, so the run loop has no branch.
#[inline(always)]
fn outline_share(r: f32, dist_sq: f32) -> f32 {
    let inner = r - (OUTLINE_WIDTH + EDGE_HALF_WIDTH);
    let dist = dist_sq.sqrt();
    let total = coverage(r, dist);
    let fill = coverage(r - OUTLINE_WIDTH, dist);
    let share = (total - fill) / total * (1.0 - coverage(DISC_FRACTIONS[1] * r, dist));
    let well_inside = (inner > 0.0) & (dist_sq <= inner * inner);
    if well_inside | (total <= 0.0) {
        0.0
    } else {
        share
    }
}
