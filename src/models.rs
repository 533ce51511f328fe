//! The model registry: `models/manifest.json` lists each generator with its
//! style, sizes, tensor names, sketch version, sha256, provenance and
//! measured quality. Loading checks the checksum and the sketch version,
//! creates the session once, and runs the in-process reference check: the
//! golden input (a real sketch) must reproduce the golden output computed by
//! Python onnxruntime at export time within `tolerance`.
//!
//! One ONNX file may hold several styles, one graph output each: entries
//! that name the same file share one session per backend ([`Sessions`]),
//! each reading its own `output` and checked against its own golden output.

use std::path::{Path, PathBuf};

use ndarray::Array4;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::ModelError;
use crate::generator::backend::{self, Backend, Precision};
use crate::generator::{self, Generator, SessionOptions, SharedSession};
use crate::sketch::SketchMode;

/// The flags of every command that loads models: where they are and how
/// their sessions run.
#[derive(Clone, Debug, clap::Args)]
pub struct ModelArgs {
    /// Directory holding manifest.json and the ONNX models.
    #[arg(long, env = "PROT2PROT_MODELS", default_value = "models")]
    pub models: PathBuf,
    #[command(flatten)]
    pub session: SessionOptions,
}

pub const MANIFEST_FORMAT: &str = "prot2prot-models";
/// Default reference-check tolerance (max |Δ| over the output tensor).
pub const DEFAULT_TOLERANCE: f32 = 1e-4;

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub format: String,
    pub version: u32,
    #[serde(default)]
    pub models: Vec<ModelEntry>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelEntry {
    pub id: String,
    /// Style id, e.g. `chalk`.
    pub style: String,
    pub display_name: String,
    /// What the look is (lighting, materials, colour scheme).
    pub description: String,
    /// Image sizes this model serves.
    pub sizes: Vec<u32>,
    /// ONNX file, relative to the manifest.
    pub file: String,
    pub sha256: String,
    /// Where the graph keeps its weights when not inside it (absent: inside).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub external_data: Option<ExternalData>,
    pub input: String,
    pub output: String,
    pub sketch_version: String,
    pub golden: Golden,
    /// How the model was made (data, steps, time, hyper-parameters).
    #[serde(default)]
    pub provenance: serde_json::Value,
    /// Measured quality (SSIM/PSNR on held-out structures).
    #[serde(default)]
    pub quality: serde_json::Value,
    /// Sizes served beyond `sizes` (absent: only `sizes`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scaling: Option<Scaling>,
    /// The renders get the studio floor's ground shadow, computed from the
    /// scene and added to the generator's output (`floor`): chalk_shadow
    /// served by the chalk generator.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub floor_shadow: bool,
}

/// Tensors a graph keeps in a separate file (ONNX external data). The
/// graphs of a multi-style generator, one per style so that a render runs
/// only its style's head, all name one such file: the shared trunk's weights
/// are stored once.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExternalData {
    /// Relative to the manifest, as the graph's tensors name it.
    pub file: String,
    pub sha256: String,
}

/// Sizes other than the listed ones: the model runs at a listed size (the
/// smallest at or above, else the largest: [`ModelEntry::inference_size`])
/// and its render is resized (Lanczos3) — measured against 2048² teacher
/// renders, this beat running the network at 2048² (SSIM 0.93 vs 0.90 for
/// chalk: the network invents ring and blotch textures at four times its
/// training scale), at a quarter of the cost. Downscaling works the same
/// way: 256² from the 512² render measured SSIM 0.87–0.88 against 0.83–0.85
/// for a network trained at 256². Served only where the quality measured
/// that way (`quality.by_size.<size>.ssim`) reaches `min_ssim`; between two
/// measured sizes the worse counts, outside the measured sizes nothing is
/// served.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scaling {
    /// Extra sizes are multiples of this (the U-Net halves the image seven times).
    pub multiple_of: u32,
    /// Least SSIM vs the teacher for a size to be served.
    pub min_ssim: f64,
}

