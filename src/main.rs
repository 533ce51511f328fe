//! `prot2prot` command line: thin wrappers over the library pipeline.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand};
use prot2prot::alpha::Background;
use prot2prot::animation;
use prot2prot::colorize::Colorize;
use prot2prot::encode::{self, Encoding, Format};
use prot2prot::error::Error;
use prot2prot::generator::Backend;
use prot2prot::models::{self, Manifest, ModelArgs, Registry, Sessions, load_on};
use prot2prot::pipeline::{self, RenderRequest};
use prot2prot::selection::{self, ColorBy, Selections};
use prot2prot::sketch::{Layers, SketchMode};
use prot2prot::structure::{Filters, LoadLimits, Structure};
use prot2prot::viewport::Viewport;

#[derive(Parser)]
#[command(name = "prot2prot", version, about = "Photorealistic images of macromolecules from PDB/mmCIF files", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a structure with a trained generator and write a PNG, WebP or JPEG.
    Render(RenderArgs),
    /// Render an animation (still, rock, turntable, zoom) as APNG, GIF, MP4 or a zip of PNG frames.
    Animate(Box<AnimateArgs>),
    /// Draw only the sketch (the generator's input), its simple variant and the scene JSON.
    Sketch(SketchArgs),
    /// Draw the sketch of a scene JSON (from `sketch --scene-out`) again, at any size: the same atoms and camera.
    Redraw(RedrawArgs),
    /// Add chalk_shadow's floor shadow, computed from a scene JSON, to a render of it over white (as the service does for a model with `floor_shadow`).
    Floor(FloorArgs),
    /// Print what a structure file holds (format, frames, atoms, elements, what the filters dropped) as JSON.
    Inspect(StructureArgs),
    /// Run every model's in-process reference check and print the differences.
    Verify(ModelArgs),
    /// List the installed models.
    Models(ModelArgs),
    /// Render a list of structures (a manifest: one job a line) into a folder; sharded, resumable.
    Batch(Box<prot2prot::batch::BatchArgs>),
    /// Run the HTTP render service.
    #[cfg(feature = "server")]
    Serve(Box<prot2prot::server::Config>),
}

/// A structure file and the filters applied while loading it.
#[derive(Args)]
struct StructureArgs {
    /// Structure file: PDB or mmCIF, plain or gzip (format detected from content).
    structure: PathBuf,
    /// Keep water molecules (dropped by default).
    #[arg(long)]
    waters: bool,
    /// Drop hydrogen atoms.
    #[arg(long)]
    no_hydrogens: bool,
    /// Drop hetero groups (ligands, ions); modified polymer residues stay.
    #[arg(long)]
    no_hetero: bool,
    /// Keep only these chains, comma-separated (e.g. A,B).
    #[arg(long, value_delimiter = ',')]
    chains: Option<Vec<String>>,
}

impl StructureArgs {
    fn load(&self) -> Result<Structure, Failure> {
        let filters = Filters {
            waters: self.waters,
            hydrogens: !self.no_hydrogens,
            hetero: !self.no_hetero,
            chains: self.chains.clone(),
        };
        Structure::from_path(&self.structure, &filters, &LoadLimits::default())
            .map_err(|e| Failure::from(Error::from(e)))
    }
}

/// A structure and the view of it to draw.
#[derive(Args)]
struct InputArgs {
    #[command(flatten)]
    structure: StructureArgs,
    #[command(flatten)]
    view: ViewArgs,
    /// Frame (MODEL) to draw, from 0.
    #[arg(long, default_value_t = 0)]
    frame: usize,
}

/// Where the camera is and how large the image.
#[derive(Args)]
struct ViewArgs {
    /// Viewport JSON, inline or @file, e.g. '{"dist":150,"rotation":[[1,0,0],[0,1,0],[0,0,1]]}'.
    /// Also accepts "euler":{"x":..,"y":..,"z":..} (degrees), "pan":{"x":..,"y":..} (Å) and "fit":true.
    #[arg(long, default_value = "{}")]
    viewport: String,
    /// Image size in pixels (square).
    #[arg(long, default_value_t = pipeline::DEFAULT_SIZE)]
    size: u32,
}

/// A JSON flag's text: inline, or the file after '@'.
fn inline_or_file(value: &str, what: &str) -> Result<String, Failure> {
    match value.strip_prefix('@') {
        Some(path) => std::fs::read_to_string(path)
            .map_err(|e| Failure::Input(format!("{what} file {path}: {e}"))),
        None => Ok(value.to_string()),
    }
}

