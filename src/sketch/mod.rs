//! The sketch: the generator's input image. Each atom is three concentric
//! anti-aliased discs (a spherical gradient) with a depth-grey outline,
//! painted far to near. Red/green encode the element class, blue the depth
//! (B = 255·d/d_max in `Precise` and `Compat`: near is dark, as in the
//! original code). Pixels are composited in floating point and rounded once.
//!
//! Six modes, versioned so a model is never fed a sketch it was not
//! trained on:
//! - `Precise` (the dataset's sketches; round 2's models): sub-pixel centres and radii, the
//!   gradient's depth offsets in Å (vdw·√(1−f²)) and the outline drawn just
//!   inside the disc, so the drawing matches the 3D scene (its footprint is
//!   exactly the projected atoms) and does not change with image size.
//! - `Near` (a candidate encoding): `Precise`'s discs, with blue measured
//!   from the nearest atom surface instead of the camera, over
//!   max(d_max − d_near, 40 Å): the coordinate of the teacher's fog, and
//!   finer depth steps in close-ups.
//! - `Surface` (round 4's simple_surf and chalk models): the
//!   visible sphere surfaces, depth-tested per pixel (blue = the surface's
//!   depth on `Near`'s scale), so overlapping atoms meet where their
//!   spheres intersect instead of at the nearer disc's rim; the simple
//!   variant is `Near`'s, the coverage each pixel's largest atom coverage.
//! - `Surface2` (a candidate encoding): `Surface` with the full sketch's
//!   blue on the square root of `Near`'s scale, so large close-up spheres
//!   get fine depth steps instead of wide terraces; the simple variant
//!   (colorization's depth fade) stays `Near`'s.
//! - `Surface3` (a candidate encoding): `Surface2` with a 1 px line where
//!   two spheres intersect (`surface::draw_creases`), the crease the
//!   teacher shades between bonded atoms of one element, which the other
//!   modes show only as a kink in the blue.
//! - `Surface4` (the shipped simple_surf and chalk models, rounds 7a and 8):
//!   `Surface` with a 4×4 ordered dither
//!   on the full sketch's blue before rounding, so the linear scale's
//!   terraces on large close-up spheres become a fine pattern with the
//!   depth as its local mean (`Surface2`'s square root instead stretches a
//!   front sphere's levels); the simple variant stays `Near`'s.
//! - `Compat` (the original's quirks): centres truncated to integers, disc
//!   radii floored, depth offsets taken in pixels, the outline stroked on
//!   the disc edge. For original-style models.
//!
//! Files:
//! - `encoding.rs`: the modes and their version strings, the element
//!   colour code and the depth → blue level.
//! - `disc.rs`: an atom projected to the image and its three discs and
//!   outline: radii, colours, anti-aliased coverage.
//! - `canvas.rs`: one band of rows in floating point, composited front to
//!   back, with the opacity bitmask that skips hidden pixels.
//! - `raster.rs`: bins atoms into bands, paints the bands in parallel and
//!   paints one disc into a band.
//! - `surface.rs`: the surface modes' per-pixel depth test over one band,
//!   and `Surface3`'s crease lines over the whole image.
//! - `tests.rs`: pixels of small scenes against hand-computed values.

use image::{GrayImage, RgbImage};

use crate::scene::Scene;

mod canvas;
mod disc;
mod encoding;
mod raster;
mod surface;
#[cfg(test)]
mod tests;

pub use encoding::{SketchMode, element_code};

pub struct Sketch {
    pub full: RgbImage,
    /// Largest disc only, no outline: the colorization mask and depth.
    pub simple: Option<RgbImage>,
    /// How much of each pixel the atoms cover in the full sketch (255:
    /// all), anti-aliased exactly as drawn: a transparent background's
    /// alpha.
    pub coverage: Option<GrayImage>,
    /// Per selection group, how much of each pixel its atoms cover in the
    /// simple sketch in front of every other atom (so the group's masks
    /// add up to the simple sketch's coverage).
    pub masks: Vec<GrayImage>,
}

/// What to draw besides the sketch; each layer costs only when asked.
#[derive(Clone, Copy, Debug, Default)]
pub struct Layers<'a> {
    /// The simple variant.
    pub simple: bool,
    /// The coverage.
    pub coverage: bool,
    /// Selection groups, one mask each (drawn with the simple variant,
    /// which they imply).
    pub groups: Option<Groups<'a>>,
}

impl Layers<'_> {
    /// The simple variant only.
    pub fn simple() -> Self {
        Layers {
            simple: true,
            ..Layers::default()
        }
    }
}

/// Selection groups of a frame's atoms.
#[derive(Clone, Copy, Debug)]
pub struct Groups<'a> {
    /// Per frame atom (`SceneAtom::index`): 0 in no group, g in group g
    /// (`Sketch::masks[g − 1]`).
    pub of_atom: &'a [u8],
    /// Number of groups (at most 255).
    pub count: usize,
}

/// Draws the scene's sketch and the layers asked for.
pub fn draw(scene: &Scene, mode: SketchMode, layers: &Layers) -> Sketch {
    raster::draw(scene, mode, layers)
}
