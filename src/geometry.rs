//! Camera geometry shared by every stage: element classes, van der Waals
//! radii, the pinhole projection and the depth used for shading. The sketch,
//! the scene JSON (and through it the Blender teacher) and zoom-to-fit all
//! read these definitions, so geometry is defined exactly once.

use glam::Vec3;
use serde::Serialize;

/// Focal length in pixels of the original web app for a 1024 px image.
pub const FOCAL_PX_AT_1024: f32 = 1418.5;
/// The nearest any atom centre may be to the camera; closer molecules are
/// pushed back along +z (the original's "closest allowed distance").
pub const CLOSEST_Z: f32 = 15.0;

/// Element classes of the sketch. Several rare elements share one class
/// (and one mean radius), as in the original encoding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum ElementClass {
    C,
    N,
    O,
    H,
    P,
    S,
    Se,
    /// I, Br, K, Na
    HeavyHalideAlkali,
    /// Cl, F
    LightHalide,
    /// Fe, Mg, Zn, Ni, Mn, Au, Cu, Co, Ag
    Metal,
    /// Any other element: drawn with carbon's code, but with its own radius
    /// where the table has one (see `vdw_radius`).
    Other,
}

impl ElementClass {
    /// Classify an upper-case element symbol ("C", "FE", ...).
    pub fn of(symbol: &str) -> ElementClass {
        match symbol {
            "C" => Self::C,
            "N" => Self::N,
            "O" => Self::O,
            "H" | "D" => Self::H,
            "P" => Self::P,
            "S" => Self::S,
            "SE" => Self::Se,
            "I" | "BR" | "K" | "NA" => Self::HeavyHalideAlkali,
            "CL" | "F" => Self::LightHalide,
            "FE" | "MG" | "ZN" | "NI" | "MN" | "AU" | "CU" | "CO" | "AG" => Self::Metal,
            _ => Self::Other,
        }
    }
}

/// Van der Waals radius in Å used for drawing an atom of `symbol`
/// (upper case). Merged classes use their group mean so that every atom of
/// a class looks alike to the network; unlisted elements use carbon's 1.7.
pub fn vdw_radius(symbol: &str) -> f32 {
    match ElementClass::of(symbol) {
        ElementClass::C => 1.7,
        ElementClass::N => 1.55,
        ElementClass::O => 1.52,
        ElementClass::H => 1.2,
        ElementClass::P => 1.8,
        ElementClass::S => 1.8,
        ElementClass::Se => 1.9,
        ElementClass::HeavyHalideAlkali => 2.2125,
        ElementClass::LightHalide => 1.61,
        ElementClass::Metal => 1.7256,
        ElementClass::Other => match symbol {
            "B" | "AL" | "CA" | "MO" | "RH" | "BI" => 2.0,
            "LI" => 1.82,
            "AS" => 1.85,
            "PB" => 2.02,
            _ => 1.7,
        },
    }
}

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
    fn merged_groups_use_group_means() {
        let mean = |s: &[f32]| s.iter().sum::<f32>() / s.len() as f32;
        assert!((vdw_radius("BR") - mean(&[1.98, 1.85, 2.75, 2.27])).abs() < 1e-4);
        assert!((vdw_radius("F") - mean(&[1.75, 1.47])).abs() < 1e-4);
        let metals = [2.0, 1.73, 1.39, 1.63, 2.0, 1.66, 1.4, 2.0, 1.72];
        assert!((vdw_radius("ZN") - mean(&metals)).abs() < 1e-3);
        assert_eq!(vdw_radius("CA"), 2.0);
        assert_eq!(vdw_radius("XX"), 1.7);
        assert_eq!(ElementClass::of("CA"), ElementClass::Other);
    }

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
