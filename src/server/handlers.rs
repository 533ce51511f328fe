//! Thin HTTP handlers: parse, validate, delegate to `render::execute`.

use axum::Json;
use axum::body::{Body, Bytes};
use axum::extract::{FromRequest, Multipart, RawQuery, Request, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

use super::Shared;
use super::fetch::StructureId;
use super::jobs;
use super::options::{self, Query, RenderOptions};
use super::problem::Problem;
use super::render::{self, Source};

const OPENAPI: &str = include_str!("../../openapi.yaml");

/// `POST /v1/render`: multipart upload or JSON (ID or inline text).
pub async fn render_post(State(state): State<Shared>, req: Request) -> Response {
    let headers = req.headers().clone();
    match parse_post(&state, req).await {
        Ok((source, opts)) => match opts.validate(state.config.max_size) {
            Ok(job) => render::execute(state, source, job, &headers)
                .await
                .into_response(),
            Err(p) => p.into_response(),
        },
        Err(p) => p.into_response(),
    }
}

/// `GET /v1/render?pdb_id=…`: the same, for curl and browsers.
pub async fn render_get(
    State(state): State<Shared>,
    headers: HeaderMap,
    RawQuery(query): RawQuery,
) -> Response {
    let result = async {
        let q: Query = options::parse_query(query.as_deref())?;
        let (id, opts) = q.into_parts();
        let id = StructureId::parse(&id)?;
        let job = opts.validate(state.config.max_size)?;
        render::execute(state, Source::Id(id), job, &headers).await
    }
    .await;
    result.into_response()
}

async fn read_body(state: &Shared, body: Body) -> Result<Bytes, Problem> {
    let limit = state.config.max_body_bytes;
    let too_large = || {
        Problem::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            "body-too-large",
            "Request body too large",
            format!("the limit is {limit} bytes"),
        )
    };
    // A declared Content-Length over the limit is refused before any byte is read.
    if axum::body::HttpBody::size_hint(&body).lower() > limit as u64 {
        return Err(too_large());
    }
    // A deadline for the whole body: a client trickling it holds a
    // connection and a buffer, never a worker.
    let timeout = state.config.body_read_timeout();
    let read = tokio::time::timeout(timeout, axum::body::to_bytes(body, limit));
    let Ok(read) = read.await else {
        return Err(Problem::new(
            StatusCode::REQUEST_TIMEOUT,
            "body-timeout",
            "Request body too slow",
            format!(
                "the body did not arrive within {} ms; send it at once",
                timeout.as_millis()
            ),
        ));
    };
    read.map_err(|e| {
        if std::error::Error::source(&e).is_some_and(|s| s.is::<http_body_util::LengthLimitError>())
        {
            too_large()
        } else {
            Problem::bad_request(format!("cannot read the request body: {e}"))
        }
    })
}

