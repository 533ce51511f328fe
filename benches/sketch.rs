//! Sketch benchmarks. Goals (render-core issue): 5IY4 at 1024² ≤ 5 ms;
//! one million atoms (tiled copies of 5IY4) at 1024² ≤ 150 ms.
//! Run: `cargo bench --bench sketch`.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use prot2prot::pipeline;
use prot2prot::scene::Scene;
use prot2prot::selection::{ColorBy, Selections};
use prot2prot::sketch::{self, Groups, Layers, SketchMode};
use prot2prot::structure::{Filters, Frame, LoadLimits, Structure};
use prot2prot::viewport::Viewport;

const EXAMPLE: &str = "../shared/structures/examples/5iy4.pdb";

fn example() -> Structure {
    Structure::from_path(
        EXAMPLE.as_ref(),
        &Filters::default(),
        &LoadLimits::default(),
    )
    .expect("the example structure loads")
}

/// `n` copies of the frame on a cubic grid, spaced by its extent.
fn tiled(frame: &Frame, n: usize) -> Structure {
    let (lo, hi) = frame.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let step = (hi - lo).max_element();
    let side = (n as f32).cbrt().ceil() as usize;
    let mut out = Frame {
        chain_ids: frame.chain_ids.clone(),
        ..Frame::default()
    };
    'outer: for i in 0..side {
        for j in 0..side {
            for k in 0..side {
                if out.len() >= n * frame.len() {
                    break 'outer;
                }
                let off = Vec3::new(i as f32, j as f32, k as f32) * step;
                out.positions
                    .extend(frame.positions.iter().map(|p| *p + off));
                out.elements.extend_from_slice(&frame.elements);
                out.chains.extend_from_slice(&frame.chains);
                out.residues.extend_from_slice(&frame.residues);
            }
        }
    }
    let mut s = example();
    s.frames = vec![out];
    s
}

fn bench(c: &mut Criterion) {
    let s = example();
    let fit = Viewport::parse(r#"{"fit": true}"#).unwrap();
    let v = Viewport::parse(r#"{"dist": 150}"#).unwrap();
    for (name, vp) in [("5iy4_1024_dist150", &v), ("5iy4_1024_fit", &fit)] {
        c.bench_function(name, |b| {
            b.iter(|| {
                pipeline::sketch(&s, 0, vp, 1024, SketchMode::Precise, &Layers::default()).unwrap()
            })
        });
    }
    let scene = Scene::build(&s.frames[0], &fit, 1024);
    c.bench_function("5iy4_1024_draw_only", |b| {
        b.iter(|| sketch::draw(&scene, SketchMode::Precise, &Layers::default()))
    });
    // p2p-surface-1 (depth-tested per pixel: a hidden atom is skipped only
    // where the pixels it covers have settled), fitted and in a close-up;
    // p2p-surface-2 (its blue on a square-root scale) fitted.
    let close = Scene::build(
        &s.frames[0],
        &Viewport::parse(r#"{"dist": 60}"#).unwrap(),
        1024,
    );
    for (name, sc) in [
        ("5iy4_1024_surface", &scene),
        ("5iy4_1024_dist60_surface", &close),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| sketch::draw(sc, SketchMode::Surface, &Layers::default()))
        });
    }
    c.bench_function("5iy4_1024_surface2", |b| {
        b.iter(|| sketch::draw(&scene, SketchMode::Surface2, &Layers::default()))
    });
    // p2p-surface-4 (the shipped models' sketch: surface-1 plus an ordered dither).
    for (name, sc) in [
        ("5iy4_1024_surface4", &scene),
        ("5iy4_1024_dist60_surface4", &close),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| sketch::draw(sc, SketchMode::Surface4, &Layers::default()))
        });
    }
    c.bench_function("5iy4_1024_dist60_surface3", |b| {
        b.iter(|| sketch::draw(&close, SketchMode::Surface3, &Layers::default()))
    });
    c.bench_function("5iy4_1024_dist60_draw_only", |b| {
        b.iter(|| sketch::draw(&close, SketchMode::Precise, &Layers::default()))
    });
    c.bench_function("5iy4_1024_with_simple", |b| {
        b.iter(|| sketch::draw(&scene, SketchMode::Precise, &Layers::simple()))
    });
    // The transparent background's coverage, and the simple sketch with
    // one mask per chain colour (`color_by: chain`: six chains).
    let coverage = Layers {
        coverage: true,
        ..Layers::default()
    };
    c.bench_function("5iy4_1024_with_coverage", |b| {
        b.iter(|| sketch::draw(&scene, SketchMode::Precise, &coverage))
    });
    let by_chain = Selections {
        color_by: Some((ColorBy::Chain, 0.5, 8.0)),
        colors: Vec::new(),
    }
    .resolve(&s.frames[0])
    .unwrap()
    .unwrap();
    let masks = Layers {
        groups: Some(Groups {
            of_atom: &by_chain.of_atom,
            count: by_chain.tints.len(),
        }),
        ..Layers::default()
    };
    c.bench_function("5iy4_1024_with_chain_masks", |b| {
        b.iter(|| sketch::draw(&scene, SketchMode::Precise, &masks))
    });

    let copies = 1_000_000usize.div_ceil(s.frames[0].len());
    let big = tiled(&s.frames[0], copies);
    let mut g = c.benchmark_group("million");
    g.sample_size(10);
    g.bench_function(format!("{}_atoms_1024_fit", big.frames[0].len()), |b| {
        b.iter(|| {
            pipeline::sketch(&big, 0, &fit, 1024, SketchMode::Precise, &Layers::default()).unwrap()
        })
    });
    g.bench_function(
        format!("{}_atoms_1024_fit_surface", big.frames[0].len()),
        |b| {
            b.iter(|| {
                pipeline::sketch(&big, 0, &fit, 1024, SketchMode::Surface, &Layers::default())
                    .unwrap()
            })
        },
    );
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
