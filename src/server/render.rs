//! Request execution: structure bytes + validated options → an image (PNG,
//! WebP or JPEG), through the image cache, a bounded render queue and the
//! blocking thread pool.

use std::sync::Arc;
use std::time::Instant;

use axum::body::Bytes;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use sha2::{Digest, Sha256};

use super::Shared;
use super::cache::{BoundedLru, Weigh};
use super::fetch::{Origin, StructureId};
use super::options::{Job, Output};
use super::problem::Problem;
use super::queue::Rejected;
use crate::encode::{self, Encoding, Pixels};
use crate::pipeline::{self, RenderRequest};
use crate::sketch::{Layers, SketchMode};
use crate::structure::{LoadLimits, Structure};

/// Where the structure of a request comes from.
pub enum Source {
    Upload { name: String, bytes: Bytes },
    Id(StructureId),
}

/// A finished render, as cached and served.
#[derive(Clone)]
pub struct Finished {
    /// The encoded image.
    pub image: Bytes,
    pub media_type: &'static str,
    pub model_id: String,
    pub atoms_drawn: usize,
    pub atoms_off_canvas: usize,
    pub viewport: String,
    pub render_ms: f64,
}

impl Weigh for Finished {
    fn bytes(&self) -> usize {
        self.image.len()
    }
}

/// Finished images by request key (which covers format and quality).
pub type PngCache = BoundedLru<Finished>;
/// Parsed structures by (content, name, filters).
pub type StructureCache = BoundedLru<Arc<Structure>>;

fn etag_of(key: &[u8; 32]) -> String {
    format!("\"{}\"", hex::encode(&key[..16]))
}

fn matches_etag(headers: &HeaderMap, etag: &str) -> bool {
    headers
        .get_all(header::IF_NONE_MATCH)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .map(str::trim)
        .any(|t| t == "*" || t == etag || t.strip_prefix("W/") == Some(etag))
}

fn respond(f: &Finished, etag: &str, hit: bool) -> Response {
    let mut r = (StatusCode::OK, f.image.clone()).into_response();
    let h = r.headers_mut();
    let put = |h: &mut HeaderMap, k: &'static str, v: String| {
        if let Ok(v) = HeaderValue::from_str(&v) {
            h.insert(k, v);
        }
    };
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(f.media_type));
    // The format may come from Accept.
    h.insert(header::VARY, HeaderValue::from_static("accept"));
    put(h, "etag", etag.to_string());
    put(h, "cache-control", "public, max-age=3600".into());
    put(h, "x-render-time-ms", format!("{:.1}", f.render_ms));
    put(h, "x-atom-count", f.atoms_drawn.to_string());
    put(h, "x-atoms-off-canvas", f.atoms_off_canvas.to_string());
    put(h, "x-model-id", f.model_id.clone());
    put(h, "x-viewport", f.viewport.clone());
    put(h, "x-cache", if hit { "hit" } else { "miss" }.into());
    r
}

/// Runs one render request end to end.
pub async fn execute(
    state: Shared,
    source: Source,
    job: Job,
    headers: &HeaderMap,
) -> Result<Response, Problem> {
    let t0 = Instant::now();
    let deadline = t0 + state.config.deadline();
    let accept = headers
        .get(header::ACCEPT)
        .map(|v| v.to_str().unwrap_or("\u{fffd}"));
    let encoding = job.encoding(accept)?;
    // Fail fast on options that no model can serve, before any fetch.
    let (model_id, model_sha, mode) = match job.output {
        Output::Render => {
            let m = state.models.find(&job.style, job.size)?;
            (m.entry.id.clone(), m.entry.identity(), m.sketch_mode)
        }
        Output::Sketch => match state.models.find(&job.style, job.size) {
            Ok(m) => (
                "sketch".to_string(),
                m.entry.sketch_version.clone(),
                m.sketch_mode,
            ),
            Err(_) => (
                "sketch".to_string(),
                SketchMode::Precise.version().to_string(),
                SketchMode::Precise,
            ),
        },
    };
    let (name, bytes) = structure_bytes(&state, source).await?;
    let content: [u8; 32] = Sha256::digest(&bytes).into();
    let mut h = Sha256::new();
    h.update(content);
    h.update(job.canonical().as_bytes());
    h.update(
        serde_json::to_string(&encoding)
            .unwrap_or_default()
            .as_bytes(),
    );
    h.update(model_sha.as_bytes());
    let key: [u8; 32] = h.finalize().into();
    let etag = etag_of(&key);
    if matches_etag(headers, &etag) {
        let mut r = StatusCode::NOT_MODIFIED.into_response();
        if let Ok(v) = HeaderValue::from_str(&etag) {
            r.headers_mut().insert(header::ETAG, v);
        }
        r.headers_mut()
            .insert(header::VARY, HeaderValue::from_static("accept"));
        return Ok(r);
    }
    if let Some(f) = state.cache.get(&key) {
        state.metrics.cache_hits.inc();
        return Ok(respond(&f, &etag, true));
    }
    state.metrics.cache_misses.inc();

    let too_late = || {
        state.metrics.rejected.inc();
        Problem::deadline(state.config.deadline_ms)
    };
    let permit = match tokio::time::timeout_at(
        deadline.into(),
        state.queue.acquire(&state.metrics.queue_depth),
    )
    .await
    {
        Ok(Ok(p)) => p,
        Ok(Err(r)) => {
            state.metrics.rejected.inc();
            return Err(match r {
                Rejected::Full { waiting } => Problem::new(
                    StatusCode::SERVICE_UNAVAILABLE,
                    "queue-full",
                    "Render queue is full",
                    format!("{waiting} renders are already waiting; retry shortly"),
                )
                .retry_after(1),
                Rejected::Closed => Problem::new(
                    StatusCode::SERVICE_UNAVAILABLE,
                    "shutting-down",
                    "Service is shutting down",
                    "retry on another instance",
                )
                .retry_after(5),
            });
        }
        Err(_) => return Err(too_late()),
    };
    let st = state.clone();
    let task = tokio::task::spawn_blocking(move || {
        // The permit lives as long as the work, even if the client gave up.
        let _permit = permit;
        st.metrics.renders_in_flight.inc();
        let out = run_blocking(&st, &name, &bytes, content, &job, encoding, mode, &model_id);
        st.metrics.renders_in_flight.dec();
        out
    });
    let finished = match tokio::time::timeout_at(deadline.into(), task).await {
        Ok(Ok(r)) => r?,
        Ok(Err(join)) => return Err(Problem::internal(format!("render task failed: {join}"))),
        Err(_) => return Err(too_late()),
    };
    let finished = Finished {
        render_ms: t0.elapsed().as_secs_f64() * 1e3,
        ..finished
    };
    state.cache.put(key, finished.clone());
    Ok(respond(&finished, &etag, false))
}