impl ViewArgs {
    fn viewport(&self) -> Result<Viewport, Failure> {
        let text = inline_or_file(&self.viewport, "viewport")?;
        Viewport::parse(&text).map_err(|e| Failure::from(Error::from(e)))
    }
}

#[derive(Args)]
struct RenderArgs {
    #[command(flatten)]
    input: InputArgs,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    look: LookArgs,
    /// Output image; its extension picks the format: .png, .webp (lossless) or .jpg/.jpeg.
    #[arg(long, short)]
    out: PathBuf,
    /// JPEG quality, 1–100 (default 90).
    #[arg(long)]
    quality: Option<u32>,
    /// white, or transparent (alpha from the atoms' coverage; PNG or WebP).
    #[arg(long, value_enum, default_value_t = Background::default())]
    background: Background,
    /// Also write the sketch that was fed to the generator.
    #[arg(long)]
    sketch_out: Option<PathBuf>,
}

/// Style and tint of a render.
#[derive(Args)]
#[command(group(clap::ArgGroup::new("tint").multiple(true).args(["color", "color_by"])))]
struct LookArgs {
    /// Style id (see `prot2prot models`).
    #[arg(long, default_value = pipeline::DEFAULT_STYLE)]
    style: String,
    /// Tint colour, hex (#33aa55 or 33aa55); enables colorization.
    #[arg(long)]
    color: Option<String>,
    /// Colorization strength, 0–1 (of --color and --color-by).
    #[arg(long, requires = "tint")]
    color_strength: Option<f32>,
    /// Colorization blend (blur radius at 1024 px; of --color and --color-by).
    #[arg(long, requires = "tint")]
    color_blend: Option<f32>,
    /// Tints by selection, JSON inline or @file: an array of entries, each one of
    /// "chains": ["A"], "residues": "B:10-45" or "elements": ["C"], plus "color" and optional
    /// "strength" and "blend"; later entries over earlier ones, all over --color.
    #[arg(long)]
    colors: Option<String>,
    /// Colour each chain from a colour-blind-safe palette (Okabe–Ito); --colors go over it.
    #[arg(long, value_enum)]
    color_by: Option<ColorBy>,
}

impl LookArgs {
    fn colorize(&self) -> Result<Option<Colorize>, Failure> {
        Ok(self
            .color
            .as_deref()
            .map(|c| Colorize::new(c, self.color_strength, self.color_blend))
            .transpose()?)
    }

    fn selections(&self) -> Result<Selections, Failure> {
        let colors = match &self.colors {
            Some(v) => {
                let text = inline_or_file(v, "--colors")?;
                let value = serde_json::from_str(&text)
                    .map_err(|e| Failure::Input(format!("--colors is not valid JSON: {e}")))?;
                selection::parse_colors(&value)?
            }
            None => Vec::new(),
        };
        Ok(Selections {
            color_by: self
                .color_by
                .map(|by| selection::color_by(by, self.color_strength, self.color_blend))
                .transpose()?,
            colors,
        })
    }
}

#[derive(Args)]
struct AnimateArgs {
    #[command(flatten)]
    structure: StructureArgs,
    /// The start view.
    #[command(flatten)]
    view: ViewArgs,
    #[command(flatten)]
    model: ModelArgs,
    #[command(flatten)]
    look: LookArgs,
    /// still (the file's own models), rock, turntable or zoom.
    #[arg(long, value_enum, default_value_t = animation::Kind::default())]
    kind: animation::Kind,
    /// Frames in the result (a still of a single-model file has one).
    #[arg(long, default_value_t = animation::DEFAULT_FRAMES)]
    frames: usize,
    /// Rock: degrees either side of the start view.
    #[arg(long, default_value_t = animation::DEFAULT_MAGNITUDE)]
    magnitude: f32,
    /// Turntable: the view axis to turn about.
    #[arg(long, value_enum, default_value_t = animation::Axis::default())]
    axis: animation::Axis,
    /// Zoom: start distance (Å).
    #[arg(long, default_value_t = animation::DEFAULT_ZOOM.0)]
    from: f32,
    /// Zoom: end distance (Å).
    #[arg(long, default_value_t = animation::DEFAULT_ZOOM.1)]
    to: f32,
    /// apng, gif, mp4 (H.264, needs ffmpeg) or zip (of PNG frames); default from the --out extension.
    #[arg(long, value_enum)]
    format: Option<animation::encode::Format>,
    /// Frames per second.
    #[arg(long, default_value_t = animation::encode::DEFAULT_FPS)]
    fps: u32,
    /// Output file.
    #[arg(long, short)]
    out: PathBuf,
}

