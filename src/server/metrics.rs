//! Prometheus metrics: requests by route and status, latency histograms
//! per route and per render stage, queue depth, cache hits, fetches, and
//! the execution provider and precision serving each model.

use prometheus::{
    Encoder, HistogramOpts, HistogramVec, IntCounter, IntCounterVec, IntGauge, IntGaugeVec, Opts,
    Registry, TextEncoder,
};

pub struct Metrics {
    registry: Registry,
    pub requests: IntCounterVec,
    pub request_seconds: HistogramVec,
    pub stage_seconds: HistogramVec,
    pub queue_depth: IntGauge,
    pub renders_in_flight: IntGauge,
    pub cache_hits: IntCounter,
    pub cache_misses: IntCounter,
    pub fetches: IntCounterVec,
    pub rejected: IntCounter,
    pub structure_cache: IntCounterVec,
    pub model_backend: IntGaugeVec,
    pub auth_failures: IntCounterVec,
}

const BUCKETS: &[f64] = &[
    0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0,
];

impl Metrics {
    pub fn new() -> Metrics {
        let registry = Registry::new_custom(Some("prot2prot".into()), None)
            .expect("static metric prefix is valid");
        let requests = IntCounterVec::new(
            Opts::new("http_requests_total", "HTTP requests by route and status"),
            &["route", "status"],
        )
        .expect("static metric definition");
        let request_seconds = HistogramVec::new(
            HistogramOpts::new("http_request_duration_seconds", "HTTP request latency")
                .buckets(BUCKETS.to_vec()),
            &["route"],
        )
        .expect("static metric definition");
        let stage_seconds = HistogramVec::new(
            HistogramOpts::new(
                "render_stage_duration_seconds",
                "Render time per stage (load, sketch, inference, colorize, encode)",
            )
            .buckets(BUCKETS.to_vec()),
            &["stage"],
        )
        .expect("static metric definition");
        let queue_depth = IntGauge::new("render_queue_depth", "Renders waiting for a worker")
            .expect("static metric definition");
        let renders_in_flight = IntGauge::new("renders_in_flight", "Renders running now")
            .expect("static metric definition");
        let cache_hits =
            IntCounter::new("png_cache_hits_total", "Renders served from the PNG cache")
                .expect("static metric definition");
        let cache_misses =
            IntCounter::new("png_cache_misses_total", "Renders not in the PNG cache")
                .expect("static metric definition");
        let fetches = IntCounterVec::new(
            Opts::new(
                "structure_fetches_total",
                "Structure look-ups by ID, by result",
            ),
            &["result"],
        )
        .expect("static metric definition");
        let rejected = IntCounter::new(
            "render_rejected_total",
            "Renders rejected because the queue was full or the deadline passed",
        )
        .expect("static metric definition");
        let structure_cache = IntCounterVec::new(
            Opts::new(
                "structure_cache_total",
                "Parsed-structure cache look-ups, by result (hit, miss)",
            ),
            &["result"],
        )
        .expect("static metric definition");
        let model_backend = IntGaugeVec::new(
            Opts::new(
                "model_backend_info",
                "1 for the execution provider and precision serving each model",
            ),
            &["model", "ep", "precision"],
        )
        .expect("static metric definition");
        let auth_failures = IntCounterVec::new(
            Opts::new(
                "auth_failures_total",
                "Requests refused by the API key check, by reason (missing, malformed, rejected)",
            ),
            &["reason"],
        )
        .expect("static metric definition");
        for c in [
            Box::new(requests.clone()) as Box<dyn prometheus::core::Collector>,
            Box::new(request_seconds.clone()),
            Box::new(stage_seconds.clone()),
            Box::new(queue_depth.clone()),
            Box::new(renders_in_flight.clone()),
            Box::new(cache_hits.clone()),
            Box::new(cache_misses.clone()),
            Box::new(fetches.clone()),
            Box::new(rejected.clone()),
            Box::new(structure_cache.clone()),
            Box::new(model_backend.clone()),
            Box::new(auth_failures.clone()),
        ] {
            registry.register(c).expect("metric names are unique");
        }
        Metrics {
            registry,
            requests,
            request_seconds,
            stage_seconds,
            queue_depth,
            renders_in_flight,
            cache_hits,
            cache_misses,
            fetches,
            rejected,
            structure_cache,
            model_backend,
            auth_failures,
        }
    }

    pub fn stage(&self, stage: &str, seconds: f64) {
        self.stage_seconds
            .with_label_values(&[stage])
            .observe(seconds);
    }

    pub fn render_text(&self) -> String {
        let mut buf = Vec::new();
        // Encoding into a Vec cannot fail for well-formed metrics.
        let _ = TextEncoder::new().encode(&self.registry.gather(), &mut buf);
        String::from_utf8(buf).unwrap_or_default()
    }
}

impl Default for Metrics {
    fn default() -> Self {
        Metrics::new()
    }
}
