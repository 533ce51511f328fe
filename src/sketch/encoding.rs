//! What a sketch's colours mean: red/green the element class, blue the
//! depth, and the versioned modes that fix how they are drawn.

use serde::{Deserialize, Serialize};

use crate::geometry::ElementClass;

/// How atoms are drawn; see the module doc of `sketch` for the modes.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum SketchMode {
    #[default]
    Precise,
    /// Precise geometry, blue measured from the nearest atom surface.
    Near,
    /// The visible sphere surfaces, depth-tested per pixel; `Near`'s blue.
    Surface,
    /// `Surface` with blue on a square-root depth scale (finer steps near
    /// the front, where close-up spheres are large).
    Surface2,
    /// `Surface2` with a line where two spheres intersect (the crease the
    /// teacher shades between bonded atoms).
    Surface3,
    /// `Surface` with a 4×4 ordered dither on the full sketch's blue before
    /// rounding: the linear scale's terraces become a fine pattern whose
    /// local mean is the depth, without `Surface2`'s stretched front levels.
    Surface4,
    Compat,
}

impl SketchMode {
    pub const ALL: [SketchMode; 7] = [
        SketchMode::Precise,
        SketchMode::Near,
        SketchMode::Surface,
        SketchMode::Surface2,
        SketchMode::Surface3,
        SketchMode::Surface4,
        SketchMode::Compat,
    ];

    /// The string a model's manifest entry records.
    pub fn version(self) -> &'static str {
        match self {
            SketchMode::Precise => "p2p-precise-1",
            SketchMode::Near => "p2p-near-1",
            SketchMode::Surface => "p2p-surface-1",
            SketchMode::Surface2 => "p2p-surface-2",
            SketchMode::Surface3 => "p2p-surface-3",
            SketchMode::Surface4 => "p2p-surface-4",
            SketchMode::Compat => "p2p-compat-1",
        }
    }

    /// Whether the full sketch is the per-pixel sphere depth test (`surface.rs`).
    pub fn is_surface(self) -> bool {
        matches!(
            self,
            SketchMode::Surface
                | SketchMode::Surface2
                | SketchMode::Surface3
                | SketchMode::Surface4
        )
    }

    /// Whether sphere intersections get a line (`surface::draw_creases`).
    pub fn creases(self) -> bool {
        self == SketchMode::Surface3
    }

    pub fn from_version(v: &str) -> Option<SketchMode> {
        SketchMode::ALL.into_iter().find(|m| m.version() == v)
    }

    /// Every version string, for messages.
    pub fn versions() -> String {
        SketchMode::ALL.map(SketchMode::version).join(", ")
    }

    /// [`SketchMode::from_version`], or a message naming the known versions.
    pub fn parse_version(v: &str) -> Result<SketchMode, String> {
        SketchMode::from_version(v).ok_or_else(|| {
            format!(
                "unknown sketch version {v:?} (known: {})",
                SketchMode::versions()
            )
        })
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

/// The top colour level (the farthest atom centre's blue).
pub(super) const MAX_LEVEL: f32 = 255.0;

/// `Near`'s (and `Surface`'s) shortest depth span (Å): a shallow scene (a ligand, a thin
/// slab) keeps a depth scale instead of spreading a few Å over every
/// level. It is the teacher's `fog_min_span` (training/teacher/styles.py),
/// so that `Near`'s blue is the coordinate of the teacher's fog.
pub const NEAR_MIN_SPAN: f32 = 40.0;

/// Depth (Å) to blue level: `(depth − origin) · per_angstrom`, or on
/// `Surface2`'s square-root scale 255·√((depth − origin)/span). At ~50 Å of
/// depth the linear scale gives a close-up's front sphere (1.7 Å deep) about
/// 9 levels, terraces 10–20 px wide that the generator draws as rings; the
/// square root gives it ~47, and an atom half-way back ~6 (a few px wide there).
/// `Surface4` keeps the linear scale and dithers the per-pixel level instead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct DepthScale {
    origin: f32,
    per_angstrom: f32,
    sqrt: bool,
    dither: bool,
}

impl DepthScale {
    /// The scale of a scene whose farthest atom centre is at `d_max` and
    /// nearest atom surface at `d_near` (needed by `Near` and the surface modes only, so given
    /// lazily: it costs a pass over the atoms).
    pub(super) fn new(mode: SketchMode, d_max: f32, d_near: impl FnOnce() -> f32) -> DepthScale {
        match mode {
            SketchMode::Precise | SketchMode::Compat => DepthScale {
                origin: 0.0,
                per_angstrom: MAX_LEVEL / d_max,
                sqrt: false,
                dither: false,
            },
            SketchMode::Near
            | SketchMode::Surface
            | SketchMode::Surface2
            | SketchMode::Surface3
            | SketchMode::Surface4 => {
                let origin = d_near().clamp(0.0, d_max);
                DepthScale {
                    origin,
                    per_angstrom: MAX_LEVEL / (d_max - origin).max(NEAR_MIN_SPAN),
                    sqrt: matches!(mode, SketchMode::Surface2 | SketchMode::Surface3),
                    dither: mode == SketchMode::Surface4,
                }
            }
        }
    }

    /// The same span on the linear scale: the simple sketch's blue, which
    /// colorization reads as the depth fade, stays linear in every mode.
    pub(super) fn linear(self) -> DepthScale {
        DepthScale {
            sqrt: false,
            dither: false,
            ..self
        }
    }

    /// Whether the per-pixel blue gets `dither_offset` (`Surface4`).
    #[inline(always)]
    pub(super) fn dithers(self) -> bool {
        self.dither
    }

