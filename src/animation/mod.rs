//! Animations: a structure, an animation spec and the render options become
//! frames, each one ordinary render of the one pipeline (`pipeline::render`)
//! at a planned (model, viewport). Kinds and defaults follow the original
//! CLI (still, rock, turntable, zoom), with two corrections: loops do not
//! repeat their first frame at the end, and `fit` fits once over all frames
//! so the camera does not jump. Encoders for the frame sequence are in
//! [`encode`].

pub mod encode;

use glam::Mat3;
use serde::{Deserialize, Serialize};

use crate::alpha::Background;
use crate::error::Error;
use crate::models::Registry;
use crate::pipeline::{self, RenderRequest, Rendered};
use crate::scene::Scene;
use crate::structure::Structure;
use crate::viewport::Viewport;

pub const DEFAULT_FRAMES: usize = 24;
pub const MAX_FRAMES: usize = 3600;
/// Rock amplitude either side of the start view (degrees).
pub const DEFAULT_MAGNITUDE: f32 = 20.0;
/// Zoom from / to (camera distance, Å).
pub const DEFAULT_ZOOM: (f32, f32) = (300.0, 50.0);

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// The structure's own frames (models), from the start view.
    #[default]
    Still,
    /// Swing ±magnitude about the view's vertical axis and back.
    Rock,
    /// A full turn about an axis of the view.
    Turntable,
    /// Camera distance from `from` to `to`.
    Zoom,
}

/// An axis of the view (x right, y vertical, z towards the molecule).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    X,
    #[default]
    Y,
    Z,
}

