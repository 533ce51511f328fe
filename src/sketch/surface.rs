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

use super::canvas::{BAND_ROWS, PixelBits, to_byte};
use super::disc::{
    DISC_FRACTIONS, EDGE_HALF_WIDTH, OUTLINE_WIDTH, ProjectedAtom, coverage, square_or_never,
};
use super::encoding::{DepthScale, MAX_LEVEL, quantize_level};

const NONE: u32 = u32::MAX;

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
        (rows, (x0, x1)): (std::ops::Range<usize>, (usize, usize)),
        span: impl Fn(usize) -> (usize, usize),
    ) {
        debug_assert!(rows.start >= self.first_row && rows.end <= self.first_row + self.rows);
        let (row0, row1) = (rows.start - self.first_row, rows.end - self.first_row);
        if self.settled.all_set(x0, x1, row0, row1) {
            return;
        }
        let r = atom.radius_px;
        // Below −1 when r ≤ 0: such an atom covers no pixel centre.
        let r_sq = square_or_never(r);
        let inv_r_sq = if r > 0.0 { 1.0 / (r * r) } else { 0.0 };
        // Inside this the pixel is wholly covered (no square root needed).
        let solid_sq = square_or_never(r - EDGE_HALF_WIDTH);
        // The atom's nearest point: where a surface already drawn is nearer,
        // no depth is needed.
        let front = atom.depth - atom.vdw;
        let settled_at = self.later_front[k as usize];
        for y in rows {
            let (lo, hi) = span(y);
            if lo >= hi {
                continue;
            }
            let dy = y as f32 + 0.5 - atom.v;
            let row = y - self.first_row;
            let at = row * self.width;
            let (depth, nearest) = (&mut self.depth[at..at + hi], &mut self.nearest[at..at + hi]);
            let (cover, most_cover) = (
                &mut self.cover[at..at + hi],
                &mut self.most_cover[at..at + hi],
            );
            for w in PixelBits::words(lo, hi) {
                for x in self.settled.unset(row, w, lo, hi) {
                    let dx = x as f32 + 0.5 - atom.u;
                    let dist_sq = dx * dx + dy * dy;
                    if cover[x] < 1.0 {
                        let c = if dist_sq <= solid_sq {
                            1.0
                        } else {
                            coverage(r, dist_sq.sqrt())
                        };
                        if c > cover[x] {
                            cover[x] = c;
                            most_cover[x] = k;
                        }
                    }
                    // Only atoms covering the pixel centre take part in the
                    // depth test, so an edge between atoms has no seam.
                    if dist_sq <= r_sq && front < depth[x] {
                        let z = atom.depth - atom.vdw * (1.0 - dist_sq * inv_r_sq).max(0.0).sqrt();
                        if z < depth[x] {
                            depth[x] = z;
                            nearest[x] = k;
                        }
                    }
                    if cover[x] >= 1.0 && depth[x] <= settled_at {
                        self.settled.set(row, x);
                    }
                }
            }
        }
    }

    /// Writes the band into its rows of the RGB image (background black)
    /// and, if asked, of the coverage.
    pub(super) fn write_into(
        &self,
        atoms: &[ProjectedAtom],
        scale: DepthScale,
        out: &mut [u8],
        mut coverage_out: Option<&mut [u8]>,
    ) {
        for row in 0..self.rows {
            let y = (self.first_row + row) as f32 + 0.5;
            for x in 0..self.width {
                let i = row * self.width + x;
                let (k, z) = match (self.nearest[i], self.most_cover[i]) {
                    (NONE, NONE) => continue,
                    (NONE, k) => (k, atoms[k as usize].depth), // the rim: the surface at ρ = r
                    (k, _) => (k, self.depth[i]),
                };
                let alpha = self.cover[i];
                let color = shade(&atoms[k as usize], z, (x as f32 + 0.5, y), alpha, scale);
                out[3 * i..3 * i + 3].copy_from_slice(&color);
                if let Some(o) = coverage_out.as_deref_mut() {
                    o[i] = to_byte(alpha * MAX_LEVEL);
                }
            }
        }
    }
}

/// The colour of the pixel centred at `(px, py)` where `atom` is shown,
/// its surface at depth `z`, the atoms covering `alpha` of the pixel.
#[inline(always)]
pub(super) fn shade(
    atom: &ProjectedAtom,
    z: f32,
    (px, py): (f32, f32),
    alpha: f32,
    scale: DepthScale,
) -> [u8; 3] {
    let (dx, dy) = (px - atom.u, py - atom.v);
    let outline = outline_share(atom.radius_px, dx * dx + dy * dy);
    let own = [
        atom.code.0 as f32,
        atom.code.1 as f32,
        scale.level(z).max(0.0),
    ];
    let grey = quantize_level(scale.level(atom.depth));
    own.map(|v| to_byte((v + (grey - v) * outline) * alpha))
}

/// How much of a pixel `dist_sq` px² from the centre of an atom of radius
/// `r` px shows the outline: its share of the atom's own coverage in the
/// ring [r − 1, r], less what the inner disc (2r/3) paints over it, as the
/// painted modes composite them. None well inside the rim.
#[inline(always)]
fn outline_share(r: f32, dist_sq: f32) -> f32 {
    let inner = r - (OUTLINE_WIDTH + EDGE_HALF_WIDTH);
    if inner > 0.0 && dist_sq <= inner * inner {
        return 0.0;
    }
    let dist = dist_sq.sqrt();
    let total = coverage(r, dist);
    if total <= 0.0 {
        return 0.0;
    }
    let fill = coverage(r - OUTLINE_WIDTH, dist);
    (total - fill) / total * (1.0 - coverage(DISC_FRACTIONS[1] * r, dist))
}
