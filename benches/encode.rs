//! PNG encoding of real renders (chalk, 5IY4 fitted, 512² and 1024²): time
//! per setting beside the file size it gives, to choose `encode::png`'s
//! settings. Run: `cargo bench --bench encode` (needs `make setup`).

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use image::ImageEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use prot2prot::generator::SessionOptions;
use prot2prot::models::Registry;
use prot2prot::pipeline::{self, RenderRequest};
use prot2prot::structure::{Filters, LoadLimits, Structure};
use prot2prot::viewport::Viewport;

fn encode(img: &image::RgbImage, c: CompressionType, f: FilterType) -> Vec<u8> {
    let mut out = Vec::new();
    PngEncoder::new_with_quality(&mut out, c, f)
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgb8,
        )
        .unwrap();
    out
}

fn bench(c: &mut Criterion) {
    let models =
        Registry::load("models".as_ref(), &SessionOptions::default()).expect("models/ loads");
    let s = Structure::from_path(
        "../shared/structures/examples/5iy4.pdb".as_ref(),
        &Filters::default(),
        &LoadLimits::default(),
    )
    .unwrap();
    let settings = [
        ("fast-adaptive", CompressionType::Fast, FilterType::Adaptive),
        ("fast-sub", CompressionType::Fast, FilterType::Sub),
        ("fast-up", CompressionType::Fast, FilterType::Up),
        ("fast-paeth", CompressionType::Fast, FilterType::Paeth),
        ("fast-none", CompressionType::Fast, FilterType::NoFilter),
        (
            "default-adaptive",
            CompressionType::Default,
            FilterType::Adaptive,
        ),
        (
            "level1-adaptive",
            CompressionType::Level(1),
            FilterType::Adaptive,
        ),
        (
            "uncompressed",
            CompressionType::Uncompressed,
            FilterType::NoFilter,
        ),
    ];
    let mut group = c.benchmark_group("png");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500));
    for size in [512, 1024] {
        let req = RenderRequest {
            style: "chalk",
            size,
            viewport: Viewport::parse(r#"{"fit": true}"#).unwrap(),
            frame: 0,
            colorize: None,
        };
        let img = pipeline::render(&s, &models, &req).unwrap().image;
        for (name, comp, filter) in settings {
            let bytes = encode(&img, comp, filter).len();
            eprintln!("png {name} {size}²: {:.0} KiB", bytes as f64 / 1024.0);
            group.bench_function(format!("{name}_{size}"), |b| {
                b.iter(|| encode(&img, comp, filter))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
