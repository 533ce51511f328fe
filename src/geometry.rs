//! Camera geometry shared by every stage: the pinhole projection and the
//! depth used for shading, plus (re-exported from `structure::elements`,
//! where every element fact lives) element classes and van der Waals radii.
//! The sketch, the scene JSON (and through it the Blender teacher) and
//! zoom-to-fit all read these definitions, so geometry is defined exactly
//! once.

use glam::Vec3;
use serde::Serialize;

// Element classes and radii are element facts, defined with the other
// element facts in `structure/elements.rs`; re-exported here for the
// camera and drawing code.
pub use crate::structure::{ElementClass, vdw_radius};

/// Focal length in pixels of the original web app for a 1024 px image.
pub const FOCAL_PX_AT_1024: f32 = 1418.5;
/// The nearest any atom centre may be to the camera; closer molecules are
/// pushed back along +z (the original's "closest allowed distance").
pub const CLOSEST_Z: f32 = 15.0;

/// Pinhole camera at the origin looking down +z, image y growing downward
/// (no flip), principal point at the image centre.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Projection {
    pub size: u32,
    pub focal_px: f32,
}

impl Projection {
    pub fn new(size: u32) -> Self {
        Projection {
            size,
            focal_px: FOCAL_PX_AT_1024 * size as f32 / 1024.0,
        }
    }

    pub fn principal_point(&self) -> f32 {
        self.size as f32 / 2.0
    }

    /// Continuous pixel coordinates of a camera-space point (pixel (i, j)
    /// covers [i, i+1) × [j, j+1)).
    #[inline]
    pub fn project(&self, p: Vec3) -> (f32, f32) {
        let c = self.principal_point();
        (p.x / p.z * self.focal_px + c, p.y / p.z * self.focal_px + c)
    }

    /// Projected radius in pixels of a sphere of radius `r` Å at depth `z`.
    #[inline]
    pub fn radius_px(&self, r: f32, z: f32) -> f32 {
        r / z * self.focal_px
    }

    /// Whether a disc centred at (u, v) with radius `r_px` is drawn: the
    /// original skips atoms whose centre lies outside [-r, S + r].
    #[inline]
    pub fn on_canvas(&self, u: f32, v: f32, r_px: f32) -> bool {
        let s = self.size as f32;
        (-r_px..=s + r_px).contains(&u) && (-r_px..=s + r_px).contains(&v)
    }
}

/// Shading depth: Euclidean distance from the camera, not z.
#[inline]
pub fn depth(p: Vec3) -> f32 {
    p.length()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_matches_original_formula() {
        let p = Projection::new(512);
        assert_eq!(p.focal_px, 709.25);
        let (u, v) = p.project(Vec3::new(10.0, -5.0, 100.0));
        assert!((u - (0.1 * 709.25 + 256.0)).abs() < 1e-4);
        assert!((v - (-0.05 * 709.25 + 256.0)).abs() < 1e-4);
        assert!((p.radius_px(1.7, 100.0) - 1.7 / 100.0 * 709.25).abs() < 1e-5);
        assert!(p.on_canvas(-1.0, 10.0, 2.0));
        assert!(!p.on_canvas(-3.0, 10.0, 2.0));
    }
}
