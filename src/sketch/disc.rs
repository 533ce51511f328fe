//! One atom's drawing: its projection to the image, its three gradient
//! discs and outline as each mode places them, and their anti-aliased
//! colour and coverage at a distance from the centre.

use super::encoding::{DepthScale, SketchMode, element_code, quantize_level};
use crate::geometry;
use crate::scene::Scene;

/// Radii of the three gradient discs as fractions of the atom's, largest
/// first.
pub(super) const DISC_FRACTIONS: [f32; 3] = [1.0, 2.0 / 3.0, 1.0 / 3.0];
/// How much nearer than the atom centre each disc's depth is, in radii:
/// the sphere's surface above the disc edge, √(1 − f²) for f in
/// `DISC_FRACTIONS`. Six decimals as in the original; the correctly
/// rounded f32s differ in the last bit, which would change sketches that
/// models were trained on.
const SURFACE_LIFTS: [f32; 3] = [0.0, 0.745_356, 0.942_809];

/// Half the width of the coverage ramp: an edge covers a pixel linearly
/// over the one pixel centred on it.
pub(super) const EDGE_HALF_WIDTH: f32 = 0.5;
/// Width of the outline (px).
pub(super) const OUTLINE_WIDTH: f32 = 1.0;
/// Farthest any footprint reaches past the projected radius: the compat
/// outline's outer ramp plus under a pixel of centre truncation.
pub(super) const REACH_PAST_RADIUS: f32 = OUTLINE_WIDTH / 2.0 + EDGE_HALF_WIDTH + 1.0;

/// An atom projected to the image, compact so that sorting and binning a
/// million of them stay sequential in memory.
#[derive(Clone, Copy)]
pub(super) struct ProjectedAtom {
    /// Shading depth (Å).
    pub depth: f32,
    /// Image position of the centre (px).
    pub u: f32,
    pub v: f32,
    pub radius_px: f32,
    /// Van der Waals radius (Å).
    pub vdw: f32,
    pub code: (u8, u8),
    /// Selection group (0: none; g: mask g − 1).
    pub group: u8,
    /// Its position in `project_atoms`' list: which atom a pixel shows,
    /// across bands (`Surface3`'s creases).
    pub id: u32,
}

/// Projects the scene's atoms; `groups` gives each frame atom's selection
/// group.
pub(super) fn project_atoms(scene: &Scene, groups: Option<&[u8]>) -> Vec<ProjectedAtom> {
    let proj = &scene.projection;
    scene
        .atoms
        .iter()
        .enumerate()
        .map(|(id, a)| {
            let (u, v) = proj.project(a.pos);
            ProjectedAtom {
                depth: geometry::depth(a.pos),
                u,
                v,
                radius_px: proj.radius_px(a.radius, a.pos.z),
                vdw: a.radius,
                code: element_code(a.class),
                group: groups.map_or(0, |g| g[a.index as usize]),
                id: id as u32,
            }
        })
        .collect()
}

/// Area coverage of a pixel whose centre is `dist` from a disc of radius
/// `radius`.
#[inline(always)]
pub(super) fn coverage(radius: f32, dist: f32) -> f32 {
    (radius - dist + EDGE_HALF_WIDTH).clamp(0.0, 1.0)
}

/// `v²`, or −1 (below every squared distance, so the test it bounds never
/// passes) when `v ≤ 0`.
#[inline(always)]
pub(super) fn square_or_never(v: f32) -> f32 {
    if v > 0.0 { v * v } else { -1.0 }
}

/// One atom's drawing parameters, ready for the pixel loop.
pub(super) struct Disc {
    pub cx: f32,
    pub cy: f32,
    /// Radii of the three discs, largest first.
    pub radii: [f32; 3],
    /// Colours of the three discs (same R/G, blue per depth step).
    pub colors: [[f32; 3]; 3],
    pub outline_grey: f32,
    /// Outline inside the disc (precise: the atom's footprint is exactly
    /// its disc) or centred on its edge (compat: the canvas stroke, which
    /// reaches half a pixel past the atom).
    pub inner_outline: bool,
}

/// Squared distances from the centre between which the solid part's blue
/// is one disc's flat level (no disc edge within half a pixel), so the
/// square root can be skipped.
pub(super) struct FlatZones {
    /// Core disc at or below this.
    core_below: f32,
    /// Middle disc between these.
    middle_from: f32,
    middle_to: f32,
    /// Outer disc at or above this.
    outer_from: f32,
}

