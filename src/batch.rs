//! Batch rendering (`prot2prot batch`): a manifest of jobs, one a line,
//! rendered into a folder through the one pipeline.
//!
//! * **Manifest.** Each line is a JSON object (`structure` and optional
//!   `style`, `size`, `viewport`, `frame`, `chains`, `color`,
//!   `color_strength`, `color_blend`, `out`), or a bare PDB ID or path as
//!   shorthand for `{"structure": …}`. Blank lines and `#` comments are not
//!   jobs. Paths are relative to the manifest's folder; IDs are fetched as
//!   the service fetches them (`server::fetch`, configured by the same
//!   `PROT2PROT_*` variables).
//! * **Shards.** Job k (counting jobs, not lines, from 0) belongs to shard
//!   k mod count, so shards partition the list and stay balanced;
//!   `--shard-index` defaults from `JOB_COMPLETION_INDEX` (a Kubernetes
//!   Indexed Job), `--shard-count` from `PROT2PROT_SHARD_COUNT`.
//! * **Resume.** An output that exists and is a complete image is skipped;
//!   outputs are written to a temporary file and renamed, so an interrupted
//!   run leaves no partial image under the final name.
//! * **Failures.** A job that fails (bad line, unreadable structure, unknown
//!   style, fetch error) is reported with its line number and reason, the
//!   rest still render; the shard's failures also go to
//!   `failures-<index>-of-<count>.tsv` in the output folder.

use std::io::{IsTerminal, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use serde::Deserialize;
use thiserror::Error;

use crate::alpha::Background;
use crate::colorize::Colorize;
use crate::encode::{self, Encoding, Format};
use crate::models::{ModelArgs, Registry};
use crate::pipeline::{self, RenderRequest};
use crate::selection::Selections;
use crate::structure::{Filters, LoadLimits, Structure};
use crate::viewport::Viewport;

/// The variable `--shard-count` defaults from (an Indexed Job sets it to
/// its `completions`; Kubernetes itself only sets the index).
pub const SHARD_COUNT_ENV: &str = "PROT2PROT_SHARD_COUNT";

/// `prot2prot batch`: flags, each line's defaults.
#[derive(Clone, Debug, clap::Args)]
pub struct BatchArgs {
    /// The job list: one job a line, a JSON object or a bare PDB ID or path ('#' starts a comment); README "Batch rendering".
    pub manifest: PathBuf,
    /// Output folder (created when missing).
    #[arg(long, short)]
    pub out: PathBuf,
    /// This shard's index, from 0 (jobs k with k mod count = index are this shard's).
    #[arg(long, env = "JOB_COMPLETION_INDEX", default_value_t = 0)]
    pub shard_index: usize,
    /// Number of shards the list is split into.
    #[arg(long, env = SHARD_COUNT_ENV, default_value_t = 1)]
    pub shard_count: usize,
    /// Style of jobs that name none.
    #[arg(long, default_value = pipeline::DEFAULT_STYLE)]
    pub style: String,
    /// Image size of jobs that name none.
    #[arg(long, default_value_t = pipeline::DEFAULT_SIZE)]
    pub size: u32,
    /// Viewport JSON of jobs that name none (default: fit each structure).
    #[arg(long, default_value = r#"{"fit": true}"#)]
    pub viewport: String,
    /// Image format of jobs without "out" (their files are <name>.<format>).
    #[arg(long, value_enum, default_value_t = Format::Png)]
    pub format: Format,
    /// Keep water molecules (dropped by default).
    #[arg(long)]
    pub waters: bool,
    /// Drop hydrogen atoms.
    #[arg(long)]
    pub no_hydrogens: bool,
    /// Drop hetero groups (ligands, ions).
    #[arg(long)]
    pub no_hetero: bool,
    /// Render every job, even those whose output is already complete.
    #[arg(long)]
    pub force: bool,
    /// Only check the manifest: report unusable lines and what this shard would render; loads no model, writes nothing.
    #[arg(long)]
    pub check: bool,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Why a batch could not run at all (a failed job is not one of these).
#[derive(Debug, Error)]
pub enum BatchError {
    #[error("{0}")]
    Manifest(String),
    #[error("{0}")]
    Model(String),
    #[error("{0}")]
    Output(String),
}

/// Where a job's structure comes from.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Source {
    Path(PathBuf),
    /// A validated PDB or AlphaFold DB ID (canonical form).
    #[cfg(feature = "server")]
    Id(crate::server::fetch::StructureId),
}

impl Source {
    fn name(&self) -> String {
        match self {
            Source::Path(p) => p.display().to_string(),
            #[cfg(feature = "server")]
            Source::Id(id) => id.as_str().to_string(),
        }
    }
}

/// One render of the list.
#[derive(Clone, Debug)]
pub struct Job {
    pub source: Source,
    pub style: String,
    pub size: u32,
    pub viewport: Viewport,
    pub frame: usize,
    pub chains: Option<Vec<String>>,
    pub colorize: Option<Colorize>,
    /// Output file, relative to the output folder.
    pub out: PathBuf,
    pub format: Format,
}

/// One job line of the manifest: the job, or why the line is unusable.
#[derive(Clone, Debug)]
pub struct Entry {
    /// 1-based line number in the manifest.
    pub line: usize,
    /// The line's text (for reports).
    pub text: String,
    pub job: Result<Job, String>,
}

/// What a line without its own values gets.
#[derive(Clone, Debug)]
pub struct Defaults {
    pub style: String,
    pub size: u32,
    pub viewport: Viewport,
    pub format: Format,
}

/// A manifest line in its JSON form.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Line {
    structure: String,
    style: Option<String>,
    size: Option<u32>,
    /// An object, or the web app's viewport string.
    viewport: Option<serde_json::Value>,
    frame: Option<usize>,
    chains: Option<Vec<String>>,
    color: Option<String>,
    color_strength: Option<f32>,
    color_blend: Option<f32>,
    out: Option<String>,
}

