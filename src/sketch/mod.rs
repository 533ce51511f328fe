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
//! - `tests.rs`: pixels of small scenes against hand-computed values.

use image::RgbImage;

use crate::scene::Scene;

mod canvas;
mod disc;
mod encoding;
mod raster;
#[cfg(test)]
mod tests;

pub use encoding::{SketchMode, element_code};

pub struct Sketch {
    pub full: RgbImage,
    /// Largest disc only, no outline: the colorization mask and depth.
    pub simple: Option<RgbImage>,
}

/// Draws the scene's sketch (and its simple variant when `simple`).
pub fn draw(scene: &Scene, mode: SketchMode, simple: bool) -> Sketch {
    raster::draw(scene, mode, simple)
}