/// The request's Content-Type, lower case ("" when absent).
fn content_type(req: &Request) -> String {
    req.headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// A multipart body's `structure` part (file name, bytes) and its optional
/// `options` part (JSON bytes).
async fn read_multipart(req: Request) -> Result<(String, Bytes, Option<Bytes>), Problem> {
    let mut mp = Multipart::from_request(req, &())
        .await
        .map_err(|e| Problem::bad_request(format!("multipart body: {e}")))?;
    let (mut structure, mut options) = (None, None);
    while let Some(field) = mp
        .next_field()
        .await
        .map_err(|e| Problem::bad_request(format!("multipart body: {e}")))?
    {
        let name = field.name().unwrap_or("").to_string();
        let file = field.file_name().map(str::to_string);
        let data = field
            .bytes()
            .await
            .map_err(|e| Problem::bad_request(format!("multipart part {name:?}: {e}")))?;
        match name.as_str() {
            "structure" => structure = Some((file.unwrap_or_else(|| "structure".into()), data)),
            "options" => options = Some(data),
            other => {
                return Err(Problem::bad_request(format!(
                    "unexpected multipart part {other:?}; expected `structure` and optional `options`"
                )));
            }
        }
    }
    let (name, bytes) =
        structure.ok_or_else(|| Problem::bad_request("multipart body has no `structure` part"))?;
    Ok((name, bytes, options))
}

pub(crate) async fn parse_post(
    state: &Shared,
    req: Request,
) -> Result<(Source, RenderOptions), Problem> {
    let ctype = content_type(&req);
    let (parts, body) = req.into_parts();
    let bytes = read_body(state, body).await?;
    if ctype.starts_with("application/json") {
        let (pdb_id, structure, options) = options::parse_json_request(&bytes)?;
        let source = match (pdb_id, structure) {
            (Some(id), None) => Source::Id(StructureId::parse(&id)?),
            (None, Some(text)) => Source::Upload {
                name: "structure".into(),
                bytes: Bytes::from(text),
            },
            _ => {
                return Err(Problem::bad_request(
                    "give exactly one of `pdb_id` or `structure` (inline PDB/mmCIF text)",
                ));
            }
        };
        return Ok((source, options));
    }
    if ctype.starts_with("multipart/form-data") {
        let (name, bytes, options) =
            read_multipart(Request::from_parts(parts, Body::from(bytes))).await?;
        let options = match options {
            Some(data) => options::parse_json(&data, "options part", Problem::invalid_options)?,
            None => RenderOptions::default(),
        };
        return Ok((Source::Upload { name, bytes }, options));
    }
    Err(Problem::new(
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
        "unsupported-media-type",
        "Unsupported media type",
        format!(
            "Content-Type {ctype:?}: send multipart/form-data (parts `structure`, `options`) or application/json"
        ),
    ))
}

/// `POST /v1/animations`: JSON body (`pdb_id` or inline `structure`, the
/// render options, `animation`, `format`, `fps`), or multipart (a
/// `structure` file part and those options as an `options` part) → 202 +
/// Location.
pub async fn animation_post(
    State(state): State<Shared>,
    axum::extract::ConnectInfo(addr): axum::extract::ConnectInfo<std::net::SocketAddr>,
    req: Request,
) -> Response {
    let result = async {
        let ctype = content_type(&req);
        // The error names the field (e.g. `animation.kind`).
        let parse = |data: &[u8], what: &str| -> Result<jobs::AnimationRequest, Problem> {
            options::parse_json(data, what, Problem::invalid_options)
        };
        let (source, r) = if ctype.starts_with("multipart/form-data") {
            let (parts, body) = req.into_parts();
            let bytes = read_body(&state, body).await?;
            let (name, bytes, options) = read_multipart(Request::from_parts(parts, Body::from(bytes))).await?;
            let r = parse(options.as_deref().unwrap_or(b"{}"), "options part")?;
            if r.pdb_id.is_some() || r.structure.is_some() {
                return Err(Problem::bad_request(
                    "the `structure` part is the structure: no `pdb_id` or `structure` in `options`",
                ));
            }
            (Source::Upload { name, bytes }, r)
        } else if ctype.starts_with("application/json") {
            let bytes = read_body(&state, req.into_body()).await?;
            let r = parse(&bytes, "JSON body")?;
            let source = match (&r.pdb_id, &r.structure) {
                (Some(id), None) => Source::Id(StructureId::parse(id)?),
                (None, Some(text)) => Source::Upload {
                    name: "structure".into(),
                    bytes: Bytes::from(text.clone()),
                },
                _ => {
                    return Err(Problem::bad_request(
                        "give exactly one of `pdb_id` or `structure` (inline PDB/mmCIF text)",
                    ));
                }
            };
            (source, r)
        } else {
            return Err(Problem::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported-media-type",
                "Unsupported media type",
                format!(
                    "Content-Type {ctype:?}: send application/json, or multipart/form-data (parts `structure`, `options`)"
                ),
            ));
        };
        let job = jobs::submit(&state, addr.ip(), source, r)?;
        let location = format!("/v1/animations/{}", job.id);
        let mut resp = (StatusCode::ACCEPTED, Json(job.status())).into_response();
        if let Ok(v) = HeaderValue::from_str(&location) {
            resp.headers_mut().insert(header::LOCATION, v);
        }
        Ok(resp)
    }
    .await;
    result.into_response()
}

/// `GET /v1/animations/{id}`: state and progress.
pub async fn animation_status(
    State(state): State<Shared>,
    axum::extract::Path(id): axum::extract::Path<String>,
) -> Response {
    match state.jobs.get(&id) {
        Ok(job) => Json(job.status()).into_response(),
        Err(p) => p.into_response(),
    }
}

/// `GET /v1/animations/{id}/result`: the finished file.
pub async fn animation_result(
    State(state): State<Shared>,
    axum::extract::Path(id): axum::extract::Path<String>,
) -> Response {
    let result = state.jobs.get(&id).and_then(|job| job.result());
    match result {
        Ok((bytes, media_type, ext)) => {
            let mut r = (StatusCode::OK, bytes).into_response();
            r.headers_mut()
                .insert(header::CONTENT_TYPE, HeaderValue::from_static(media_type));
            if let Ok(v) =
                HeaderValue::from_str(&format!("attachment; filename=\"prot2prot-{id}.{ext}\""))
            {
                r.headers_mut().insert(header::CONTENT_DISPOSITION, v);
            }
            r
        }
        Err(p) => p.into_response(),
    }
}

/// `DELETE /v1/animations/{id}`: cancel and forget.
pub async fn animation_delete(
    State(state): State<Shared>,
    axum::extract::Path(id): axum::extract::Path<String>,
) -> Response {
    match state.jobs.delete(&id) {
        Ok(()) => StatusCode::NO_CONTENT.into_response(),
        Err(p) => p.into_response(),
    }
}

#[derive(Serialize)]
struct StyleInfo {
    style: String,
    display_name: String,
    description: String,
    /// Every size served, up to --max-size: the models' own and the scaled ones.
    sizes: Vec<u32>,
    /// The sizes served by running the largest model above its own sizes,
    /// admitted by the quality measured there (`ssim_by_size`).
    scaled_sizes: Vec<u32>,
    /// SSIM against the teacher renders on held-out structures, by size.
    ssim_by_size: std::collections::BTreeMap<u32, f64>,
    models: Vec<ModelInfo>,
}

