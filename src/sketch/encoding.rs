//! What a sketch's colours mean: red/green the element class, blue the
//! depth, and the versioned modes that fix how they are drawn.

use serde::{Deserialize, Serialize};

use crate::geometry::ElementClass;

/// How atoms are drawn; see the module doc of `sketch` for the two modes.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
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

/// The top colour level: blue is `MAX_LEVEL · d / d_max`.
pub(super) const MAX_LEVEL: f32 = 255.0;

/// Blue levels per Å of depth in a scene whose farthest atom is `d_max`.
pub(super) fn blue_per_angstrom(d_max: f32) -> f32 {
    MAX_LEVEL / d_max
}

/// A disc's colour level, rounded to a byte as the original did (a disc
/// has one flat colour; only compositing stays in floating point).
pub(super) fn quantize_level(v: f32) -> f32 {
    round_byte(v.max(0.0)) as f32
}

/// Rounds a non-negative value half up to a byte (saturating). Casts go
/// through i32 (one instruction; `f32::round` is a libm call on baseline
/// x86-64 and float→usize a long sequence, both were hot here).
#[inline(always)]
fn round_byte(v: f32) -> u8 {
    ((v + 0.5) as i32).clamp(0, 255) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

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