/// Whether and how a model serves one size.
#[derive(Clone, Debug, PartialEq)]
pub enum SizeFit {
    /// One of the model's listed sizes.
    Listed,
    /// A scaled size, with the SSIM that admits it.
    Scaled { ssim: f64 },
    /// Not served, and why (a sentence for the user).
    Refused(String),
}

impl ModelEntry {
    /// The files the model is made of, each with its sha256 as the manifest
    /// records it: the graph, then its external data if any.
    pub fn files(&self) -> Vec<(&str, &str)> {
        let mut out = vec![(self.file.as_str(), self.sha256.as_str())];
        if let Some(x) = &self.external_data {
            out.push((x.file.as_str(), x.sha256.as_str()));
        }
        out
    }

    /// What identifies the model's numbers in cache keys and ETags: the
    /// graph's sha256, joined by its external data's (new weights under an
    /// unchanged graph are a new model).
    pub fn identity(&self) -> String {
        match &self.external_data {
            None => self.sha256.clone(),
            Some(x) => format!("{}+{}", self.sha256, x.sha256),
        }
    }

    /// `(size, SSIM)` measured for this model, by size.
    pub fn measured_ssim(&self) -> Vec<(u32, f64)> {
        let mut out: Vec<(u32, f64)> = self
            .quality
            .get("by_size")
            .and_then(|b| b.as_object())
            .into_iter()
            .flatten()
            .filter_map(|(k, v)| Some((k.parse().ok()?, v.get("ssim")?.as_f64()?)))
            .collect();
        out.sort_by_key(|&(size, _)| size);
        out
    }

    /// The largest size this model may serve (listed or measured for scaling).
    pub fn largest_size(&self) -> u32 {
        let listed = self.sizes.iter().copied().max().unwrap_or(0);
        match &self.scaling {
            Some(_) => self
                .measured_ssim()
                .last()
                .map_or(listed, |&(s, _)| s.max(listed)),
            None => listed,
        }
    }

    /// The listed size the network runs at to serve `size`: `size` itself,
    /// else the smallest listed size above it (then downscaled), else the
    /// largest (then upscaled).
    pub fn inference_size(&self, size: u32) -> u32 {
        let mut listed = self.sizes.clone();
        listed.sort_unstable();
        listed
            .iter()
            .copied()
            .find(|&s| s >= size)
            .or(listed.last().copied())
            .unwrap_or(size)
    }

    /// The sizes up to `max` served scaled (resized from a listed size), ascending.
    pub fn scaled_sizes(&self, max: u32) -> Vec<u32> {
        let Some(scaling) = &self.scaling else {
            return Vec::new();
        };
        let step = scaling.multiple_of.max(1);
        (step..=self.largest_size().min(max))
            .step_by(step as usize)
            .filter(|&n| matches!(self.fits(n), SizeFit::Scaled { .. }))
            .collect()
    }