#[derive(Args)]
struct SketchArgs {
    #[command(flatten)]
    input: InputArgs,
    /// Output sketch PNG.
    #[arg(long, short)]
    out: PathBuf,
    /// Also write the simple sketch (largest disc only, no outline).
    #[arg(long)]
    simple_out: Option<PathBuf>,
    /// Also write the scene JSON (camera-space atoms, radii, elements, projection).
    #[arg(long)]
    scene_out: Option<PathBuf>,
    /// Sketch encoding: precise (the dataset's sketches), near (depth from the nearest
    /// atom surface: a candidate), surface (the visible sphere surfaces, depth-tested
    /// per pixel: the shipped models), surface2 (surface on a square-root
    /// depth scale: a candidate), surface3 (surface2 with lines where spheres
    /// intersect: a candidate) or compat (the original's quirks).
    #[arg(long, value_enum, default_value_t = SketchMode::default())]
    mode: SketchMode,
}

#[derive(Args)]
struct RedrawArgs {
    /// Scene JSON written by `sketch --scene-out`.
    scene: PathBuf,
    /// Image size in pixels (the focal length scales with it).
    #[arg(long)]
    size: u32,
    /// Output sketch PNG.
    #[arg(long, short)]
    out: PathBuf,
    /// Also write the simple sketch.
    #[arg(long)]
    simple_out: Option<PathBuf>,
    /// Draw in this sketch version (e.g. p2p-near-1) instead of the
    /// scene's own, to train or evaluate a model of another version on the
    /// same views.
    #[arg(long, value_parser = SketchMode::parse_version)]
    sketch_version: Option<SketchMode>,
}

#[derive(Args)]
struct FloorArgs {
    /// Scene JSON written by `sketch --scene-out`.
    scene: PathBuf,
    /// The render over white (PNG, any size: the scene is placed at it).
    #[arg(long)]
    render: PathBuf,
    /// Output PNG.
    #[arg(long, short)]
    out: PathBuf,
}

/// Failures, with the exit code each maps to.
enum Failure {
    /// 3: the input structure, viewport or options are unusable.
    Input(String),
    /// 4: models or ONNX Runtime are missing or refused.
    Model(String),
    /// 1: anything else (e.g. cannot write the output).
    Other(String),
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        match e {
            Error::Model(m) => Failure::Model(m.to_string()),
            Error::Encode(m) => Failure::Other(m),
            other => Failure::Input(other.to_string()),
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(a) => render(a),
        Command::Animate(a) => animate(*a),
        Command::Sketch(a) => sketch(a),
        Command::Redraw(a) => redraw(a),
        Command::Floor(a) => add_floor(a),
        Command::Inspect(a) => inspect(a),
        Command::Verify(a) => verify(a),
        Command::Models(a) => list_models(a),
        Command::Batch(a) => batch(&a),
        #[cfg(feature = "server")]
        Command::Serve(c) => serve(*c),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            let (code, msg) = match f {
                Failure::Input(m) => (3, m),
                Failure::Model(m) => (4, m),
                Failure::Other(m) => (1, m),
            };
            eprintln!("prot2prot: error: {msg}");
            ExitCode::from(code)
        }
    }
}

fn load_input(a: &InputArgs) -> Result<(Structure, Viewport), Failure> {
    let viewport = a.view.viewport()?;
    Ok((a.structure.load()?, viewport))
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    std::fs::write(path, bytes).map_err(|e| Failure::Other(format!("{}: {e}", path.display())))
}

fn write_png(path: &Path, img: &image::RgbImage) -> Result<(), Failure> {
    write(path, &encode::png(img)?)
}

/// The models of `style` (all of them if none has it, or with `None`).
fn load_registry(a: &ModelArgs, style: Option<&str>) -> Result<Registry, Failure> {
    let r = Registry::load_where(&a.models, &a.session, |e| {
        style.is_none_or(|s| e.style == s)
    })
    .map_err(|e| Failure::Model(e.to_string()))?;
    if let Some(e) = &r.plugin_error {
        eprintln!("prot2prot: warning: serving on the CPU EP: {e}");
    }
    Ok(r)
}