/// Parses a manifest: one [`Entry`] per job line, in order. Relative
/// structure paths are taken from `base` (the manifest's folder). Two jobs
/// writing the same output make the later one an error.
pub fn parse(text: &str, base: &Path, defaults: &Defaults) -> Vec<Entry> {
    let mut entries = Vec::new();
    let mut outputs = std::collections::HashMap::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut job = parse_line(line, base, defaults);
        if let Ok(j) = &job {
            // The first line to name an output keeps it.
            let first = *outputs.entry(j.out.clone()).or_insert(i + 1);
            if first != i + 1 {
                job = Err(format!(
                    "output {} is also written by line {first}; give this line its own \"out\"",
                    j.out.display()
                ));
            }
        }
        entries.push(Entry {
            line: i + 1,
            text: line.to_string(),
            job,
        });
    }
    entries
}

fn parse_line(line: &str, base: &Path, d: &Defaults) -> Result<Job, String> {
    let spec: Line = if line.starts_with('{') {
        serde_json::from_str(line).map_err(|e| format!("not a valid job: {e}"))?
    } else if line.split_whitespace().count() == 1 {
        Line {
            structure: line.to_string(),
            style: None,
            size: None,
            viewport: None,
            frame: None,
            chains: None,
            color: None,
            color_strength: None,
            color_blend: None,
            out: None,
        }
    } else {
        return Err(
            "expected a JSON object or a single PDB ID or path (quote paths with spaces in JSON: {\"structure\": \"…\"})"
                .into(),
        );
    };
    let source = source(&spec.structure, base)?;
    let viewport = match &spec.viewport {
        None => d.viewport,
        Some(v) => {
            let text = match v {
                serde_json::Value::String(s) => s.clone(),
                other => other.to_string(),
            };
            Viewport::parse(&text).map_err(|e| e.to_string())?
        }
    };
    let colorize = match &spec.color {
        Some(c) => Some(
            Colorize::new(c, spec.color_strength, spec.color_blend).map_err(|e| e.to_string())?,
        ),
        None if spec.color_strength.is_some() || spec.color_blend.is_some() => {
            return Err("color_strength and color_blend need a \"color\"".into());
        }
        None => None,
    };
    let (out, format) = match &spec.out {
        Some(o) => output_name(o)?,
        None => {
            let stem = default_stem(&source);
            (
                PathBuf::from(format!("{stem}.{}", extension(d.format))),
                d.format,
            )
        }
    };
    Ok(Job {
        source,
        style: spec.style.unwrap_or_else(|| d.style.clone()),
        size: spec.size.unwrap_or(d.size),
        viewport,
        frame: spec.frame.unwrap_or(0),
        chains: spec.chains,
        colorize,
        out,
        format,
    })
}

