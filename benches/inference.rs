//! End-to-end render of 5IY4 (sketch + ONNX Runtime inference + PNG-ready
//! image) through `pipeline::render` with each model in a models directory,
//! at every size it serves, on each backend: the CPU EP (f32) and the
//! OpenVINO plugin EP in f32 and bf16. Default: the shipped `models/`; set
//! `PROT2PROT_BENCH_MODELS` to measure another directory and
//! `PROT2PROT_BENCH_BACKENDS` (e.g. `cpu-f32,openvino-bf16`) to choose.
//! Run: `cargo bench --bench inference` (needs `make setup`: ONNX Runtime and
//! the plugin; `ORT_DYLIB_PATH`, as the Makefile sets).

use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use prot2prot::generator::{EpChoice, PrecisionChoice, SessionOptions};
use prot2prot::models::{Registry, SizeFit};
use prot2prot::pipeline::{self, RenderRequest};
use prot2prot::structure::{Filters, LoadLimits, Structure};
use prot2prot::viewport::Viewport;

const EXAMPLE: &str = "../shared/structures/examples/5iy4.pdb";

fn bench(c: &mut Criterion) {
    let dir = std::env::var_os("PROT2PROT_BENCH_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("models"));
    let backends = std::env::var("PROT2PROT_BENCH_BACKENDS")
        .unwrap_or_else(|_| "cpu-f32,openvino-f32,openvino-bf16".into());
    let s = Structure::from_path(
        EXAMPLE.as_ref(),
        &Filters::default(),
        &LoadLimits::default(),
    )
    .expect("the example structure loads");
    let fit = Viewport::parse(r#"{"fit": true}"#).unwrap();
    for backend in backends.split(',') {
        let (ep, precision) = match backend {
            "cpu-f32" => (EpChoice::Cpu, PrecisionChoice::F32),
            "openvino-f32" => (EpChoice::Openvino, PrecisionChoice::F32),
            "openvino-bf16" => (EpChoice::Openvino, PrecisionChoice::Bf16),
            other => panic!("unknown backend {other:?} in PROT2PROT_BENCH_BACKENDS"),
        };
        let opts = SessionOptions {
            ep,
            precision,
            ..SessionOptions::default()
        };
        let models = Registry::load(&dir, &opts)
            .unwrap_or_else(|e| panic!("cannot load the models in {}: {e}", dir.display()));
        if let Some(r) = models.refused.first() {
            panic!("model {} refused on {backend}: {}", r.id, r.error);
        }
        if models.models.is_empty() {
            eprintln!("no models in {}: nothing to measure", dir.display());
            return;
        }
        models.warm_up().expect("warm-up runs");
        let mut group = c.benchmark_group(format!("render_5iy4_fit/{backend}"));
        group.sample_size(10).warm_up_time(Duration::from_secs(1));
        for m in &models.models {
            // The listed sizes, and 256² where it is served scaled (the 512² render downscaled).
            let scaled = matches!(m.entry.fits(256), SizeFit::Scaled { .. });
            let sizes = scaled
                .then_some(256)
                .into_iter()
                .chain(m.entry.sizes.iter().copied());
            for size in sizes {
                let req = RenderRequest {
                    style: &m.entry.style,
                    size,
                    viewport: fit,
                    frame: 0,
                    colorize: None,
                    selections: Default::default(),
                    background: Default::default(),
                };
                group.bench_function(format!("{}_{size}", m.entry.id), |b| {
                    b.iter(|| pipeline::render(&s, &models, &req).unwrap())
                });
            }
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
