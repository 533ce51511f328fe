//! The one render pipeline: structure → camera → sketch → generator →
//! colorize. The CLI, the HTTP service and the training tools all call
//! these functions.

use std::time::Instant;

use image::{RgbImage, RgbaImage};
use serde::Serialize;

use crate::alpha::{self, Background};
use crate::colorize::{self, Colorize, Mask};
use crate::encode::Pixels;
use crate::error::{Error, Result};
use crate::generator;
use crate::models::{LoadedModel, Registry};
use crate::scene::Scene;
use crate::selection::Selections;
use crate::sketch::{self, Groups, Layers, Sketch, SketchMode};
use crate::structure::Structure;
use crate::viewport::Viewport;

/// Sketch sizes accepted when no model constrains the size.
pub const SKETCH_SIZES: std::ops::RangeInclusive<u32> = 16..=4096;
/// What a request that names no size or style gets (CLI and service).
pub const DEFAULT_SIZE: u32 = 512;
pub const DEFAULT_STYLE: &str = "simple_surf";

/// Seconds spent per stage.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Timings {
    pub sketch: f64,
    pub inference: f64,
    pub colorize: f64,
}

pub struct Sketched {
    pub scene: Scene,
    pub sketch: Sketch,
}

/// Places the camera and draws the sketch of one frame, with the layers
/// asked for.
pub fn sketch(
    structure: &Structure,
    frame: usize,
    viewport: &Viewport,
    size: u32,
    mode: SketchMode,
    layers: &Layers,
) -> Result<Sketched> {
    if !SKETCH_SIZES.contains(&size) {
        return Err(Error::Options {
            option: "size",
            message: format!(
                "must be between {} and {} pixels, got {size}",
                SKETCH_SIZES.start(),
                SKETCH_SIZES.end()
            ),
        });
    }
    let scene = Scene::build(structure.frame(frame)?, viewport, size);
    let sketch = sketch::draw(&scene, mode, layers);
    Ok(Sketched { scene, sketch })
}

#[derive(Clone, Debug)]
pub struct RenderRequest<'a> {
    pub style: &'a str,
    pub size: u32,
    pub viewport: Viewport,
    pub frame: usize,
    /// Whole-molecule tint (first).
    pub colorize: Option<Colorize>,
    /// Tints by selection (over the whole-molecule one).
    pub selections: Selections,
    pub background: Background,
}

pub struct Rendered {
    /// The render over the generator's white (tinted).
    pub image: RgbImage,
    /// With `Background::Transparent`: the render with alpha.
    pub transparent: Option<RgbaImage>,
    pub sketched: Sketched,
    pub model_id: String,
    pub timings: Timings,
}

impl Rendered {
    /// What to encode: the transparent image when there is one.
    pub fn pixels(&self) -> Pixels<'_> {
        match &self.transparent {
            Some(rgba) => Pixels::Rgba(rgba),
            None => Pixels::Rgb(&self.image),
        }
    }
}

/// Renders one frame with the model serving the requested style and size.
pub fn render(structure: &Structure, models: &Registry, req: &RenderRequest) -> Result<Rendered> {
    finish(prepare(structure, models, req)?, req)
}

/// The first half of a render: the model for the request and its sketch.
/// Split from [`finish`] so that a sequence of frames can sketch the next
/// frame while this one runs through the generator (`animation::render`).
pub struct Prepared<'m> {
    model: &'m LoadedModel,
    sketched: Sketched,
    /// The tint of each selection group (`Sketch::masks`, in order).
    group_tints: Vec<Colorize>,
    sketch_s: f64,
}

pub fn prepare<'m>(
    structure: &Structure,
    models: &'m Registry,
    req: &RenderRequest,
) -> Result<Prepared<'m>> {
    let model = models.find(req.style, req.size)?;
    let t0 = Instant::now();
    let groups = req.selections.resolve(structure.frame(req.frame)?)?;
    let layers = Layers {
        simple: req.colorize.is_some(),
        coverage: req.background == Background::Transparent,
        groups: groups.as_ref().map(|g| Groups {
            of_atom: &g.of_atom,
            count: g.tints.len(),
        }),
    };
    let sketched = sketch(
        structure,
        req.frame,
        &req.viewport,
        req.size,
        model.sketch_mode,
        &layers,
    )?;
    Ok(Prepared {
        model,
        sketched,
        group_tints: groups.map(|g| g.tints).unwrap_or_default(),
        sketch_s: t0.elapsed().as_secs_f64(),
    })
}

/// The second half: generator, colorize (the whole molecule, then each
/// selection), then the transparent cut-out.
pub fn finish(p: Prepared, req: &RenderRequest) -> Result<Rendered> {
    let t1 = Instant::now();
    let out = p
        .model
        .generator
        .run(generator::to_tensor(&p.sketched.sketch.full).view())?;
    let mut image = generator::to_image(out.view())?;
    let t2 = Instant::now();
    let sketch = &p.sketched.sketch;
    if let Some(simple) = &sketch.simple {
        let tints: Vec<(Mask, Colorize)> = req
            .colorize
            .map(|c| (Mask::Molecule, c))
            .into_iter()
            .chain(sketch.masks.iter().map(Mask::Selection).zip(p.group_tints))
            .collect();
        image = colorize::apply_all(&image, simple, &tints);
    }
    let t3 = Instant::now();
    let transparent = sketch.coverage.as_ref().map(|coverage| {
        alpha::cut_out(
            &image,
            coverage,
            alpha::casts_floor_shadow(&p.model.entry.style),
        )
    });
    Ok(Rendered {
        image,
        transparent,
        sketched: p.sketched,
        model_id: p.model.entry.id.clone(),
        timings: Timings {
            sketch: p.sketch_s,
            inference: (t2 - t1).as_secs_f64(),
            colorize: (t3 - t2).as_secs_f64(),
        },
    })
}
