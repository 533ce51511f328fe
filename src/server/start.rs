//! Service start-up: logging, the model registry on the chosen execution
//! provider (reported model by model), warm-up, then serving until a
//! signal. `prot2prot serve` is this.

use super::{AppState, Config};
use crate::models::Registry;

/// Why the service did not start (the CLI maps these to exit codes 4 and 1).
#[derive(Debug)]
pub enum StartError {
    /// Models or the runtime cannot be had as configured.
    Model(String),
    Other(String),
}

pub fn run(config: Config) -> Result<(), StartError> {
    use super::config::LogFormat;
    let filter = tracing_subscriber::EnvFilter::try_from_env("PROT2PROT_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt().with_env_filter(filter);
    match config.log_format {
        LogFormat::Json => builder.json().init(),
        LogFormat::Text => builder.init(),
    }
    // A service without usable models still starts (and says so on
    // /readyz) so that operators can see why; a forced EP or precision that
    // cannot be had is a start-up error.
    // A session per worker and model file: renders of one file (every style
    // of a shared generator) run side by side.
    let session = crate::generator::SessionOptions {
        intra_threads: config.threads(),
        sessions_per_file: config.workers(),
        ..config.model.session.clone()
    };
    tracing::info!(
        workers = config.workers(),
        threads = session.intra_threads,
        sessions_per_file = session.sessions_per_file,
        "render workers"
    );
    let registry = match Registry::load(&config.model.models, &session) {
        Ok(r) => r,
        Err(e @ crate::error::ModelError::Backend(_)) => {
            return Err(StartError::Model(e.to_string()));
        }
        Err(e) => {
            tracing::error!(error = %e, "no models loaded");
            Registry {
                dir: config.model.models.clone(),
                models: Vec::new(),
                refused: vec![crate::models::Refused {
                    id: "manifest".into(),
                    error: e,
                }],
                plugin_error: None,
                manifest_styles: Vec::new(),
            }
        }
    };
    if let Some(e) = &registry.plugin_error {
        tracing::warn!(error = %e, "OpenVINO EP unavailable: serving on the CPU EP");
    }
    for m in &registry.models {
        tracing::info!(model = %m.entry.id, backend = %m.reference.backend, check = %m.reference.summary(), "model loaded");
        for f in &m.fallbacks {
            tracing::warn!(model = %m.entry.id, passed_over = %f, "model falls back");
        }
    }
    for r in &registry.refused {
        tracing::error!(model = %r.id, error = %r.error, "model refused");
    }
    if config.model.session.ep == crate::generator::EpChoice::Openvino
        && !registry.refused.is_empty()
    {
        return Err(StartError::Model(format!(
            "--ep openvino: {} model(s) cannot be served on OpenVINO: {}",
            registry.refused.len(),
            registry
                .refused
                .iter()
                .map(|r| format!("{}: {}", r.id, r.error))
                .collect::<Vec<_>>()
                .join("; ")
        )));
    }
    if registry.models.is_empty() && registry.refused.is_empty() {
        tracing::warn!(dir = %config.model.models.display(), "no product models installed; /readyz reports not ready");
    }
    // Warm before listening: /readyz answers only once every served size ran.
    match registry.warm_up() {
        Ok(runs) => {
            for (model, size, s) in runs {
                tracing::info!(model = %model, size, ms = format!("{:.0}", s * 1e3), "warmed up");
            }
        }
        Err(e) => return Err(StartError::Model(format!("warm-up inference failed: {e}"))),
    }
    let state = AppState::new(config, registry).map_err(StartError::Other)?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| StartError::Other(e.to_string()))?;
    rt.block_on(super::serve(std::sync::Arc::new(state)))
        .map_err(|e| StartError::Other(format!("server: {e}")))
}
