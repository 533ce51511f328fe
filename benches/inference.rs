//! End-to-end render of 5IY4 (sketch + ONNX Runtime inference + PNG-ready
//! image) through `pipeline::render` with each model in a models directory,
//! at every size it serves. Default: the shipped `models/`; set
//! `PROT2PROT_BENCH_MODELS` to measure another directory (e.g. the test model
//! in `target/test-model`). Run: `cargo bench --bench inference` (needs the
//! ONNX Runtime library: `make setup`, `ORT_DYLIB_PATH`, as the Makefile sets).

use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use prot2prot::generator::SessionOptions;
use prot2prot::models::Registry;
use prot2prot::pipeline::{self, RenderRequest};
use prot2prot::structure::{Filters, LoadLimits, Structure};
use prot2prot::viewport::Viewport;

const EXAMPLE: &str = "../shared/structures/examples/5iy4.pdb";

fn bench(c: &mut Criterion) {
    let dir = std::env::var_os("PROT2PROT_BENCH_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("models"));
    let models = Registry::load(&dir, None, SessionOptions::default())
        .unwrap_or_else(|e| panic!("cannot load the models in {}: {e}", dir.display()));
    if let Some(r) = models.refused.first() {
        panic!("model {} refused: {}", r.id, r.error);
    }
    if models.models.is_empty() {
        eprintln!("no models in {}: nothing to measure", dir.display());
        return;
    }
    let s = Structure::from_path(
        EXAMPLE.as_ref(),
        &Filters::default(),
        &LoadLimits::default(),
    )
    .expect("the example structure loads");
    let fit = Viewport::parse(r#"{"fit": true}"#).unwrap();
    let mut group = c.benchmark_group("render_5iy4_fit");
    group.sample_size(10).warm_up_time(Duration::from_secs(1));
    for m in &models.models {
        for &size in &m.entry.sizes {
            let req = RenderRequest {
                style: &m.entry.style,
                size,
                viewport: fit,
                frame: 0,
                colorize: None,
            };
            group.bench_function(format!("{}_{size}", m.entry.id), |b| {
                b.iter(|| pipeline::render(&s, &models, &req).unwrap())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
