//! `Surface` (p2p-surface-1): the full sketch as the visible sphere
//! surfaces, depth-tested per pixel. Painting whole discs far to near puts
//! the line where two overlapping atoms meet on the front atom's rim;
//! bonded atoms overlap by about half a radius, so in close-ups that line
//! is many pixels from where the teacher's spheres intersect, and what the
//! front disc hides of the other sphere is lost to the generator. Here
//! each pixel shows the atom whose surface, z = d − vdw·√(1 − (ρ/r)²), is
//! nearest, with that depth as its blue: the intersections fall where the
//! spheres meet and the shading's shape is in the input. Element code,
//! depth scale (`Near`'s) and the 1 px depth-grey outline inside each
//! atom's rim are as in the other modes; the silhouette against the
//! background is anti-aliased with the atoms' coverage, edges between
//! atoms are exact per pixel.

use super::canvas::{BAND_ROWS, PixelBits, to_byte};
use super::disc::{EDGE_HALF_WIDTH, ProjectedAtom, coverage};
use super::encoding::{DepthScale, MAX_LEVEL, quantize_level};

/// Width of the outline inside an atom's rim (px), as in `disc.rs`.
const OUTLINE_WIDTH: f32 = 1.0;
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
        }
    }

    pub(super) fn reset(&mut self, first_row: usize, rows: usize) {
        self.first_row = first_row;
        self.rows = rows;
        self.depth.fill(f32::INFINITY);
        self.nearest.fill(NONE);
        self.cover.fill(0.0);
        self.most_cover.fill(NONE);
        self.settled.clear();
    }

    /// Adds atom `k` of the band's list (nearest first): `rows` and
    /// `(x0, x1)` are the image rows (within the band) and columns of its
    /// footprint's box, `span(y)` the columns it reaches in row y, and
    /// `largest_vdw` the largest van der Waals radius among the band's atoms.
    pub(super) fn add(
        &mut self,
        k: u32,
        atom: &ProjectedAtom,
        (rows, (x0, x1)): (std::ops::Range<usize>, (usize, usize)),
        span: impl Fn(usize) -> (usize, usize),
        largest_vdw: f32,
    ) {
        let r = atom.radius_px;
        let (row0, row1) = (rows.start - self.first_row, rows.end - self.first_row);
        if self.settled.all_set(x0, x1, row0, row1) {
            return;
        }
        let r_sq = r * r;
        let inv_r_sq = if r > 0.0 { 1.0 / r_sq } else { f32::INFINITY };
        // Inside this the pixel is wholly covered (no square root needed).
        let solid_sq = if r > EDGE_HALF_WIDTH {
            (r - EDGE_HALF_WIDTH).powi(2)
        } else {
            -1.0
        };
        // The atom's nearest point: where a surface already drawn is nearer,
        // no depth is needed.
        let front = atom.depth - atom.vdw;
        // No later atom (at least as deep) reaches in front of this: a
        // covered pixel whose surface is nearer is final.
        let settled_below = atom.depth - largest_vdw;
        for y in rows {
            let (lo, hi) = span(y);
            if lo >= hi {
                continue;
            }
            let dy = y as f32 + 0.5 - atom.v;
            let row = y - self.first_row;
            for w in PixelBits::words(lo, hi) {
                for x in self.settled.unset(row, w, lo, hi) {
                    let dx = x as f32 + 0.5 - atom.u;
                    let dist_sq = dx * dx + dy * dy;
                    let i = row * self.width + x;
                    if self.cover[i] < 1.0 {
                        let c = if dist_sq <= solid_sq {
                            1.0
                        } else {
                            coverage(r, dist_sq.sqrt())
                        };
                        if c > self.cover[i] {
                            self.cover[i] = c;
                            self.most_cover[i] = k;
                        }
                    }
                    // Only atoms covering the pixel centre take part in the
                    // depth test, so an edge between atoms has no seam.
                    if dist_sq <= r_sq && front < self.depth[i] {
                        let z = atom.depth - atom.vdw * (1.0 - dist_sq * inv_r_sq).max(0.0).sqrt();
                        if z < self.depth[i] {
                            self.depth[i] = z;
                            self.nearest[i] = k;
                        }
                    }
                    if self.cover[i] >= 1.0 && self.depth[i] <= settled_below {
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
                let a = &atoms[k as usize];
                let dx = x as f32 + 0.5 - a.u;
                let dy = y - a.v;
                let dist_sq = dx * dx + dy * dy;
                // The outline's share of the atom's own coverage, as the
                // other modes composite it (none well inside the rim).
                let inner = a.radius_px - (OUTLINE_WIDTH + EDGE_HALF_WIDTH);
                let outline = if inner > 0.0 && dist_sq <= inner * inner {
                    0.0
                } else {
                    let dist = dist_sq.sqrt();
                    let total = coverage(a.radius_px, dist);
                    let fill = coverage(a.radius_px - OUTLINE_WIDTH, dist);
                    if total > 0.0 {
                        (total - fill) / total
                    } else {
                        0.0
                    }
                };
                let grey = quantize_level(scale.level(a.depth));
                let own = [a.code.0 as f32, a.code.1 as f32, scale.level(z).max(0.0)];
                let alpha = self.cover[i];
                for c in 0..3 {
                    out[3 * i + c] = to_byte((own[c] + (grey - own[c]) * outline) * alpha);
                }
                if let Some(o) = coverage_out.as_deref_mut() {
                    o[i] = to_byte(alpha * MAX_LEVEL);
                }
            }
        }
    }
}
