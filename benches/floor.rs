//! chalk_shadow's computed floor shadow (src/floor.rs), beside the
//! generator it is added to (~230 ms at 512², ~830 ms at 1024² on the ORT
//! CPU path). Run: `cargo bench --bench floor`.

use criterion::{Criterion, criterion_group, criterion_main};
use prot2prot::floor;
use prot2prot::scene::Scene;
use prot2prot::structure::{Filters, LoadLimits, Structure};
use prot2prot::viewport::Viewport;

const EXAMPLE: &str = "../shared/structures/examples/5iy4.pdb";

fn bench(c: &mut Criterion) {
    let s = Structure::from_path(
        EXAMPLE.as_ref(),
        &Filters::default(),
        &LoadLimits::default(),
    )
    .expect("the example structure loads");
    let mut g = c.benchmark_group("floor");
    g.sample_size(20);
    for (name, vp, size) in [
        ("5iy4_512_dist150", r#"{"dist": 150}"#, 512),
        ("5iy4_1024_dist150", r#"{"dist": 150}"#, 1024),
        ("5iy4_1024_dist60", r#"{"dist": 60}"#, 1024),
    ] {
        let scene = Scene::build(&s.frames[0], &Viewport::parse(vp).unwrap(), size);
        g.bench_function(name, |b| b.iter(|| floor::floor(&scene)));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
