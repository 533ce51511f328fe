//! Animation frames through the pipelined renderer (`animation::render`:
//! the next frame is sketched during this one's inference) against the same
//! frames as separate stills (`pipeline::render` one after another): 5IY4
//! turntable, chalk, shipped models on the default backend. Run:
//! `cargo bench --bench animation` (needs `make setup`).

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use prot2prot::animation::{AnimationSpec, Kind, render};
use prot2prot::generator::SessionOptions;
use prot2prot::models::Registry;
use prot2prot::pipeline::{self, RenderRequest};
use prot2prot::structure::{Filters, LoadLimits, Structure};
use prot2prot::viewport::Viewport;

fn bench(c: &mut Criterion) {
    let models =
        Registry::load("models".as_ref(), &SessionOptions::default()).expect("models/ loads");
    models.warm_up().expect("warm-up runs");
    let s = Structure::from_path(
        "../shared/structures/examples/5iy4.pdb".as_ref(),
        &Filters::default(),
        &LoadLimits::default(),
    )
    .unwrap();
    let start = Viewport::parse(r#"{"fit": true}"#).unwrap();
    let mut group = c.benchmark_group("turntable_5iy4_chalk");
    group.sample_size(10).warm_up_time(Duration::from_secs(1));
    for (size, frames) in [(256, 24), (512, 24), (1024, 8)] {
        let spec = AnimationSpec {
            kind: Kind::Turntable,
            frames,
            ..AnimationSpec::default()
        };
        let plan = spec.plan(&s, &start).unwrap();
        let template = RenderRequest {
            style: "chalk",
            size,
            viewport: start,
            frame: 0,
            colorize: None,
            selections: Default::default(),
            background: Default::default(),
        };
        group.bench_function(format!("{frames}_frames_{size}_pipelined"), |b| {
            b.iter(|| render(&s, &models, &plan, &template, |_, _| {}).unwrap())
        });
        group.bench_function(format!("{frames}_frames_{size}_as_stills"), |b| {
            b.iter(|| {
                for p in &plan {
                    let req = RenderRequest {
                        viewport: p.viewport,
                        frame: p.model,
                        ..template.clone()
                    };
                    pipeline::render(&s, &models, &req).unwrap();
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