#[derive(Serialize)]
struct ModelInfo {
    id: String,
    sizes: Vec<u32>,
    /// The execution provider and precision serving it.
    backend: crate::generator::Backend,
    sketch_version: String,
    sha256: String,
    /// The external data file's, for a graph whose weights are outside it.
    #[serde(skip_serializing_if = "Option::is_none")]
    weights_sha256: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    scaling: Option<crate::models::Scaling>,
    quality: serde_json::Value,
}

/// `GET /v1/styles`: styles, sizes and looks from the manifest.
pub async fn styles(State(state): State<Shared>) -> Json<serde_json::Value> {
    let mut out: Vec<StyleInfo> = Vec::new();
    for m in &state.models.models {
        let e = &m.entry;
        let info = ModelInfo {
            id: e.id.clone(),
            sizes: e.sizes.clone(),
            backend: m.generator.backend,
            sketch_version: e.sketch_version.clone(),
            sha256: e.sha256.clone(),
            weights_sha256: e.external_data.as_ref().map(|x| x.sha256.clone()),
            scaling: e.scaling.clone(),
            quality: e.quality.clone(),
        };
        let style = match out.iter_mut().position(|s| s.style == e.style) {
            Some(i) => &mut out[i],
            None => {
                out.push(StyleInfo {
                    style: e.style.clone(),
                    display_name: e.display_name.clone(),
                    description: e.description.clone(),
                    sizes: Vec::new(),
                    scaled_sizes: Vec::new(),
                    ssim_by_size: Default::default(),
                    models: Vec::new(),
                });
                out.last_mut().expect("just pushed")
            }
        };
        style.sizes.extend(&e.sizes);
        style.ssim_by_size.extend(e.measured_ssim());
        style
            .scaled_sizes
            .extend(e.scaled_sizes(state.config.max_size));
        style.models.push(info);
    }
    for s in &mut out {
        s.sizes.retain(|&n| n <= state.config.max_size);
        s.sizes.extend(&s.scaled_sizes);
        s.sizes.sort_unstable();
        s.sizes.dedup();
    }
    Json(serde_json::json!({
        "styles": out,
        "colorize": {
            "color": "hex #RRGGBB or #RGB",
            "color_strength": {"min": 0.0, "max": 1.0, "default": crate::colorize::DEFAULT_STRENGTH},
            "color_blend": {"min": 0.0, "max": crate::colorize::MAX_BLEND, "default": crate::colorize::DEFAULT_BLEND},
            "color_by": {"chain": crate::selection::CHAIN_PALETTE.map(|c| format!("#{}", hex::encode(c)))},
            "colors_max_entries": crate::selection::MAX_ENTRIES,
        },
    }))
}

pub async fn healthz() -> Json<serde_json::Value> {
    Json(serde_json::json!({"status": "ok"}))
}

/// `GET /readyz`: 200 once every listed model loaded and passed its
/// in-process reference check.
pub async fn readyz(State(state): State<Shared>) -> Response {
    let models: Vec<_> = state
        .models
        .models
        .iter()
        .map(|m| {
            serde_json::json!({
                "id": m.entry.id,
                "ep": m.generator.backend.ep,
                "precision": m.generator.backend.precision,
                "reference": m.reference,
                "fallbacks": m.fallbacks,
            })
        })
        .collect();
    if state.models.ready() {
        // Serving, but something an operator should fix: said here, not hidden in logs.
        let degraded: Vec<String> = state.fetcher.cache_problem().into_iter().collect();
        return Json(serde_json::json!({
            "ready": true,
            "models": models,
            "openvino_unavailable": state.models.plugin_error,
            "degraded": degraded,
        }))
        .into_response();
    }
    let detail = if state.models.models.is_empty() && state.models.refused.is_empty() {
        format!("no models are installed in {}", state.models.dir.display())
    } else {
        state
            .models
            .refused
            .iter()
            .map(|r| format!("{}: {}", r.id, r.error))
            .collect::<Vec<_>>()
            .join("; ")
    };
    Problem::new(
        StatusCode::SERVICE_UNAVAILABLE,
        "not-ready",
        "Not ready",
        detail,
    )
    .retry_after(10)
    .into_response()
}

pub async fn metrics(State(state): State<Shared>) -> Response {
    let mut r = state.metrics.render_text().into_response();
    r.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/plain; version=0.0.4; charset=utf-8"),
    );
    r
}

pub async fn openapi() -> Response {
    let mut r = OPENAPI.into_response();
    r.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/yaml"),
    );
    r
}

pub async fn not_found(req: Request) -> Problem {
    Problem::new(
        StatusCode::NOT_FOUND,
        "not-found",
        "No such endpoint",
        format!(
            "{} {} is not an endpoint; see /openapi.yaml",
            req.method(),
            req.uri().path()
        ),
    )
}