impl Disc {
    pub(super) fn new(atom: &ProjectedAtom, scale: DepthScale, mode: SketchMode) -> Disc {
        let (red, green) = (atom.code.0 as f32, atom.code.1 as f32);
        // Every mode but Compat draws the precise geometry.
        let compat = mode == SketchMode::Compat;
        let mut radii = [0.0; 3];
        let mut colors = [[0.0; 3]; 3];
        for (k, (fraction, lift)) in DISC_FRACTIONS.iter().zip(SURFACE_LIFTS).enumerate() {
            let (radius, depth) = if compat {
                (
                    (fraction * atom.radius_px).floor(),
                    atom.depth - atom.radius_px * lift,
                )
            } else {
                (fraction * atom.radius_px, atom.depth - atom.vdw * lift)
            };
            radii[k] = radius;
            colors[k] = [red, green, quantize_level(scale.level(depth))];
        }
        let (cx, cy) = if compat {
            (atom.u.trunc(), atom.v.trunc())
        } else {
            (atom.u, atom.v)
        };
        Disc {
            cx,
            cy,
            radii,
            colors,
            outline_grey: quantize_level(scale.level(atom.depth)),
            inner_outline: !compat,
        }
    }

    /// Extent of the footprint from the centre, and the radius inside
    /// which the atom is opaque with no outline.
    pub(super) fn outer_and_solid_radius(&self) -> (f32, f32) {
        let r = self.radii[0];
        if self.inner_outline {
            (r + EDGE_HALF_WIDTH, r - (OUTLINE_WIDTH + EDGE_HALF_WIDTH))
        } else {
            let half = OUTLINE_WIDTH / 2.0;
            (r + (half + EDGE_HALF_WIDTH), r - (half + EDGE_HALF_WIDTH))
        }
    }

    pub(super) fn flat_zones(&self) -> FlatZones {
        let [_, middle, core] = self.radii;
        FlatZones {
            core_below: square_or_never(core - EDGE_HALF_WIDTH),
            middle_from: (core + EDGE_HALF_WIDTH).powi(2),
            middle_to: square_or_never(middle - EDGE_HALF_WIDTH),
            outer_from: (middle + EDGE_HALF_WIDTH).powi(2),
        }
    }

    /// The atom's own premultiplied colour and coverage at distance `dist`
    /// from its centre: disc 3, outline, disc 2, disc 1 composited over
    /// nothing.
    #[inline(always)]
    pub(super) fn composite_layers(&self, dist: f32) -> ([f32; 3], f32) {
        let radii = &self.radii;
        let mut color = [0.0f32; 3];
        let mut alpha;
        if self.inner_outline {
            // Outline in [r − 1, r]: it shares the disc's coverage.
            let fill = coverage(radii[0] - OUTLINE_WIDTH, dist);
            let total = coverage(radii[0], dist);
            for k in 0..3 {
                color[k] = self.colors[0][k] * fill + self.outline_grey * (total - fill);
            }
            alpha = total;
        } else {
            let disc_alpha = coverage(radii[0], dist);
            let half = OUTLINE_WIDTH / 2.0;
            let outline = coverage(radii[0] + half, dist) - coverage(radii[0] - half, dist);
            alpha = disc_alpha + (1.0 - disc_alpha) * outline;
            for k in 0..3 {
                color[k] = self.colors[0][k] * disc_alpha;
                color[k] += (self.outline_grey - color[k]) * outline;
            }
        }
        // Near the rim the inner discs are absent, except on small atoms.
        if dist < radii[1] + EDGE_HALF_WIDTH {
            for (disc_color, disc_alpha) in [
                (&self.colors[1], coverage(radii[1], dist)),
                (&self.colors[2], coverage(radii[2], dist)),
            ] {
                for k in 0..3 {
                    color[k] += (disc_color[k] - color[k]) * disc_alpha;
                }
                alpha += (1.0 - alpha) * disc_alpha;
            }
        }
        (color, alpha)
    }

    /// Blue at squared distance `dist_sq` inside the solid part (alpha 1,
    /// no outline), where only the three gradient discs show.
    #[inline(always)]
    pub(super) fn solid_blue(&self, dist_sq: f32, zones: &FlatZones) -> f32 {
        let [outer, middle, core] = [self.colors[0][2], self.colors[1][2], self.colors[2][2]];
        if dist_sq <= zones.core_below {
            return core;
        }
        if dist_sq >= zones.outer_from {
            return outer;
        }
        if dist_sq >= zones.middle_from && dist_sq <= zones.middle_to {
            return middle;
        }
        let dist = dist_sq.sqrt();
        let blue = outer + (middle - outer) * coverage(self.radii[1], dist);
        blue + (core - blue) * coverage(self.radii[2], dist)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surface_lifts_are_the_sphere_above_each_disc() {
        for (f, lift) in DISC_FRACTIONS.iter().zip(SURFACE_LIFTS) {
            assert!((lift - (1.0 - f * f).sqrt()).abs() < 1e-6, "{f} {lift}");
        }
        assert_eq!(REACH_PAST_RADIUS, 2.0);
    }
}
