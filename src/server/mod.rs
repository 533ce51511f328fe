//! The HTTP render service (axum). Handlers stay thin: they parse the
//! request, then call [`render::execute`], which runs the library pipeline
//! on the blocking pool under a bounded render queue.

pub mod atoms;
pub mod auth;
pub mod cache;
pub mod config;
pub mod fetch;
pub mod handlers;
pub mod jobs;
pub mod metrics;
pub mod options;
pub mod problem;
pub mod queue;
pub mod render;
pub mod start;
pub mod web;

use std::sync::Arc;
use std::time::Instant;

use axum::Router;
use axum::extract::{DefaultBodyLimit, MatchedPath, Request, State};
use axum::http::HeaderValue;
use axum::middleware::{self, Next};
use axum::response::Response;
use axum::routing::get;
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::request_id::{
    MakeRequestId, PropagateRequestIdLayer, RequestId, SetRequestIdLayer,
};
use tower_http::trace::TraceLayer;

pub use config::Config;

use crate::models::Registry;

pub struct AppState {
    pub config: Config,
    pub models: Registry,
    pub fetcher: fetch::Fetcher,
    pub metrics: metrics::Metrics,
    pub queue: queue::Queue,
    pub cache: render::PngCache,
    pub structures: render::StructureCache,
    pub jobs: jobs::Jobs,
    /// `--api-keys-file`: when set, `/v1/*` needs one of these keys.
    pub api_keys: Option<auth::ApiKeys>,
}

pub type Shared = Arc<AppState>;

impl AppState {
    pub fn new(config: Config, models: Registry) -> Result<AppState, String> {
        let fetcher = fetch::Fetcher::new(config.fetch_config())?;
        let metrics = metrics::Metrics::new();
        for m in &models.models {
            let b = m.generator.backend;
            metrics
                .model_backend
                .with_label_values(&[m.entry.id.as_str(), b.ep_name(), b.precision_name()])
                .set(1);
        }
        let api_keys = match &config.api_keys_file {
            Some(path) => Some(auth::ApiKeys::load(path)?),
            None => None,
        };
        Ok(AppState {
            api_keys,
            queue: queue::Queue::new(config.workers(), config.queue),
            cache: render::PngCache::new(config.cache_bytes),
            structures: render::StructureCache::new(config.structure_cache_bytes),
            jobs: jobs::Jobs::new(config.job_limits()),
            fetcher,
            metrics,
            models,
            config,
        })
    }
}

/// Request ids: a process-wide counter, unique and cheap.
#[derive(Clone, Default)]
struct Counter(Arc<std::sync::atomic::AtomicU64>);

impl MakeRequestId for Counter {
    fn make_request_id<B>(&mut self, _: &axum::http::Request<B>) -> Option<RequestId> {
        let n = self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        HeaderValue::from_str(&format!("{n:x}"))
            .ok()
            .map(RequestId::new)
    }
}

async fn track(State(state): State<Shared>, req: Request, next: Next) -> Response {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map(|p| p.as_str().to_string())
        .unwrap_or_else(|| "unmatched".into());
    let t = Instant::now();
    let mut resp = next.run(req).await;
    // These answers come before (or instead of) reading the whole body:
    // the connection then closes, and says so, so that a client does not
    // send its next request on a connection that is being dropped.
    if matches!(resp.status().as_u16(), 401 | 403 | 408 | 413) {
        resp.headers_mut().insert(
            axum::http::header::CONNECTION,
            HeaderValue::from_static("close"),
        );
    }
    let m = &state.metrics;
    m.requests
        .with_label_values(&[route.as_str(), resp.status().as_str()])
        .inc();
    m.request_seconds
        .with_label_values(&[route.as_str()])
        .observe(t.elapsed().as_secs_f64());
    resp
}