    pub fn fits(&self, size: u32) -> SizeFit {
        if self.sizes.contains(&size) {
            return SizeFit::Listed;
        }
        let Some(scaling) = &self.scaling else {
            return SizeFit::Refused(format!("{} serves only its listed sizes", self.id));
        };
        if scaling.multiple_of == 0 || !size.is_multiple_of(scaling.multiple_of) {
            return SizeFit::Refused(format!(
                "other sizes are served in steps of {}",
                scaling.multiple_of
            ));
        }
        let measured = self.measured_ssim();
        // Below the smallest listed size the render is downscaled: served
        // only from a size measured that way up (e.g. 256² from 512²).
        if let Some(&(first, _)) = measured.first().filter(|&&(first, _)| size < first) {
            return SizeFit::Refused(format!("its quality is measured from {first}² up only"));
        }
        let below = measured.iter().rev().find(|&&(s, _)| s <= size);
        let Some(&(above_size, above_ssim)) = measured.iter().find(|&&(s, _)| s >= size) else {
            return SizeFit::Refused(format!(
                "its quality is measured up to {}² only",
                measured.last().map_or(0, |&(s, _)| s)
            ));
        };
        let (at, ssim) = match below {
            Some(&(s, q)) if q < above_ssim => (s, q),
            _ => (above_size, above_ssim),
        };
        if ssim < scaling.min_ssim {
            return SizeFit::Refused(format!(
                "its quality measured at {at}² (SSIM {ssim:.3} vs the teacher renders) is below the {:.3} required",
                scaling.min_ssim
            ));
        }
        SizeFit::Scaled { ssim }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Golden {
    /// A sketch PNG, relative to the manifest.
    pub input: String,
    /// The `.npy` float32 NCHW output of Python onnxruntime for it.
    pub output: String,
    /// f32 paths (CPU EP, OpenVINO f32): the largest |Δ| allowed.
    #[serde(default = "default_tolerance")]
    pub tolerance: f32,
    /// bf16 (OpenVINO): limits measured at export; absent = not allowed in bf16.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bf16: Option<Tolerance>,
}

/// Reference-check limits for a reduced precision, in tensor units
/// ([-1, 1]; one grey level is 1/127.5).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    pub max_abs: f32,
    pub mean_abs: f32,
}

fn default_tolerance() -> f32 {
    DEFAULT_TOLERANCE
}

impl Golden {
    /// The limits for a precision, if that precision is allowed.
    pub fn tolerance_for(&self, precision: Precision) -> Option<Tolerance> {
        match precision {
            // f32 runs are compared on the worst value only.
            Precision::F32 => Some(Tolerance {
                max_abs: self.tolerance,
                mean_abs: self.tolerance,
            }),
            Precision::Bf16 => self.bf16,
        }
    }
}

/// Outcome of the reference check for one model on one backend.
#[derive(Clone, Debug, Serialize)]
pub struct ReferenceCheck {
    pub backend: Backend,
    pub max_abs_diff: f32,
    pub mean_abs_diff: f32,
    pub tolerance: Tolerance,
    pub passed: bool,
}

impl ReferenceCheck {
    pub fn summary(&self) -> String {
        format!(
            "{}: max|Δ| = {:.3e} (limit {:.1e}), mean|Δ| = {:.3e} (limit {:.1e})",
            self.backend,
            self.max_abs_diff,
            self.tolerance.max_abs,
            self.mean_abs_diff,
            self.tolerance.mean_abs
        )
    }
}

pub struct LoadedModel {
    pub entry: ModelEntry,
    pub sketch_mode: SketchMode,
    pub generator: Generator,
    /// The check on the backend that serves it.
    pub reference: ReferenceCheck,
    /// Why better backends were passed over for this model (empty when the
    /// first choice serves).
    pub fallbacks: Vec<String>,
}

/// A model the registry refused, and why.
#[derive(Debug)]
pub struct Refused {
    pub id: String,
    pub error: ModelError,
}

pub struct Registry {
    pub dir: PathBuf,
    pub models: Vec<LoadedModel>,
    pub refused: Vec<Refused>,
    /// Why the OpenVINO plugin is not in use, when it was wanted but not loaded.
    pub plugin_error: Option<String>,
    /// Every style of the manifest, in its order, loaded or not
    /// ([`Registry::load_where`]): what an unknown style is told exists.
    pub manifest_styles: Vec<String>,
}

pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    let bytes = std::fs::read(path)?;
    Ok(hex::encode(Sha256::digest(&bytes)))
}