impl Axis {
    fn rotation(self, degrees: f32) -> Mat3 {
        let a = degrees.to_radians();
        match self {
            Axis::X => Mat3::from_rotation_x(a),
            Axis::Y => Mat3::from_rotation_y(a),
            Axis::Z => Mat3::from_rotation_z(a),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnimationSpec {
    pub kind: Kind,
    /// Frames in the result (a still of a single-model structure has one).
    pub frames: usize,
    /// Rock: degrees either side.
    pub magnitude: f32,
    /// Turntable: the axis of the turn.
    pub axis: Axis,
    /// Zoom: start and end distance (Å).
    pub from: f32,
    pub to: f32,
}

impl Default for AnimationSpec {
    fn default() -> Self {
        AnimationSpec {
            kind: Kind::Still,
            frames: DEFAULT_FRAMES,
            magnitude: DEFAULT_MAGNITUDE,
            axis: Axis::Y,
            from: DEFAULT_ZOOM.0,
            to: DEFAULT_ZOOM.1,
        }
    }
}

/// One frame to render: which model of the structure, from where.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FramePlan {
    pub model: usize,
    pub viewport: Viewport,
}

fn invalid(option: &'static str, message: String) -> Error {
    Error::Options { option, message }
}

impl AnimationSpec {
    pub fn validate(&self) -> Result<(), Error> {
        if !(1..=MAX_FRAMES).contains(&self.frames) {
            return Err(invalid(
                "frames",
                format!("must be between 1 and {MAX_FRAMES}, got {}", self.frames),
            ));
        }
        if !(self.magnitude.is_finite() && (0.0..=180.0).contains(&self.magnitude)) {
            return Err(invalid(
                "magnitude",
                format!("must be between 0 and 180 degrees, got {}", self.magnitude),
            ));
        }
        for (name, d) in [("from", self.from), ("to", self.to)] {
            if !(d.is_finite() && crate::viewport::DIST_RANGE.contains(&d)) {
                return Err(invalid(
                    name,
                    format!(
                        "zoom distance must be between {} and {} Å, got {d}",
                        crate::viewport::DIST_RANGE.start(),
                        crate::viewport::DIST_RANGE.end()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The frames to render for a structure with `models` models, starting
    /// from `start`. Models are strided or repeated to the frame count
    /// (model round((M − 1)·k/(N − 1)), as the original's scaleFrames).
    pub fn plan(&self, structure: &Structure, start: &Viewport) -> Result<Vec<FramePlan>, Error> {
        self.validate()?;
        let models = structure.frames.len().max(1);
        let n = if self.kind == Kind::Still && models == 1 {
            1
        } else {
            self.frames
        };
        // The index of a frame in [0, 1]: loops stop one step short of
        // the start so that playing them on repeat has no doubled frame.
        let along = |k: usize| -> f32 {
            match (self.kind, n) {
                (_, 1) => 0.0,
                (Kind::Rock | Kind::Turntable, _) => k as f32 / n as f32,
                _ => k as f32 / (n - 1) as f32,
            }
        };
        let model_of = |k: usize| -> usize {
            if n == 1 {
                0
            } else {
                ((models - 1) as f32 * k as f32 / (n - 1) as f32).round() as usize
            }
        };
        let mut plan: Vec<FramePlan> = (0..n)
            .map(|k| {
                let t = along(k);
                let mut v = *start;
                match self.kind {
                    Kind::Still => {}
                    Kind::Rock => {
                        let angle = self.magnitude * (t * std::f32::consts::TAU).sin();
                        v.rotation = Axis::Y.rotation(angle) * start.rotation;
                    }
                    Kind::Turntable => v.rotation = self.axis.rotation(360.0 * t) * start.rotation,
                    Kind::Zoom => {
                        v.dist = self.from + (self.to - self.from) * t;
                        v.fit = false;
                    }
                }
                FramePlan {
                    model: model_of(k),
                    viewport: v,
                }
            })
            .collect();
        if start.fit && self.kind != Kind::Zoom {
            // Fit once: the distance that fits every frame (the library's
            // own fit, per frame), then the same camera distance for all.
            let mut dist = 0.0f32;
            for p in &plan {
                let frame = structure.frame(p.model)?;
                dist = dist.max(Scene::build(frame, &p.viewport, 16).viewport.dist);
            }
            for p in &mut plan {
                p.viewport.dist = dist;
                p.viewport.fit = false;
            }
        }
        Ok(plan)
    }
}

/// Animations are opaque: their encoders (GIF, MP4, …) take the render
/// over white.
pub fn refuse_transparent(background: Background) -> Result<(), Error> {
    match background {
        Background::White => Ok(()),
        Background::Transparent => Err(Error::Options {
            option: "background",
            message: "animations have a white background; transparent is for single renders".into(),
        }),
    }
}

/// Renders every planned frame through the one pipeline, calling
/// `progress(done, total)` after each. Frames overlap: the next frame is
/// sketched on another thread while this one runs through the generator.
pub fn render(
    structure: &Structure,
    models: &Registry,
    plan: &[FramePlan],
    template: &RenderRequest,
    mut progress: impl FnMut(usize, usize),
) -> Result<Vec<Rendered>, Error> {
    refuse_transparent(template.background)?;
    let request = |k: usize| RenderRequest {
        viewport: plan[k].viewport,
        frame: plan[k].model,
        ..template.clone()
    };
    let mut out = Vec::with_capacity(plan.len());
    std::thread::scope(|scope| {
        let mut next =
            (!plan.is_empty()).then(|| pipeline::prepare(structure, models, &request(0)));
        for k in 0..plan.len() {
            let current = next.take().expect("prepared before its turn")?;
            let ahead = (k + 1 < plan.len()).then(|| {
                scope.spawn(move || pipeline::prepare(structure, models, &request(k + 1)))
            });
            out.push(pipeline::finish(current, &request(k))?);
            next = ahead.map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)));
            progress(k + 1, plan.len());
        }
        Ok::<(), Error>(())
    })?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::structure::{Filters, LoadLimits};

    fn structure(models: usize) -> Structure {
        let mut text = String::new();
        for m in 0..models {
            text += &format!("MODEL     {:>4}\n", m + 1);
            for (i, x) in [0.0f32, 3.0, 6.0].iter().enumerate() {
                text += &format!(
                    "ATOM  {:>5}  CA  ALA A{:>4}    {:>8.3}{:>8.3}{:>8.3}  1.00  0.00           C\n",
                    i + 1,
                    i + 1,
                    x + m as f32,
                    0.0,
                    0.0
                );
            }
            text += "ENDMDL\n";
        }
        text += "END\n";
        Structure::from_bytes(
            text.as_bytes(),
            "t.pdb",
            &Filters::default(),
            &LoadLimits::default(),
        )
        .unwrap()
    }

    fn spec(kind: Kind, frames: usize) -> AnimationSpec {
        AnimationSpec {
            kind,
            frames,
            ..AnimationSpec::default()
        }
    }

    #[test]
    fn a_turntable_loops_without_repeating_its_first_frame() {
        let s = structure(1);
        let start = Viewport::parse(r#"{"dist": 100}"#).unwrap();
        let p = spec(Kind::Turntable, 8).plan(&s, &start).unwrap();
        assert_eq!(p.len(), 8);
        assert_eq!(p[0].viewport.rotation, start.rotation);
        // The frame after the last would be the first again: 45° steps.
        let step = Axis::Y.rotation(45.0);
        let next = step * p[7].viewport.rotation;
        assert!(next.abs_diff_eq(p[0].viewport.rotation, 1e-5), "{next:?}");
        assert!(
            !p[7]
                .viewport
                .rotation
                .abs_diff_eq(p[0].viewport.rotation, 1e-3)
        );
    }

    #[test]
    fn rock_swings_by_the_magnitude_and_zoom_ends_at_both_distances() {
        let s = structure(1);
        let start = Viewport::parse(r#"{"dist": 100}"#).unwrap();
        let p = spec(Kind::Rock, 4).plan(&s, &start).unwrap();
        // Quarter of the period: +20°, three quarters: −20°.
        assert!(
            p[1].viewport
                .rotation
                .abs_diff_eq(Axis::Y.rotation(20.0), 1e-5)
        );
        assert!(
            p[3].viewport
                .rotation
                .abs_diff_eq(Axis::Y.rotation(-20.0), 1e-5)
        );
        let z = spec(Kind::Zoom, 5).plan(&s, &start).unwrap();
        let d: Vec<f32> = z.iter().map(|f| f.viewport.dist).collect();
        assert_eq!(d, [300.0, 237.5, 175.0, 112.5, 50.0]);
    }

    #[test]
    fn models_are_strided_or_repeated_to_the_frame_count() {
        let start = Viewport::parse(r#"{"dist": 100}"#).unwrap();
        let five = structure(5);
        let p = spec(Kind::Still, 3).plan(&five, &start).unwrap();
        assert_eq!(p.iter().map(|f| f.model).collect::<Vec<_>>(), [0, 2, 4]);
        let p = spec(Kind::Still, 9).plan(&five, &start).unwrap();
        assert_eq!(
            p.iter().map(|f| f.model).collect::<Vec<_>>(),
            [0, 1, 1, 2, 2, 3, 3, 4, 4]
        );
        // A still of one model is one frame; a turntable of it is not.
        assert_eq!(
            spec(Kind::Still, 24)
                .plan(&structure(1), &start)
                .unwrap()
                .len(),
            1
        );
        assert_eq!(
            spec(Kind::Turntable, 24).plan(&five, &start).unwrap().len(),
            24
        );
    }

    #[test]
    fn fit_is_one_distance_for_the_whole_animation() {
        let s = structure(3);
        let start = Viewport::parse(r#"{"fit": true}"#).unwrap();
        let p = spec(Kind::Turntable, 6).plan(&s, &start).unwrap();
        let d = p[0].viewport.dist;
        assert!(p.iter().all(|f| f.viewport.dist == d && !f.viewport.fit));
        // It fits the widest frame: no frame alone needs more.
        for f in &p {
            let alone = Viewport {
                fit: true,
                ..f.viewport
            };
            let own = Scene::build(s.frame(f.model).unwrap(), &alone, 16)
                .viewport
                .dist;
            assert!(own <= d, "{own} > {d}");
        }
    }

    #[test]
    fn bad_specs_name_the_field() {
        let s = structure(1);
        let start = Viewport::default();
        let e = spec(Kind::Rock, 0)
            .plan(&s, &start)
            .unwrap_err()
            .to_string();
        assert!(e.contains("frames"), "{e}");
        let bad = AnimationSpec {
            to: f32::NAN,
            ..spec(Kind::Zoom, 4)
        };
        assert!(
            bad.plan(&s, &start)
                .unwrap_err()
                .to_string()
                .contains("`to`")
        );
    }
}