pub fn router(state: Shared) -> Router {
    let cors = match &state.config.cors_origins {
        Some(list) if list.iter().any(|o| o == "*") => CorsLayer::permissive(),
        Some(list) => CorsLayer::new().allow_origin(AllowOrigin::list(
            list.iter().filter_map(|o| HeaderValue::from_str(o).ok()),
        )),
        None => CorsLayer::new(),
    };
    let x_request_id = axum::http::HeaderName::from_static("x-request-id");
    // The API; behind the key check when --api-keys-file is set.
    let mut api = Router::new()
        .route(
            "/v1/render",
            get(handlers::render_get).post(handlers::render_post),
        )
        .route("/v1/styles", get(handlers::styles))
        .route("/v1/atoms", get(atoms::get).post(atoms::post))
        .route(
            "/v1/animations",
            axum::routing::post(handlers::animation_post),
        )
        .route(
            "/v1/animations/{id}",
            get(handlers::animation_status).delete(handlers::animation_delete),
        )
        .route(
            "/v1/animations/{id}/result",
            get(handlers::animation_result),
        );
    // Probes, the spec and the page (which asks for a key itself) stay open;
    // metrics too unless --protect-metrics.
    let mut open = Router::new()
        .route("/", get(web::index))
        .route("/web/{name}", get(web::asset))
        .route("/healthz", get(handlers::healthz))
        .route("/readyz", get(handlers::readyz))
        .route("/openapi.yaml", get(handlers::openapi));
    if state.config.protect_metrics {
        api = api.route("/metrics", get(handlers::metrics));
    } else {
        open = open.route("/metrics", get(handlers::metrics));
    }
    let api = api.route_layer(middleware::from_fn_with_state(
        state.clone(),
        auth::require_key,
    ));
    api.merge(open)
        .fallback(handlers::not_found)
        .layer(middleware::from_fn_with_state(state.clone(), track))
        // Bodies are read by the handlers with their own limit so that an
        // oversized upload gets a problem+json 413.
        .layer(DefaultBodyLimit::disable())
        .layer(cors)
        .layer(PropagateRequestIdLayer::new(x_request_id.clone()))
        .layer(
            TraceLayer::new_for_http().make_span_with(|req: &axum::http::Request<_>| {
                let id = req
                    .headers()
                    .get("x-request-id")
                    .and_then(|v| v.to_str().ok())
                    .unwrap_or("-");
                tracing::info_span!("request", id, method = %req.method(), uri = %req.uri())
            }),
        )
        .layer(SetRequestIdLayer::new(x_request_id, Counter::default()))
        .with_state(state)
}

/// Serves until SIGTERM/SIGINT, then stops accepting, lets in-flight
/// requests finish and returns.
///
/// hyper-util's connection builder rather than `axum::serve`, for what a
/// service on a shared network needs and `axum::serve` cannot set: a
/// deadline for the request head (a client trickling header lines, as
/// slowloris does, is dropped instead of holding a connection forever) and
/// a bound on open connections.
pub async fn serve(state: Shared) -> std::io::Result<()> {
    use hyper_util::rt::{TokioExecutor, TokioIo, TokioTimer};
    use hyper_util::server::conn::auto::Builder;
    use hyper_util::server::graceful::GracefulShutdown;
    use tower::ServiceExt;

    let listener = tokio::net::TcpListener::bind(&state.config.bind).await?;
    tracing::info!(addr = %listener.local_addr()?, models = state.models.models.len(), ready = state.models.ready(), "listening");
    let mut builder = Builder::new(TokioExecutor::new());
    builder
        .http1()
        .timer(TokioTimer::new())
        .header_read_timeout(state.config.header_read_timeout());
    let connections = Arc::new(tokio::sync::Semaphore::new(state.config.max_connections));
    let app = router(state);
    let graceful = GracefulShutdown::new();
    let mut shutdown = std::pin::pin!(shutdown_signal());
    loop {
        // At the connection limit, wait for one to close before accepting.
        let permit = tokio::select! {
            p = connections.clone().acquire_owned() => p.map_err(std::io::Error::other)?,
            _ = &mut shutdown => break,
        };
        let (stream, addr) = tokio::select! {
            c = listener.accept() => match c {
                Ok(c) => c,
                Err(e) => {
                    // Out of file descriptors and the like: back off, keep serving.
                    tracing::warn!(error = %e, "accept failed");
                    tokio::time::sleep(std::time::Duration::from_millis(50)).await;
                    continue;
                }
            },
            _ = &mut shutdown => break,
        };
        // Client addresses: the per-client animation job limit.
        let svc = app
            .clone()
            .map_request(move |mut req: Request<hyper::body::Incoming>| {
                req.extensions_mut()
                    .insert(axum::extract::ConnectInfo(addr));
                req
            });
        let conn = builder.serve_connection_with_upgrades(
            TokioIo::new(stream),
            hyper_util::service::TowerToHyperService::new(svc),
        );
        let conn = graceful.watch(conn.into_owned());
        tokio::spawn(async move {
            if let Err(e) = conn.await {
                tracing::debug!(error = %e, client = %addr, "connection ended with an error");
            }
            drop(permit);
        });
    }
    drop(listener);
    graceful.shutdown().await;
    tracing::info!("shut down cleanly");
    Ok(())
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {},
        _ = term => {},
    }
    tracing::info!("shutdown signal: finishing in-flight requests");
}