/// An ID where the build can fetch and the value is one; else a path.
fn source(value: &str, base: &Path) -> Result<Source, String> {
    if value.is_empty() {
        return Err("\"structure\" is empty".into());
    }
    #[cfg(feature = "server")]
    if let Ok(id) = crate::server::fetch::StructureId::parse(value) {
        return Ok(Source::Id(id));
    }
    Ok(Source::Path(base.join(value)))
}

/// `out`: a relative file name inside the output folder, with an image
/// extension that picks the format.
fn output_name(value: &str) -> Result<(PathBuf, Format), String> {
    let p = PathBuf::from(value);
    let inside = !value.is_empty()
        && p.components().all(|c| matches!(c, Component::Normal(_)))
        && p.file_name().is_some();
    if !inside {
        return Err(format!(
            "\"out\" {value:?} must be a relative file name inside the output folder (no '..', no leading '/')"
        ));
    }
    let format = p
        .extension()
        .and_then(|e| e.to_str())
        .and_then(Format::from_extension)
        .ok_or_else(|| format!("\"out\" {value:?}: end the name in .png, .webp, .jpg or .jpeg"))?;
    Ok((p, format))
}

fn extension(f: Format) -> &'static str {
    match f {
        Format::Png => "png",
        Format::Webp => "webp",
        Format::Jpeg => "jpg",
    }
}

/// The output name of a job without "out": the ID, or the file name
/// without its compression and format extensions.
fn default_stem(source: &Source) -> String {
    match source {
        Source::Path(p) => {
            let mut name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            for ext in [".gz", ".bcif", ".cif", ".pdbx", ".pdb", ".ent", ".mmcif"] {
                if name.len() > ext.len() && name.to_ascii_lowercase().ends_with(ext) {
                    name.truncate(name.len() - ext.len());
                }
            }
            name
        }
        #[cfg(feature = "server")]
        Source::Id(id) => id.as_str().to_string(),
    }
}

/// The entries of shard `index` of `count`: job k (from 0) is shard
/// k mod count's.
pub fn shard(entries: Vec<Entry>, index: usize, count: usize) -> Vec<Entry> {
    entries
        .into_iter()
        .enumerate()
        .filter(|(k, _)| k % count == index)
        .map(|(_, e)| e)
        .collect()
}

/// Whether `path` holds a whole image of `format`: the signature and the
/// end marker (PNG IEND, JPEG EOI) or the RIFF length (WebP) are present.
pub fn is_complete(path: &Path, format: Format) -> bool {
    // The first and last 12 bytes tell; a resume over thousands of outputs
    // reads no more.
    fn ends(path: &Path) -> std::io::Result<([u8; 12], [u8; 12], u64)> {
        use std::io::{Read, Seek, SeekFrom};
        let mut f = std::fs::File::open(path)?;
        let len = f.metadata()?.len();
        let (mut head, mut tail) = ([0; 12], [0; 12]);
        f.read_exact(&mut head)?;
        f.seek(SeekFrom::End(-12))?;
        f.read_exact(&mut tail)?;
        Ok((head, tail, len))
    }
    let Ok((head, tail, len)) = ends(path) else {
        return false;
    };
    match format {
        Format::Png => {
            head.starts_with(b"\x89PNG\r\n\x1a\n") && &tail == b"\0\0\0\0IEND\xae\x42\x60\x82"
        }
        Format::Jpeg => head.starts_with(&[0xff, 0xd8]) && tail.ends_with(&[0xff, 0xd9]),
        Format::Webp => {
            &head[..4] == b"RIFF"
                && &head[8..12] == b"WEBP"
                && u64::from(u32::from_le_bytes([head[4], head[5], head[6], head[7]])) + 8 == len
        }
    }
}

/// Writes `bytes` to a temporary file beside `path`, flushed to disk, then
/// renames it: `path` is either absent or complete.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// A job that did not produce its output.
#[derive(Clone, Debug, PartialEq)]
pub struct Failed {
    pub line: usize,
    /// The structure, or the line's text where it did not parse.
    pub what: String,
    pub reason: String,
}

/// What a shard did.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    pub shard_index: usize,
    pub shard_count: usize,
    /// This shard's jobs.
    pub jobs: usize,
    pub rendered: usize,
    /// Outputs that were already complete.
    pub skipped: usize,
    pub failed: Vec<Failed>,
    pub seconds: f64,
    /// The failures report, when there were failures.
    pub report: Option<PathBuf>,
    /// `--check`: nothing rendered; `to_render` jobs would be.
    pub checked_only: bool,
    pub to_render: usize,
}