/// What identifies a model file: `dir/a.onnx`, `dir/./a.onnx` and a link
/// to it are one file (and share one session).
pub fn file_key(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

/// What loading builds once per model file, for every entry naming it: the
/// file's sha256 and one session per backend. Failures are kept too, so a
/// file that does not build on a backend is tried there once, and every
/// entry of it is told the same reason.
pub struct Sessions {
    env: &'static ort::environment::Environment,
    intra_threads: usize,
    copies: usize,
    // Few files and backends: a list, keyed by the canonical path.
    hashes: Vec<(PathBuf, Result<String, String>)>,
    sessions: Vec<(PathBuf, Backend, Result<SharedSession, ModelError>)>,
}

impl Sessions {
    /// `copies`: sessions per file and backend ([`SharedSession::load`]).
    pub fn new(
        env: &'static ort::environment::Environment,
        intra_threads: usize,
        copies: usize,
    ) -> Sessions {
        Sessions {
            env,
            intra_threads,
            copies,
            hashes: Vec::new(),
            sessions: Vec::new(),
        }
    }

    /// The sha256 of `path`, read once.
    pub fn sha256(&mut self, path: &Path) -> Result<String, String> {
        let key = file_key(path);
        if let Some((_, r)) = self.hashes.iter().find(|(p, _)| *p == key) {
            return r.clone();
        }
        let r = sha256_file(path).map_err(|e| e.to_string());
        self.hashes.push((key, r.clone()));
        r
    }

    /// Drops what is kept for the file `key` ([`file_key`]); generators
    /// made from its sessions keep theirs.
    pub fn forget(&mut self, key: &Path) {
        self.hashes.retain(|(p, _)| p != key);
        self.sessions.retain(|(p, _, _)| p != key);
    }

    /// The session for `path` on `backend`, built on first use.
    pub fn session(&mut self, path: &Path, backend: Backend) -> Result<SharedSession, ModelError> {
        let key = file_key(path);
        let i = match self
            .sessions
            .iter()
            .position(|(p, b, _)| *p == key && *b == backend)
        {
            Some(i) => i,
            None => {
                let r =
                    SharedSession::load(self.env, path, backend, self.intra_threads, self.copies);
                self.sessions.push((key, backend, r));
                self.sessions.len() - 1
            }
        };
        self.sessions[i].2.as_ref().cloned().map_err(|e| match e {
            // Session creation fails with these two; the text is what counts.
            ModelError::Backend(m) => ModelError::Backend(m.clone()),
            ModelError::Runtime(m) => ModelError::Runtime(m.clone()),
            other => ModelError::Runtime(other.to_string()),
        })
    }
}

impl Manifest {
    pub fn read(dir: &Path) -> Result<Manifest, ModelError> {
        let path = dir.join("manifest.json");
        let err = |message: String| ModelError::Manifest {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(&path).map_err(|e| err(e.to_string()))?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| err(e.to_string()))?;
        if m.format != MANIFEST_FORMAT || m.version != 1 {
            return Err(err(format!(
                "expected format {MANIFEST_FORMAT:?} version 1, found {:?} version {}",
                m.format, m.version
            )));
        }
        Ok(m)
    }
}

impl Registry {
    /// Loads every model of the manifest in `dir`. Models that fail a check
    /// are refused (listed in `refused`), never served.
    /// An error is returned when nothing can be served as asked: no
    /// manifest, no ONNX Runtime, or a forced EP/precision that is unusable.
    pub fn load(dir: &Path, opts: &SessionOptions) -> Result<Registry, ModelError> {
        Self::load_where(dir, opts, |_| true)
    }

    /// [`Registry::load`] of the entries `wanted` picks, when it picks any
    /// (a CLI render needs one style, and every model loaded costs its
    /// checksums, sessions and golden runs); otherwise of every entry, so
    /// that [`Registry::find`] can say what there is.
    pub fn load_where(
        dir: &Path,
        opts: &SessionOptions,
        wanted: impl Fn(&ModelEntry) -> bool,
    ) -> Result<Registry, ModelError> {
        let mut manifest = Manifest::read(dir)?;
        let mut manifest_styles: Vec<String> = Vec::new();
        for e in &manifest.models {
            if !manifest_styles.contains(&e.style) {
                manifest_styles.push(e.style.clone());
            }
        }
        if manifest.models.iter().any(&wanted) {
            manifest.models.retain(&wanted);
        }
        let mut registry = Registry {
            dir: dir.to_path_buf(),
            models: Vec::new(),
            refused: Vec::new(),
            plugin_error: None,
            manifest_styles,
        };
        if manifest.models.is_empty() {
            return Ok(registry);
        }
        let env = generator::environment(opts.ort_lib.as_deref())?;
        let plugin = match opts.ep {
            generator::EpChoice::Cpu => Err("not requested (--ep cpu)".to_string()),
            _ => {
                generator::runtime::register_openvino(env, opts.openvino_lib.as_deref()).map(|_| ())
            }
        };
        let plan = backend::plan(
            opts.ep,
            opts.precision,
            plugin.as_ref().map(|_| ()).map_err(String::as_str),
            backend::cpu_has_native_bf16(),
        )?;
        if opts.ep != generator::EpChoice::Cpu {
            registry.plugin_error = plugin.err();
        }
        let mut sessions = Sessions::new(env, opts.intra_threads, opts.sessions_per_file);
        let files: Vec<PathBuf> = manifest
            .models
            .iter()
            .map(|e| file_key(&dir.join(&e.file)))
            .collect();
        for (i, entry) in manifest.models.into_iter().enumerate() {
            let id = entry.id.clone();
            match load_one(dir, entry, &plan, &mut sessions) {
                Ok(m) => registry.models.push(m),
                Err(error) => registry.refused.push(Refused { id, error }),
            }
            // After a file's last entry, its sessions no entry kept are freed.
            if !files[i + 1..].contains(&files[i]) {
                sessions.forget(&files[i]);
            }
        }
        Ok(registry)
    }

    /// One inference per session and served size: the first run at a shape
    /// compiles kernels for it (OpenVINO especially), so the service does
    /// this before it accepts requests. Models sharing a session warm up
    /// together, in one run computing all of their outputs; each session of
    /// a file's pool runs. Returns (models, comma-separated; size; seconds),
    /// one row per run.
    pub fn warm_up(&self) -> Result<Vec<(String, u32, f64)>, ModelError> {
        let mut out = Vec::new();
        for group in self.by_session() {
            let mut sizes: Vec<u32> = Vec::new();
            for m in &group {
                for &size in &m.entry.sizes {
                    if !sizes.contains(&size) {
                        sizes.push(size);
                    }
                }
            }
            for size in sizes {
                let users: Vec<&LoadedModel> = group
                    .iter()
                    .copied()
                    .filter(|m| m.entry.sizes.contains(&size))
                    .collect();
                let mut outputs: Vec<&str> = Vec::new();
                for m in &users {
                    if !outputs.contains(&m.generator.output()) {
                        outputs.push(m.generator.output());
                    }
                }
                let ids: Vec<&str> = users.iter().map(|m| m.entry.id.as_str()).collect();
                // A black sketch (no atoms): the background pixels of a real one.
                let x = Array4::<f32>::from_elem((1, 3, size as usize, size as usize), -1.0);
                let g = &users[0].generator;
                for copy in 0..g.session().copies() {
                    let t = std::time::Instant::now();
                    g.session().run_on(copy, g.input(), x.view(), &outputs)?;
                    out.push((ids.join(","), size, t.elapsed().as_secs_f64()));
                }
            }
        }
        Ok(out)
    }

    /// The served models grouped by the session they share, in manifest order.
    pub fn by_session(&self) -> Vec<Vec<&LoadedModel>> {
        let mut groups: Vec<Vec<&LoadedModel>> = Vec::new();
        for m in &self.models {
            let s = m.generator.session();
            match groups
                .iter_mut()
                .find(|g| g[0].generator.session().same_as(s))
            {
                Some(g) => g.push(m),
                None => groups.push(vec![m]),
            }
        }
        groups
    }

    /// All models loaded and none refused.
    pub fn ready(&self) -> bool {
        !self.models.is_empty() && self.refused.is_empty()
    }

    /// The model serving `style` at `size`.
    pub fn find(&self, style: &str, size: u32) -> Result<&LoadedModel, ModelError> {
        if self.models.is_empty() {
            // Say why nothing is usable: refused models, or none installed.
            if let Some(r) = self.refused.first() {
                return Err(ModelError::Invalid {
                    id: r.id.clone(),
                    message: format!(
                        "refused at load ({} model(s) refused): {}",
                        self.refused.len(),
                        r.error
                    ),
                });
            }
            return Err(ModelError::NoModels {
                dir: self.dir.display().to_string(),
            });
        }
        let of_style: Vec<&LoadedModel> = self
            .models
            .iter()
            .filter(|m| m.entry.style == style)
            .collect();
        if of_style.is_empty() {
            let mut styles = self.styles();
            if !self.manifest_styles.is_empty() {
                styles = self.manifest_styles.iter().map(String::as_str).collect();
            }
            return Err(ModelError::UnknownStyle {
                style: style.to_string(),
                available: styles.join(", "),
            });
        }
        if let Some(m) = of_style.iter().find(|m| m.entry.sizes.contains(&size)) {
            return Ok(m);
        }
        // Other sizes: the model that scales (the largest, by its manifest).
        let mut why = None;
        for m in &of_style {
            match m.entry.fits(size) {
                SizeFit::Listed | SizeFit::Scaled { .. } => return Ok(m),
                SizeFit::Refused(reason) if m.entry.scaling.is_some() => why = Some(reason),
                SizeFit::Refused(_) => {}
            }
        }
        let mut sizes: Vec<u32> = of_style
            .iter()
            .flat_map(|m| m.entry.sizes.clone())
            .collect();
        sizes.sort_unstable();
        let mut available = sizes
            .iter()
            .map(u32::to_string)
            .collect::<Vec<_>>()
            .join(", ");
        if let Some(reason) = why {
            available = format!("{available} and scaled sizes; not {size}: {reason}");
        }
        Err(ModelError::UnsupportedSize {
            style: style.to_string(),
            size,
            available,
        })
    }

    /// Distinct style ids, in manifest order.
    pub fn styles(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for m in &self.models {
            if !out.contains(&m.entry.style.as_str()) {
                out.push(&m.entry.style);
            }
        }
        out
    }
}

/// `name` is one normal path component (`a.onnx`, not `x/a.onnx`, `..` or `/a`).
fn is_plain_file_name(name: &str) -> bool {
    let mut parts = Path::new(name).components();
    matches!(
        (parts.next(), parts.next()),
        (Some(std::path::Component::Normal(_)), None)
    )
}

fn load_one(
    dir: &Path,
    entry: ModelEntry,
    plan: &[Backend],
    sessions: &mut Sessions,
) -> Result<LoadedModel, ModelError> {
    let path = dir.join(&entry.file);
    let invalid = |message: String| ModelError::Invalid {
        id: entry.id.clone(),
        message,
    };
    // File names only: a manifest reads nothing outside its folder.
    let golden = [entry.golden.input.as_str(), entry.golden.output.as_str()];
    for name in entry.files().iter().map(|(f, _)| *f).chain(golden) {
        if !is_plain_file_name(name) {
            return Err(invalid(format!(
                "file {name:?}: expected the name of a file in {} (no folders, no '..')",
                dir.display()
            )));
        }
    }
    // Every file of it, before ONNX Runtime reads any.
    for (file, expected) in entry.files() {
        let file = dir.join(file);
        let actual = sessions
            .sha256(&file)
            .map_err(|e| invalid(format!("{}: {e}", file.display())))?;
        if !actual.eq_ignore_ascii_case(expected) {
            return Err(ModelError::Checksum {
                id: entry.id.clone(),
                path: file.display().to_string(),
                expected: expected.to_string(),
                actual,
            });
        }
    }
    let sketch_mode = SketchMode::from_version(&entry.sketch_version).ok_or_else(|| {
        ModelError::SketchVersion {
            id: entry.id.clone(),
            model: entry.sketch_version.clone(),
            ours: SketchMode::versions(),
        }
    })?;
    // The first backend of the plan that loads the model and reproduces its
    // golden output within that precision's tolerance serves it.
    let mut fallbacks = Vec::new();
    let mut last = None;
    for &b in plan {
        match load_on(dir, &entry, &path, b, sessions) {
            Ok((generator, reference)) => {
                return Ok(LoadedModel {
                    entry,
                    sketch_mode,
                    generator,
                    reference,
                    fallbacks,
                });
            }
            Err(e) => {
                fallbacks.push(format!("{b}: {e}"));
                last = Some(e);
            }
        }
    }
    Err(match (last, fallbacks.len()) {
        (Some(e), 1) => e,
        _ => invalid(format!(
            "no backend could serve it: {}",
            fallbacks.join("; ")
        )),
    })
}

/// A generator for `entry` on `backend` (on the session of `path` there,
/// shared with the other entries naming that file), checked against the
/// entry's golden output.
pub fn load_on(
    dir: &Path,
    entry: &ModelEntry,
    path: &Path,
    backend: Backend,
    sessions: &mut Sessions,
) -> Result<(Generator, ReferenceCheck), ModelError> {
    // Before building a session: no tolerance, no check, no serving.
    let tolerance = entry
        .golden
        .tolerance_for(backend.precision)
        .ok_or_else(|| ModelError::Invalid {
            id: entry.id.clone(),
            message: format!(
                "the manifest records no {} tolerance for it",
                backend.precision_name()
            ),
        })?;
    let generator = sessions
        .session(path, backend)?
        .generator(&entry.input, &entry.output)?;
    let reference = reference_check(dir, entry, &generator, tolerance)?;
    if !reference.passed {
        return Err(ModelError::ReferenceMismatch {
            id: entry.id.clone(),
            backend: backend.to_string(),
            detail: reference.summary(),
        });
    }
    Ok((generator, reference))
}

/// Runs the golden input through `generator` and compares with the golden
/// output within `tolerance` (the one for the generator's precision).
pub fn reference_check(
    dir: &Path,
    entry: &ModelEntry,
    generator: &Generator,
    tolerance: Tolerance,
) -> Result<ReferenceCheck, ModelError> {
    let invalid = |message: String| ModelError::Invalid {
        id: entry.id.clone(),
        message,
    };
    let input_path = dir.join(&entry.golden.input);
    let img = image::open(&input_path)
        .map_err(|e| invalid(format!("golden input {}: {e}", input_path.display())))?
        .to_rgb8();
    let output_path = dir.join(&entry.golden.output);
    let expected: Array4<f32> = ndarray_npy::read_npy(&output_path)
        .map_err(|e| invalid(format!("golden output {}: {e}", output_path.display())))?;
    let got = generator.run(generator::to_tensor(&img).view())?;
    if got.dim() != expected.dim() {
        return Err(invalid(format!(
            "golden output has shape {:?}, the model produced {:?}",
            expected.dim(),
            got.dim()
        )));
    }
    let (mut max_abs_diff, mut sum) = (0.0f32, 0.0f64);
    for (a, b) in got.iter().zip(expected.iter()) {
        let d = (a - b).abs();
        let d = if d.is_nan() { f32::INFINITY } else { d };
        max_abs_diff = max_abs_diff.max(d);
        sum += f64::from(d);
    }
    let mean_abs_diff = (sum / got.len().max(1) as f64) as f32;
    Ok(ReferenceCheck {
        backend: generator.backend,
        max_abs_diff,
        mean_abs_diff,
        tolerance,
        passed: max_abs_diff <= tolerance.max_abs && mean_abs_diff <= tolerance.mean_abs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(scaling: Option<Scaling>, measured: &[(u32, f64)]) -> ModelEntry {
        let by_size: serde_json::Map<String, serde_json::Value> = measured
            .iter()
            .map(|&(s, q)| (s.to_string(), serde_json::json!({ "ssim": q })))
            .collect();
        serde_json::from_value(serde_json::json!({
            "id": "chalk-512", "style": "chalk", "display_name": "Chalk", "description": "",
            "sizes": [512, 1024], "file": "chalk-512.onnx", "sha256": "", "input": "sketch",
            "output": "render", "sketch_version": "p2p-precise-1",
            "golden": {"input": "in.png", "output": "out.npy"},
            "quality": {"by_size": by_size},
            "scaling": scaling,
        }))
        .unwrap()
    }

    #[test]
    fn scaled_sizes_are_gated_by_measured_quality() {
        let measured = [(512, 0.89), (1024, 0.91), (2048, 0.90)];
        let scaling = Scaling {
            multiple_of: 256,
            min_ssim: 0.895,
        };
        let e = entry(Some(scaling.clone()), &measured);
        assert_eq!(e.fits(1024), SizeFit::Listed);
        assert_eq!(e.fits(2048), SizeFit::Scaled { ssim: 0.90 });
        // Between two measured sizes the worse one counts.
        assert_eq!(e.fits(1536), SizeFit::Scaled { ssim: 0.90 });
        // 768 lies between 512 (0.89) and 1024 (0.91): 0.89 < 0.895.
        let SizeFit::Refused(why) = e.fits(768) else {
            panic!("768 served")
        };
        assert!(why.contains("512²") && why.contains("0.890"), "{why}");
        for bad in [1000, 2304, 256] {
            assert!(matches!(e.fits(bad), SizeFit::Refused(_)), "{bad}");
        }
        let SizeFit::Refused(why) = e.fits(2304) else {
            unreachable!()
        };
        assert!(why.contains("measured up to 2048"), "{why}");
        let SizeFit::Refused(why) = e.fits(256) else {
            unreachable!()
        };
        assert!(why.contains("measured from 512² up"), "{why}");
        // Measured downscaled from 512² (as the shipped models are), 256² is served.
        let down = entry(Some(scaling.clone()), &[(256, 0.90), (512, 0.89)]);
        assert_eq!(down.fits(256), SizeFit::Scaled { ssim: 0.90 });
        assert_eq!(down.inference_size(256), 512);
        assert_eq!(e.scaled_sizes(4096), [1280, 1536, 1792, 2048]);
        assert_eq!(e.scaled_sizes(1600), [1280, 1536]);
        assert_eq!(down.scaled_sizes(4096), [256]);
        assert_eq!(e.largest_size(), 2048);
        assert_eq!(
            [512, 768, 1024, 2048].map(|n| e.inference_size(n)),
            [512, 1024, 1024, 1024]
        );
        // A higher bar refuses 2048 too; no scaling serves only the list.
        let strict = entry(
            Some(Scaling {
                min_ssim: 0.95,
                ..scaling
            }),
            &measured,
        );
        assert!(matches!(strict.fits(2048), SizeFit::Refused(_)));
        let plain = entry(None, &measured);
        assert!(matches!(plain.fits(2048), SizeFit::Refused(_)));
        assert_eq!(plain.largest_size(), 1024);
        assert!(plain.scaled_sizes(4096).is_empty());
    }

    #[test]
    fn find_explains_why_nothing_is_usable() {
        let empty = Registry {
            dir: "models".into(),
            models: Vec::new(),
            refused: Vec::new(),
            plugin_error: None,
            manifest_styles: Vec::new(),
        };
        let e = empty.find("chalk", 512).err().unwrap().to_string();
        assert!(e.contains("no product model is installed in models"), "{e}");
        let refused = Registry {
            refused: vec![Refused {
                id: "chalk-512".into(),
                error: ModelError::Invalid {
                    id: "chalk-512".into(),
                    message: "bad".into(),
                },
            }],
            ..empty
        };
        let e = refused.find("chalk", 512).err().unwrap().to_string();
        assert!(
            e.contains("refused at load") && e.contains("chalk-512"),
            "{e}"
        );
    }
}