    /// `Surface4`'s offset in (−0.5, 0.5) for column `x`, row `y`: the 4×4
    /// Bayer matrix (0 8 2 10 / 12 4 14 6 / 3 11 1 9 / 15 7 13 5), so that
    /// rounding a tile of one depth gives that depth's level on average.
    /// Its entry is the bits of x⊕y and y interleaved and reversed: integer
    /// operations, which vectorize where a table lookup would not.
    #[inline(always)]
    pub(super) fn dither_offset(x: i32, y: i32) -> f32 {
        let d = x ^ y;
        let t = ((d & 1) << 3) | ((y & 1) << 2) | (d & 2) | ((y >> 1) & 1);
        (t as f32 + 0.5) / 16.0 - 0.5
    }

    /// The offset for pixel `(x, y)` on this scale: `dither_offset`, or 0
    /// (the hot loop in `surface.rs` picks its loop by `dithers` instead).
    #[cfg(test)]
    pub(super) fn offset_at(self, x: i32, y: i32) -> f32 {
        if self.dither {
            DepthScale::dither_offset(x, y)
        } else {
            0.0
        }
    }

    #[inline]
    pub(super) fn level(self, depth: f32) -> f32 {
        let linear = (depth - self.origin) * self.per_angstrom;
        if self.sqrt {
            // 255·√(linear/255), as one square root.
            (linear.max(0.0) * MAX_LEVEL).sqrt()
        } else {
            linear
        }
    }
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
        for m in SketchMode::ALL {
            assert_eq!(SketchMode::from_version(m.version()), Some(m));
        }
    }

    /// `Surface4`'s dither: a 4×4 tile of one depth rounds to the two
    /// neighbouring levels, in the proportion that averages to the depth's
    /// level; the other modes' per-pixel level is `level` itself.
    #[test]
    fn surface4_dither_averages_to_the_level() {
        let bayer = [[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]];
        for (y, row) in bayer.iter().enumerate() {
            for (x, &t) in row.iter().enumerate() {
                let want = (t as f32 + 0.5) / 16.0 - 0.5;
                for (dx, dy) in [(0, 0), (4, 0), (0, 8), (12, 4)] {
                    let (x, y) = (x as i32 + dx, y as i32 + dy);
                    assert_eq!(DepthScale::dither_offset(x, y), want, "({x}, {y})");
                }
            }
        }
        let dithered = DepthScale::new(SketchMode::Surface4, 100.0, || 20.0);
        let plain = DepthScale::new(SketchMode::Surface, 100.0, || 20.0);
        assert!(!dithered.linear().dither);
        for depth in [21.0f32, 33.3, 47.77, 60.5] {
            let level = plain.level(depth);
            assert_eq!(dithered.level(depth), level);
            let mut sum = 0.0;
            for (y, x) in (0..4).flat_map(|y| (0..4).map(move |x| (y, x))) {
                assert_eq!(plain.offset_at(x + 8, y + 4), 0.0);
                let byte = f32::from(round_byte(level + dithered.offset_at(x + 8, y + 4)));
                assert!(
                    byte == level.floor() || byte == level.floor() + 1.0,
                    "{depth}: {byte}"
                );
                sum += byte;
            }
            assert!(
                (sum / 16.0 - level).abs() <= 1.0 / 32.0,
                "{depth}: {}",
                sum / 16.0
            );
        }
    }

    #[test]
    fn near_measures_depth_from_the_nearest_surface() {
        let never = || -> f32 { unreachable!("only Near needs the nearest surface") };
        let precise = DepthScale::new(SketchMode::Precise, 100.0, never);
        assert_eq!(precise.level(50.0), 127.5);
        let near = DepthScale::new(SketchMode::Near, 100.0, || 20.0);
        assert_eq!((near.level(20.0), near.level(100.0)), (0.0, 255.0));
        // A shallow scene spreads its depth over NEAR_MIN_SPAN, not over every level.
        let shallow = DepthScale::new(SketchMode::Near, 100.0, || 90.0);
        assert_eq!(shallow.level(100.0), 255.0 * 10.0 / NEAR_MIN_SPAN);
        // No atoms (nearest surface +∞) or the camera inside an atom (negative) stay in range.
        assert_eq!(
            DepthScale::new(SketchMode::Near, 100.0, || f32::INFINITY).level(100.0),
            0.0
        );
        assert_eq!(DepthScale::new(SketchMode::Near, 100.0, || -5.0), precise);
    }

    #[test]
    fn surface2_takes_the_square_root_of_near_s_scale() {
        let sqrt = DepthScale::new(SketchMode::Surface2, 100.0, || 20.0);
        assert_eq!((sqrt.level(20.0), sqrt.level(100.0)), (0.0, 255.0));
        // A quarter of the span deep is half-way up; nearer than the origin stays 0.
        assert_eq!(sqrt.level(40.0), 127.5);
        assert_eq!(sqrt.level(10.0), 0.0);
        // The first 1.7 Å of a 50 Å scene: ~9 levels linear, ~47 on the square root.
        let near = DepthScale::new(SketchMode::Surface, 60.0, || 10.0);
        let sqrt = DepthScale::new(SketchMode::Surface2, 60.0, || 10.0);
        assert!(
            (near.level(11.7) - 8.67).abs() < 0.01,
            "{}",
            near.level(11.7)
        );
        assert!(
            (sqrt.level(11.7) - 47.0).abs() < 0.1,
            "{}",
            sqrt.level(11.7)
        );
        assert_eq!(sqrt.linear(), near);
    }
}