/// The output format from the file name, with the flags that go with it.
fn output_encoding(
    out: &Path,
    quality: Option<u32>,
    background: Background,
) -> Result<Encoding, Failure> {
    let format = out
        .extension()
        .and_then(|e| e.to_str())
        .and_then(Format::from_extension)
        .ok_or_else(|| {
            Failure::Input(format!(
                "{}: end the file name in .png, .webp, .jpg or .jpeg (the format follows it)",
                out.display()
            ))
        })?;
    if background == Background::Transparent && !format.has_alpha() {
        return Err(Failure::Input(format!(
            "{}: JPEG has no alpha channel; --background transparent needs .png or .webp",
            out.display()
        )));
    }
    Ok(Encoding::new(format, quality)?)
}

fn render(a: RenderArgs) -> Result<(), Failure> {
    let t0 = Instant::now();
    let encoding = output_encoding(&a.out, a.quality, a.background)?;
    let (structure, viewport) = load_input(&a.input)?;
    let colorize = a.look.colorize()?;
    let selections = a.look.selections()?;
    let t_load = t0.elapsed();
    let registry = load_registry(&a.model, Some(&a.look.style))?;
    for r in &registry.refused {
        eprintln!("prot2prot: warning: model {} refused: {}", r.id, r.error);
    }
    let req = RenderRequest {
        style: &a.look.style,
        size: a.input.view.size,
        viewport,
        frame: a.input.frame,
        colorize,
        selections,
        background: a.background,
    };
    let out = pipeline::render(&structure, &registry, &req)?;
    write(&a.out, &encode::encode(out.pixels(), encoding)?)?;
    if let Some(p) = &a.sketch_out {
        write_png(p, &out.sketched.sketch.full)?;
    }
    let scene = &out.sketched.scene;
    eprintln!(
        "wrote {} ({}², style {}, model {}): {} atoms drawn, {} off canvas; load {:.0} ms, sketch {:.1} ms, inference {:.0} ms, colorize {:.1} ms",
        a.out.display(),
        a.input.view.size,
        a.look.style,
        out.model_id,
        scene.atoms.len(),
        scene.atoms_off_canvas,
        t_load.as_secs_f64() * 1e3,
        out.timings.sketch * 1e3,
        out.timings.inference * 1e3,
        out.timings.colorize * 1e3
    );
    println!("{}", scene.viewport.to_json());
    Ok(())
}

fn animate(a: AnimateArgs) -> Result<(), Failure> {
    use animation::encode::Format;
    let format = match a.format {
        Some(f) => f,
        None => match a.out.extension().and_then(|e| e.to_str()) {
            Some("gif") => Format::Gif,
            Some("png" | "apng") => Format::Apng,
            Some("zip") => Format::Zip,
            Some("mp4") => Format::Mp4,
            _ => {
                return Err(Failure::Input(format!(
                    "{}: say --format apng|gif|mp4|zip, or end the file name in .png, .gif, .mp4 or .zip",
                    a.out.display()
                )));
            }
        },
    };
    let spec = animation::AnimationSpec {
        kind: a.kind,
        frames: a.frames,
        magnitude: a.magnitude,
        axis: a.axis,
        from: a.from,
        to: a.to,
    };
    let start = a.view.viewport()?;
    let structure = a.structure.load()?;
    let plan = spec.plan(&structure, &start)?;
    let registry = load_registry(&a.model, Some(&a.look.style))?;
    let req = RenderRequest {
        style: &a.look.style,
        size: a.view.size,
        viewport: start,
        frame: 0,
        colorize: a.look.colorize()?,
        selections: a.look.selections()?,
        background: Background::White,
    };
    let t = Instant::now();
    // A progress bar on a terminal; nothing when stderr is not one.
    let bar = indicatif::ProgressBar::new(plan.len() as u64).with_style(
        indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} frames, {per_sec}, ETA {eta}",
        )
        .map_err(|e| Failure::Other(e.to_string()))?,
    );
    let frames = animation::render(&structure, &registry, &plan, &req, |done, _| {
        bar.set_position(done as u64)
    })?;
    bar.finish_and_clear();
    let images: Vec<_> = frames.into_iter().map(|f| f.image).collect();
    let bytes = animation::encode::encode(&images, format, a.fps)?;
    write(&a.out, &bytes)?;
    eprintln!(
        "wrote {} ({} frames, {}², {:?}, {} fps, {:.0} KiB) in {:.1} s",
        a.out.display(),
        images.len(),
        a.view.size,
        format,
        a.fps,
        bytes.len() as f64 / 1024.0,
        t.elapsed().as_secs_f64()
    );
    Ok(())
}