impl Summary {
    /// What went wrong, for the exit status: `None` when every job is done
    /// (or, with `--check`, usable).
    pub fn error(&self) -> Option<String> {
        match (self.failed.len(), self.checked_only) {
            (0, _) => None,
            (n, true) => Some(format!("{n} of {} jobs are unusable", self.jobs)),
            (n, false) => Some(format!(
                "{n} of {} jobs failed (the others are done)",
                self.jobs
            )),
        }
    }
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.checked_only {
            return write!(
                f,
                "shard {}/{}: {} jobs: {} to render, {} already done, {} unusable",
                self.shard_index,
                self.shard_count,
                self.jobs,
                self.to_render,
                self.skipped,
                self.failed.len()
            );
        }
        write!(
            f,
            "shard {}/{}: {} jobs: {} rendered, {} already done, {} failed in {:.1} s",
            self.shard_index,
            self.shard_count,
            self.jobs,
            self.rendered,
            self.skipped,
            self.failed.len(),
            self.seconds
        )?;
        if self.rendered > 0 && self.seconds > 0.0 {
            write!(f, " ({:.1} renders/s)", self.rendered as f64 / self.seconds)?;
        }
        Ok(())
    }
}

/// A structure loaded for a job, shared by consecutive jobs of the same
/// structure and filters (a figure series parses once).
type Loaded = Result<Arc<Structure>, String>;
/// What makes two jobs' structures the same: the source and the chains kept.
type LoadKey = (Source, Option<Vec<String>>);

/// Runs this shard of the manifest; prints progress, each failure and the
/// summary to stderr.
pub fn run(a: &BatchArgs) -> Result<Summary, BatchError> {
    let t0 = Instant::now();
    if a.shard_count == 0 || a.shard_index >= a.shard_count {
        return Err(BatchError::Manifest(format!(
            "shard index {} is not below the shard count {}: set --shard-count (or {SHARD_COUNT_ENV}) to the number of shards, e.g. the Indexed Job's completions",
            a.shard_index, a.shard_count
        )));
    }
    let text = std::fs::read_to_string(&a.manifest)
        .map_err(|e| BatchError::Manifest(format!("{}: {e}", a.manifest.display())))?;
    let defaults = Defaults {
        style: a.style.clone(),
        size: a.size,
        viewport: Viewport::parse(&a.viewport)
            .map_err(|e| BatchError::Manifest(format!("--viewport: {e}")))?,
        format: a.format,
    };
    let base = a.manifest.parent().unwrap_or(Path::new("")).to_path_buf();
    let entries = shard(parse(&text, &base, &defaults), a.shard_index, a.shard_count);
    if !a.check {
        std::fs::create_dir_all(&a.out)
            .map_err(|e| BatchError::Output(format!("{}: {e}", a.out.display())))?;
    }
    let mut summary = Summary {
        shard_index: a.shard_index,
        shard_count: a.shard_count,
        jobs: entries.len(),
        ..Summary::default()
    };
    // Bad lines and finished outputs first: a shard with nothing left to do
    // does not load the models.
    let mut todo = Vec::new();
    for e in entries {
        match e.job {
            Err(reason) => summary.failed.push(Failed {
                line: e.line,
                what: e.text,
                reason,
            }),
            Ok(job) if !a.force && is_complete(&a.out.join(&job.out), job.format) => {
                summary.skipped += 1;
            }
            Ok(job) => todo.push((e.line, job)),
        }
    }
    if a.check {
        for f in &summary.failed {
            eprintln!("line {} ({}): {}", f.line, f.what, f.reason);
        }
        summary.checked_only = true;
        summary.to_render = todo.len();
        summary.seconds = t0.elapsed().as_secs_f64();
        eprintln!("{summary}");
        return Ok(summary);
    }
    let progress = Progress::new(todo.len(), summary.jobs - todo.len());
    for f in &summary.failed {
        progress.note(&format!("line {} ({}): {}", f.line, f.what, f.reason));
    }
    if !todo.is_empty() {
        // Only the styles the jobs ask for: each model costs start-up time.
        let styles: Vec<&str> = todo.iter().map(|(_, j)| j.style.as_str()).collect();
        let registry = Registry::load_where(&a.model.models, &a.model.session, |e| {
            styles.contains(&e.style.as_str())
        })
        .map_err(|e| BatchError::Model(e.to_string()))?;
        if let Some(e) = &registry.plugin_error {
            progress.note(&format!("warning: rendering on the CPU EP: {e}"));
        }
        let filters = Filters {
            waters: a.waters,
            hydrogens: !a.no_hydrogens,
            hetero: !a.no_hetero,
            chains: None,
        };
        let jobs: Vec<Job> = todo.iter().map(|(_, j)| j.clone()).collect();
        // A loader thread fetches and parses the next structures while this
        // one renders.
        let (tx, rx) = std::sync::mpsc::sync_channel::<Loaded>(2);
        std::thread::scope(|s| {
            s.spawn(|| load_all(&jobs, &filters, tx));
            for ((line, job), loaded) in todo.iter().zip(rx) {
                let t = Instant::now();
                match loaded.and_then(|st| render_one(&st, &registry, job, &a.out)) {
                    Ok(()) => {
                        summary.rendered += 1;
                        progress.done(&format!(
                            "line {line}: {} ({} ms)",
                            a.out.join(&job.out).display(),
                            t.elapsed().as_millis()
                        ));
                    }
                    Err(reason) => {
                        progress.note(&format!("line {line} ({}): {reason}", job.source.name()));
                        progress.done("");
                        summary.failed.push(Failed {
                            line: *line,
                            what: job.source.name(),
                            reason,
                        });
                    }
                }
            }
        });
    }
    progress.finish();
    summary.failed.sort_by_key(|f| f.line);
    summary.seconds = t0.elapsed().as_secs_f64();
    summary.report = write_report(&a.out, &summary)?;
    eprintln!("{summary}");
    if let Some(r) = &summary.report {
        eprintln!("failures: {}", r.display());
    }
    Ok(summary)
}