/// The parsed structure, from the cache when this content, name and
/// filters were parsed before.
/// The structure's name and bytes: the upload, or the file fetched by ID
/// (disk cache, then the mirror).
pub async fn structure_bytes(state: &Shared, source: Source) -> Result<(String, Bytes), Problem> {
    match source {
        Source::Upload { name, bytes } => Ok((name, bytes)),
        Source::Id(id) => {
            let r = state.fetcher.get(&id).await;
            let label = match &r {
                Ok((_, Origin::Cache)) => "cache",
                Ok((_, Origin::Mirror)) => "mirror",
                Err(p) if p.status == StatusCode::NOT_FOUND => "not_found",
                Err(_) => "error",
            };
            state.metrics.fetches.with_label_values(&[label]).inc();
            Ok((id.as_str().to_string(), r?.0))
        }
    }
}

pub fn load_structure(
    st: &Shared,
    name: &str,
    bytes: &[u8],
    content: [u8; 32],
    job: &Job,
) -> Result<Arc<Structure>, Problem> {
    let mut h = Sha256::new();
    h.update(content);
    h.update(name.as_bytes());
    h.update([0]);
    h.update(format!("{:?}", job.filters).as_bytes());
    let key: [u8; 32] = h.finalize().into();
    if let Some(s) = st.structures.get(&key) {
        st.metrics.structure_cache.with_label_values(&["hit"]).inc();
        return Ok(s);
    }
    st.metrics
        .structure_cache
        .with_label_values(&["miss"])
        .inc();
    let limits = LoadLimits {
        max_bytes: st.config.max_structure_bytes,
        max_atoms: st.config.max_atoms,
        max_frames: st.config.max_frames,
    };
    let t = Instant::now();
    let s = Arc::new(Structure::from_bytes(bytes, name, &job.filters, &limits)?);
    st.metrics.stage("load", t.elapsed().as_secs_f64());
    st.structures.put(key, s.clone());
    Ok(s)
}

#[allow(clippy::too_many_arguments)]
fn run_blocking(
    st: &Shared,
    name: &str,
    bytes: &[u8],
    content: [u8; 32],
    job: &Job,
    encoding: Encoding,
    mode: SketchMode,
    model_id: &str,
) -> Result<Finished, Problem> {
    let structure = load_structure(st, name, bytes, content, job)?;
    let (image, scene) = match job.output {
        Output::Render => {
            let req = RenderRequest {
                style: &job.style,
                size: job.size,
                viewport: job.viewport,
                frame: job.frame,
                colorize: job.colorize,
                selections: job.selections.clone(),
                background: job.background,
            };
            let out = pipeline::render(&structure, &st.models, &req)?;
            st.metrics.stage("sketch", out.timings.sketch);
            st.metrics.stage("inference", out.timings.inference);
            if job.colorize.is_some() || !job.selections.is_empty() {
                st.metrics.stage("colorize", out.timings.colorize);
            }
            let t = Instant::now();
            let image = encode::encode(out.pixels(), encoding)?;
            st.metrics.stage("encode", t.elapsed().as_secs_f64());
            (image, out.sketched.scene)
        }
        Output::Sketch => {
            let t = Instant::now();
            let layers = Layers::default();
            let s = pipeline::sketch(
                &structure,
                job.frame,
                &job.viewport,
                job.size,
                mode,
                &layers,
            )?;
            st.metrics.stage("sketch", t.elapsed().as_secs_f64());
            let t = Instant::now();
            let image = encode::encode(Pixels::Rgb(&s.sketch.full), encoding)?;
            st.metrics.stage("encode", t.elapsed().as_secs_f64());
            (image, s.scene)
        }
    };
    Ok(Finished {
        image: Bytes::from(image),
        media_type: encoding.format.media_type(),
        model_id: model_id.to_string(),
        atoms_drawn: scene.atoms.len(),
        atoms_off_canvas: scene.atoms_off_canvas,
        viewport: scene.viewport.to_json(),
        render_ms: 0.0,
    })
}