fn sketch(a: SketchArgs) -> Result<(), Failure> {
    let (structure, viewport) = load_input(&a.input)?;
    let mode = a.mode;
    let layers = Layers {
        simple: a.simple_out.is_some(),
        ..Layers::default()
    };
    let s = pipeline::sketch(
        &structure,
        a.input.frame,
        &viewport,
        a.input.view.size,
        mode,
        &layers,
    )?;
    write_png(&a.out, &s.sketch.full)?;
    if let (Some(p), Some(img)) = (&a.simple_out, &s.sketch.simple) {
        write_png(p, img)?;
    }
    if let Some(p) = &a.scene_out {
        let json = serde_json::to_vec(&s.scene.to_json(mode.version()))
            .map_err(|e| Failure::Other(e.to_string()))?;
        write(p, &json)?;
    }
    let r = &structure.report;
    eprintln!(
        "wrote {}: {} atoms drawn, {} off canvas (read {}, dropped: waters {}, hydrogens {}, hetero {}, chains {}, altloc {}; elements guessed {})",
        a.out.display(),
        s.scene.atoms.len(),
        s.scene.atoms_off_canvas,
        r.atoms_read,
        r.waters_dropped,
        r.hydrogens_dropped,
        r.hetero_dropped,
        r.chain_filtered,
        r.altloc_dropped,
        r.elements_guessed
    );
    println!("{}", s.scene.viewport.to_json());
    Ok(())
}

fn redraw(a: RedrawArgs) -> Result<(), Failure> {
    let text = std::fs::read_to_string(&a.scene)
        .map_err(|e| Failure::Input(format!("{}: {e}", a.scene.display())))?;
    let layers = Layers {
        simple: a.simple_out.is_some(),
        ..Layers::default()
    };
    let s = pipeline::sketch_scene(&text, a.size, a.sketch_version, &layers)
        .map_err(|e| Failure::Input(format!("{}: {e}", a.scene.display())))?;
    write_png(&a.out, &s.sketch.full)?;
    if let (Some(p), Some(img)) = (&a.simple_out, &s.sketch.simple) {
        write_png(p, img)?;
    }
    eprintln!(
        "wrote {}: {} atoms drawn, {} off canvas",
        a.out.display(),
        s.scene.atoms.len(),
        s.scene.atoms_off_canvas
    );
    Ok(())
}

fn add_floor(a: FloorArgs) -> Result<(), Failure> {
    let text = std::fs::read_to_string(&a.scene)
        .map_err(|e| Failure::Input(format!("{}: {e}", a.scene.display())))?;
    let mut render = image::open(&a.render)
        .map_err(|e| Failure::Input(format!("{}: {e}", a.render.display())))?
        .to_rgb8();
    let (w, h) = render.dimensions();
    if w != h {
        return Err(Failure::Input(format!(
            "{}: the render is {w}×{h}; renders are square",
            a.render.display()
        )));
    }
    let layers = Layers {
        coverage: true,
        ..Layers::default()
    };
    let s = pipeline::sketch_scene(&text, w, None, &layers)
        .map_err(|e| Failure::Input(format!("{}: {e}", a.scene.display())))?;
    let coverage = s
        .sketch
        .coverage
        .as_ref()
        .expect("coverage layer requested");
    prot2prot::floor::add_to(&mut render, &s.scene, coverage);
    write_png(&a.out, &render)
}

fn inspect(a: StructureArgs) -> Result<(), Failure> {
    let json = serde_json::to_string_pretty(&prot2prot::structure::inspect(&a.load()?))
        .map_err(|e| Failure::Other(e.to_string()))?;
    println!("{json}");
    Ok(())
}