fn render_one(
    structure: &Structure,
    registry: &Registry,
    job: &Job,
    out: &Path,
) -> Result<(), String> {
    let req = RenderRequest {
        style: &job.style,
        size: job.size,
        viewport: job.viewport,
        frame: job.frame,
        colorize: job.colorize,
        selections: Selections::default(),
        background: Background::White,
    };
    let rendered = pipeline::render(structure, registry, &req).map_err(|e| e.to_string())?;
    let encoding = Encoding::new(job.format, None).map_err(|e| e.to_string())?;
    let bytes = encode::encode(rendered.pixels(), encoding).map_err(|e| e.to_string())?;
    let dest = out.join(&job.out);
    write_atomic(&dest, &bytes).map_err(|e| format!("cannot write {}: {e}", dest.display()))
}

/// Loads each job's structure in order and sends it; stops when the
/// receiver is gone.
fn load_all(jobs: &[Job], filters: &Filters, tx: std::sync::mpsc::SyncSender<Loaded>) {
    let mut fetch = Fetch::default();
    let mut last: Option<(LoadKey, Loaded)> = None;
    for job in jobs {
        let key: LoadKey = (job.source.clone(), job.chains.clone());
        let loaded = match &last {
            Some((k, l)) if *k == key => l.clone(),
            _ => {
                let f = Filters {
                    chains: job.chains.clone(),
                    ..filters.clone()
                };
                let l = load(&job.source, &f, &mut fetch).map(Arc::new);
                last = Some((key, l.clone()));
                l
            }
        };
        if tx.send(loaded).is_err() {
            return;
        }
    }
}

// Without `server` there is nothing to fetch with.
#[cfg_attr(not(feature = "server"), allow(unused_variables))]
fn load(source: &Source, filters: &Filters, fetch: &mut Fetch) -> Result<Structure, String> {
    let limits = LoadLimits::default();
    match source {
        Source::Path(p) => Structure::from_path(p, filters, &limits).map_err(|e| {
            let mut msg = e.to_string();
            if cfg!(not(feature = "server")) && !p.exists() {
                msg.push_str(
                    "; fetching structures by PDB ID needs the `server` feature, which this build lacks",
                );
            }
            msg
        }),
        #[cfg(feature = "server")]
        Source::Id(id) => {
            let bytes = fetch.get(id)?;
            Structure::from_bytes(&bytes, id.as_str(), filters, &limits).map_err(|e| e.to_string())
        }
    }
}

