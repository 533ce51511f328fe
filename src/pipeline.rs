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
use crate::floor;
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
    /// After the generator: colorize and the floor shadow.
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
    check_size(size)?;
    let scene = Scene::build(structure.frame(frame)?, viewport, size);
    let sketch = sketch::draw(&scene, mode, layers);
    Ok(Sketched { scene, sketch })
}

/// The sketch of a scene JSON (`sketch --scene-out`) drawn again at `size`
/// in the encoding it was made with (see [`Scene::from_json`]), or in
/// `mode` (a model trained on another encoding, from the same scenes).
pub fn sketch_scene(
    scene_json: &str,
    size: u32,
    mode: Option<SketchMode>,
    layers: &Layers,
) -> Result<Sketched> {
    check_size(size)?;
    let options = |message: String| Error::Options {
        option: "scene",
        message,
    };
    let (scene, version) = Scene::from_json(scene_json, size).map_err(options)?;
    let mode = match mode {
        Some(m) => m,
        None => SketchMode::parse_version(&version).map_err(options)?,
    };
    let sketch = sketch::draw(&scene, mode, layers);
    Ok(Sketched { scene, sketch })
}

/// A square RGB image resampled to `size`² (Lanczos3, SIMD).
pub fn resize(img: RgbImage, size: u32) -> Result<RgbImage> {
    use fast_image_resize::{PixelType, Resizer, images::Image};
    let failed = |e: String| Error::Encode(format!("resizing to {size}²: {e}"));
    let (w, h) = img.dimensions();
    let src = Image::from_vec_u8(w, h, img.into_raw(), PixelType::U8x3)
        .map_err(|e| failed(e.to_string()))?;
    let mut dst = Image::new(size, size, PixelType::U8x3);
    Resizer::new()
        .resize(&src, &mut dst, None)
        .map_err(|e| failed(e.to_string()))?;
    RgbImage::from_raw(size, size, dst.into_vec()).ok_or_else(|| failed("buffer size".into()))
}

fn check_size(size: u32) -> Result<()> {
    if SKETCH_SIZES.contains(&size) {
        return Ok(());
    }
    Err(Error::Options {
        option: "size",
        message: format!(
            "must be between {} and {} pixels, got {size}",
            SKETCH_SIZES.start(),
            SKETCH_SIZES.end()
        ),
    })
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
        coverage: req.background == Background::Transparent || model.entry.floor_shadow,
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
/// selection), the floor shadow where the model's entry asks for it, then
/// the transparent cut-out.
pub fn finish(p: Prepared, req: &RenderRequest) -> Result<Rendered> {
    let t1 = Instant::now();
    // A scaled size: the network runs at a listed size on the same scene
    // and its render is resized (see models::Scaling); the sketch at the
    // requested size still gives the colorize masks and the alpha.
    let infer = p.model.entry.inference_size(req.size);
    let resketched;
    let input = if infer == req.size {
        &p.sketched.sketch.full
    } else {
        let scene = p.sketched.scene.at_size(infer);
        resketched = sketch::draw(&scene, p.model.sketch_mode, &Layers::default()).full;
        &resketched
    };
    let out = p.model.generator.run(generator::to_tensor(input).view())?;
    let mut image = generator::to_image(out.view())?;
    if infer != req.size {
        image = resize(image, req.size)?;
    }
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
    if p.model.entry.floor_shadow {
        let coverage = sketch.coverage.as_ref().ok_or_else(|| {
            Error::Encode("the floor shadow needs the sketch's coverage layer".into())
        })?;
        floor::add_to(&mut image, &p.sketched.scene, coverage);
    }
    let t3 = Instant::now();
    let transparent = (req.background == Background::Transparent)
        .then_some(sketch.coverage.as_ref())
        .flatten()
        .map(|coverage| {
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