fn verify(a: ModelArgs) -> Result<(), Failure> {
    let registry = load_registry(&a, None)?;
    if registry.models.is_empty() && registry.refused.is_empty() {
        return Err(Failure::Model(
            prot2prot::error::ModelError::NoModels {
                dir: a.models.display().to_string(),
            }
            .to_string(),
        ));
    }
    // The serving path's check, and the CPU EP in f32 (the reference path)
    // beside it when another backend serves.
    let env = prot2prot::generator::environment(a.session.ort_lib.as_deref())
        .map_err(|e| Failure::Model(e.to_string()))?;
    // Entries naming one file share its CPU session here too.
    let mut cpu_sessions = Sessions::new(env, a.session.intra_threads, 1);
    let mut failed = 0;
    for m in &registry.models {
        println!(
            "PASS {:<24} {}, sha256 ok, sketch {}",
            m.entry.id,
            m.reference.summary(),
            m.entry.sketch_version
        );
        for f in &m.fallbacks {
            println!("     {:<24} passed over {f}", "");
        }
        if m.reference.backend != Backend::CPU_F32 {
            let path = a.models.join(&m.entry.file);
            match load_on(
                &a.models,
                &m.entry,
                &path,
                Backend::CPU_F32,
                &mut cpu_sessions,
            ) {
                Ok((_, r)) => println!("PASS {:<24} {}", "", r.summary()),
                Err(e) => {
                    failed += 1;
                    println!("FAIL {:<24} {e}", "");
                }
            }
        }
    }
    for r in &registry.refused {
        println!("FAIL {:<24} {}", r.id, r.error);
    }
    if failed > 0 {
        return Err(Failure::Model(format!(
            "{failed} model(s) failed the CPU EP f32 check"
        )));
    }
    if registry.refused.is_empty() {
        Ok(())
    } else {
        Err(Failure::Model(format!(
            "{} of {} models failed verification",
            registry.refused.len(),
            registry.refused.len() + registry.models.len()
        )))
    }
}

fn list_models(a: ModelArgs) -> Result<(), Failure> {
    let manifest = Manifest::read(&a.models).map_err(|e| Failure::Model(e.to_string()))?;
    if manifest.models.is_empty() {
        println!("no models in {}", a.models.display());
    }
    // A file several entries use (a graph with an output per style, or the
    // weights the graphs of one generator share) is listed, and its bytes
    // counted, once: with its first entry.
    let keys: Vec<Vec<PathBuf>> = manifest
        .models
        .iter()
        .map(|m| {
            m.files()
                .iter()
                .map(|(f, _)| models::file_key(&a.models.join(f)))
                .collect()
        })
        .collect();
    let mut files: Vec<(&PathBuf, &str)> = Vec::new();
    let (mut bytes, mut missing, mut mentions) = (0u64, 0usize, 0usize);
    for (m, key) in manifest.models.iter().zip(&keys) {
        let shared = keys.iter().filter(|k| k[0] == key[0]).count() > 1;
        let mut sizes = Vec::new();
        for (k, (name, _)) in key.iter().zip(m.files()) {
            mentions += 1;
            sizes.push(match files.iter().find(|(f, _)| *f == k) {
                Some((_, first)) => format!("shares {name} with {first}"),
                None => {
                    files.push((k, &m.id));
                    match std::fs::metadata(k) {
                        Ok(md) => {
                            bytes += md.len();
                            format!("{:.1} MB", md.len() as f64 / 1e6)
                        }
                        Err(_) => {
                            missing += 1;
                            format!("{name} missing")
                        }
                    }
                }
            });
        }
        let size = sizes.join(" + ");
        let mut output = if shared {
            format!(" (output {})", m.output)
        } else {
            String::new()
        };
        if m.floor_shadow {
            output.push_str(" + the computed floor shadow");
        }
        let scaled = m.scaled_sizes(u32::MAX);
        let scaled = if scaled.is_empty() {
            String::new()
        } else {
            format!(" scaled {scaled:?}")
        };
        println!(
            "{:<24} style {:<14} {:<16} sizes {:?}{scaled}  sketch {}  {size}{output}",
            m.id, m.style, m.display_name, m.sizes, m.sketch_version
        );
    }
    if files.len() < mentions {
        println!(
            "{} models in {} file(s), {:.1} MB{}",
            manifest.models.len(),
            files.len(),
            bytes as f64 / 1e6,
            if missing > 0 {
                format!(" ({missing} missing)")
            } else {
                String::new()
            }
        );
    }
    Ok(())
}

fn batch(a: &prot2prot::batch::BatchArgs) -> Result<(), Failure> {
    use prot2prot::batch::BatchError;
    let summary = prot2prot::batch::run(a).map_err(|e| match e {
        BatchError::Manifest(m) => Failure::Input(m),
        BatchError::Model(m) => Failure::Model(m),
        BatchError::Output(m) => Failure::Other(m),
    })?;
    summary.error().map_or(Ok(()), |m| Err(Failure::Other(m)))
}

#[cfg(feature = "server")]
fn serve(config: prot2prot::server::Config) -> Result<(), Failure> {
    use prot2prot::server::start::StartError;
    prot2prot::server::start::run(config).map_err(|e| match e {
        StartError::Model(m) => Failure::Model(m),
        StartError::Other(m) => Failure::Other(m),
    })
}