/// The service's fetcher (mirror, disk cache, offline mode), configured by
/// the same `PROT2PROT_*` variables as `prot2prot serve`, made on first use.
#[derive(Default)]
struct Fetch {
    #[cfg(feature = "server")]
    state: Option<Result<(tokio::runtime::Runtime, crate::server::fetch::Fetcher), String>>,
}

#[cfg(feature = "server")]
impl Fetch {
    fn get(&mut self, id: &crate::server::fetch::StructureId) -> Result<Vec<u8>, String> {
        let state = self.state.get_or_insert_with(|| {
            #[derive(clap::Parser)]
            struct FromEnv {
                #[command(flatten)]
                config: crate::server::Config,
            }
            use clap::Parser;
            // clap's message, without its usage lines.
            let config = FromEnv::try_parse_from(["prot2prot batch"])
                .map_err(|e| {
                    let text = e.to_string();
                    let msg: Vec<&str> = text
                        .lines()
                        .map(str::trim)
                        .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
                        .collect();
                    format!(
                        "PROT2PROT_* fetch settings (as for `prot2prot serve`): {}",
                        msg.join(" ")
                    )
                })?
                .config;
            let rt = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .map_err(|e| format!("fetch runtime: {e}"))?;
            let fetcher = crate::server::fetch::Fetcher::new(config.fetch_config())?;
            Ok((rt, fetcher))
        });
        let (rt, fetcher) = state.as_ref().map_err(Clone::clone)?;
        rt.block_on(fetcher.get(id))
            .map(|(bytes, _)| bytes.to_vec())
            .map_err(|p| format!("{}: {}", p.title, p.detail))
    }
}

/// Writes the shard's failures as TSV (line, structure, reason) into the
/// output folder, or removes an old report when nothing failed.
fn write_report(out: &Path, s: &Summary) -> Result<Option<PathBuf>, BatchError> {
    let path = out.join(format!(
        "failures-{}-of-{}.tsv",
        s.shard_index, s.shard_count
    ));
    if s.failed.is_empty() {
        match std::fs::remove_file(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(BatchError::Output(format!("{}: {e}", path.display()))),
        }
        return Ok(None);
    }
    let clean = |s: &str| s.replace(['\t', '\n', '\r'], " ");
    let mut tsv = String::from("line\tstructure\treason\n");
    for f in &s.failed {
        tsv.push_str(&format!(
            "{}\t{}\t{}\n",
            f.line,
            clean(&f.what),
            clean(&f.reason)
        ));
    }
    write_atomic(&path, tsv.as_bytes())
        .map_err(|e| BatchError::Output(format!("{}: {e}", path.display())))?;
    Ok(Some(path))
}

/// A progress bar on a terminal; one line per job otherwise (logs of a
/// Kubernetes Job).
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: usize,
    done: std::cell::Cell<usize>,
}

impl Progress {
    fn new(todo: usize, already: usize) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(todo as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:30} {pos}/{len} renders, {per_sec}, ETA {eta}",
            ) {
                bar.set_style(style);
            }
            bar
        });
        if already > 0 {
            eprintln!("{todo} to render; {already} already done or unusable");
        }
        Progress {
            bar,
            total: todo,
            done: std::cell::Cell::new(0),
        }
    }

    /// A message above the bar (or a log line).
    fn note(&self, msg: &str) {
        match &self.bar {
            Some(b) => b.println(msg),
            None => eprintln!("{msg}"),
        }
    }

    /// One job finished; `msg` is logged when there is no bar.
    fn done(&self, msg: &str) {
        self.done.set(self.done.get() + 1);
        match &self.bar {
            Some(b) => b.inc(1),
            None if !msg.is_empty() => {
                eprintln!("[{}/{}] {msg}", self.done.get(), self.total)
            }
            None => {}
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn defaults() -> Defaults {
        Defaults {
            style: "chalk".into(),
            size: 256,
            viewport: Viewport::parse(r#"{"fit": true}"#).unwrap(),
            format: Format::Png,
        }
    }

    #[test]
    fn lines_parse_with_defaults_and_overrides() {
        let text = "# a comment\n\nfiles/a.pdb.gz\n{\"structure\": \"b.cif\", \"style\": \"simple_surf\", \"size\": 512, \"viewport\": {\"dist\": 90}, \"frame\": 2, \"color\": \"#33aa55\", \"out\": \"figs/b-side.webp\"}\n";
        let e = parse(text, Path::new("/data"), &defaults());
        assert_eq!(e.len(), 2);
        assert_eq!(e[0].line, 3);
        let a = e[0].job.as_ref().unwrap();
        assert_eq!(a.source, Source::Path("/data/files/a.pdb.gz".into()));
        assert_eq!((a.style.as_str(), a.size, a.frame), ("chalk", 256, 0));
        assert_eq!(a.out, PathBuf::from("a.png"));
        assert!(a.viewport.fit);
        let b = e[1].job.as_ref().unwrap();
        assert_eq!((b.style.as_str(), b.size, b.frame), ("simple_surf", 512, 2));
        assert_eq!(
            (b.out.to_str().unwrap(), b.format),
            ("figs/b-side.webp", Format::Webp)
        );
        assert_eq!(b.viewport.dist, 90.0);
        assert!(!b.viewport.fit);
        assert_eq!(b.colorize.unwrap().color, [0x33, 0xaa, 0x55]);
    }

    #[test]
    fn bad_lines_say_why() {
        let text = concat!(
            "{\"structure\": \"a.pdb\", \"colour\": \"red\"}\n",
            "{\"structure\": \"a.pdb\", \"out\": \"../x.png\"}\n",
            "{\"structure\": \"a.pdb\", \"out\": \"x.tiff\"}\n",
            "two words\n",
            "{\"structure\": \"a.pdb\", \"viewport\": {\"dist\": -1}}\n",
            "a.pdb\n",
            "{\"structure\": \"a.pdb\", \"style\": \"other\"}\n",
        );
        let e = parse(text, Path::new(""), &defaults());
        let err = |i: usize| e[i].job.as_ref().unwrap_err().clone();
        assert!(err(0).contains("unknown field `colour`"), "{}", err(0));
        assert!(err(1).contains("inside the output folder"), "{}", err(1));
        assert!(err(2).contains(".png, .webp"), "{}", err(2));
        assert!(err(3).contains("single PDB ID or path"), "{}", err(3));
        assert!(err(4).contains("dist"), "{}", err(4));
        assert!(e[5].job.is_ok());
        // Same default output name as line 6.
        assert!(err(6).contains("also written by line 6"), "{}", err(6));
    }

    #[cfg(feature = "server")]
    #[test]
    fn ids_are_ids_and_the_rest_are_paths() {
        let e = parse(
            "5iy4\nAF-P69905-F1\n5iy4.pdb\n",
            Path::new("d"),
            &defaults(),
        );
        let src = |i: usize| e[i].job.as_ref().unwrap().source.clone();
        assert!(matches!(src(0), Source::Id(id) if id.as_str() == "5IY4"));
        assert_eq!(e[0].job.as_ref().unwrap().out, PathBuf::from("5IY4.png"));
        assert!(matches!(src(1), Source::Id(_)));
        assert_eq!(src(2), Source::Path("d/5iy4.pdb".into()));
    }

    #[test]
    fn shards_partition_the_jobs() {
        let text: String = (0..23).map(|i| format!("s{i}.pdb\n# c\n")).collect();
        let all = parse(&text, Path::new(""), &defaults());
        for count in [1, 2, 3, 7, 30] {
            let mut seen: Vec<usize> = (0..count)
                .flat_map(|i| shard(all.clone(), i, count))
                .map(|e| e.line)
                .collect();
            let sizes: Vec<usize> = (0..count)
                .map(|i| shard(all.clone(), i, count).len())
                .collect();
            seen.sort();
            assert_eq!(seen, all.iter().map(|e| e.line).collect::<Vec<_>>());
            assert!(
                sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1,
                "{sizes:?}"
            );
        }
    }

    #[test]
    fn completeness_checks_the_end_of_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let img = image::RgbImage::from_pixel(8, 8, image::Rgb([10, 20, 30]));
        for format in Format::ALL {
            let bytes = encode::encode(
                encode::Pixels::Rgb(&img),
                Encoding::new(format, None).unwrap(),
            )
            .unwrap();
            let p = dir.path().join(format!("x.{}", extension(format)));
            write_atomic(&p, &bytes).unwrap();
            assert!(is_complete(&p, format), "{format:?}");
            std::fs::write(&p, &bytes[..bytes.len() - 3]).unwrap();
            assert!(!is_complete(&p, format), "{format:?} truncated");
        }
        assert!(!is_complete(&dir.path().join("missing.png"), Format::Png));
        // No temporary files are left behind.
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
    }
}
