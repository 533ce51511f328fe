//! Encoding of real renders (chalk, 5IY4 fitted, 512² and 1024²): time
//! per setting beside the file size it gives. `png` chose `encode::png`'s
//! settings; `formats` compares the output formats (PNG, lossless WebP,
//! JPEG at two qualities; PNG and WebP with alpha, from a transparent
//! render); `scaling` the resize that serves sizes above 1024². Run:
//! `cargo bench --bench encode` (needs `make setup`).

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use image::ImageEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use prot2prot::alpha::Background;
use prot2prot::encode::{self, Encoding, Format, Pixels};
use prot2prot::generator::SessionOptions;
use prot2prot::models::Registry;
use prot2prot::pipeline::{self, RenderRequest};
use prot2prot::structure::{Filters, LoadLimits, Structure};
use prot2prot::viewport::Viewport;

fn png_with(img: &image::RgbImage, c: CompressionType, f: FilterType) -> Vec<u8> {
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

fn example() -> Structure {
    Structure::from_path(
        "../shared/structures/examples/5iy4.pdb".as_ref(),
        &Filters::default(),
        &LoadLimits::default(),
    )
    .unwrap()
}

fn request(size: u32, background: Background) -> RenderRequest<'static> {
    RenderRequest {
        style: "chalk",
        size,
        viewport: Viewport::parse(r#"{"fit": true}"#).unwrap(),
        frame: 0,
        colorize: None,
        selections: Default::default(),
        background,
    }
}

fn bench(c: &mut Criterion) {
    let models =
        Registry::load("models".as_ref(), &SessionOptions::default()).expect("models/ loads");
    let s = example();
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
        let img = pipeline::render(&s, &models, &request(size, Background::White))
            .unwrap()
            .image;
        for (name, comp, filter) in settings {
            let bytes = png_with(&img, comp, filter).len();
            eprintln!("png {name} {size}²: {:.0} KiB", bytes as f64 / 1024.0);
            group.bench_function(format!("{name}_{size}"), |b| {
                b.iter(|| png_with(&img, comp, filter))
            });
        }
    }
    group.finish();
}

fn formats(c: &mut Criterion) {
    let models =
        Registry::load("models".as_ref(), &SessionOptions::default()).expect("models/ loads");
    let s = example();
    let mut group = c.benchmark_group("formats");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500));
    for size in [512, 1024] {
        let opaque = pipeline::render(&s, &models, &request(size, Background::White)).unwrap();
        let transparent =
            pipeline::render(&s, &models, &request(size, Background::Transparent)).unwrap();
        let cases = [
            ("png", Pixels::Rgb(&opaque.image), Format::Png, None),
            ("webp", Pixels::Rgb(&opaque.image), Format::Webp, None),
            ("jpeg90", Pixels::Rgb(&opaque.image), Format::Jpeg, Some(90)),
            ("jpeg75", Pixels::Rgb(&opaque.image), Format::Jpeg, Some(75)),
            ("png_alpha", transparent.pixels(), Format::Png, None),
            ("webp_alpha", transparent.pixels(), Format::Webp, None),
        ];
        for (name, pixels, format, quality) in cases {
            let encoding = Encoding::new(format, quality).unwrap();
            let bytes = encode::encode(pixels, encoding).unwrap().len();
            eprintln!("{name} {size}²: {:.0} KiB", bytes as f64 / 1024.0);
            group.bench_function(format!("{name}_{size}"), |b| {
                b.iter(|| encode::encode(pixels, encoding).unwrap())
            });
        }
    }
    group.finish();
}

/// Scaled sizes (models::Scaling): the 1024² render resized to 2048²
/// (pipeline::finish), and that image's PNG encoding.
fn scaling(c: &mut Criterion) {
    let models =
        Registry::load("models".as_ref(), &SessionOptions::default()).expect("models/ loads");
    let s = example();
    let img = pipeline::render(&s, &models, &request(1024, Background::White))
        .unwrap()
        .image;
    let mut group = c.benchmark_group("scaling");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500));
    group.bench_function("image_crate_lanczos3_1024_to_2048", |b| {
        b.iter(|| image::imageops::resize(&img, 2048, 2048, image::imageops::FilterType::Lanczos3))
    });
    group.bench_function("pipeline_resize_1024_to_2048", |b| {
        b.iter(|| pipeline::resize(img.clone(), 2048).unwrap())
    });
    let big = pipeline::resize(img.clone(), 2048).unwrap();
    let encoding = Encoding::new(Format::Png, None).unwrap();
    group.bench_function("png_2048", |b| {
        b.iter(|| encode::encode(Pixels::Rgb(&big), encoding).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench, formats, scaling);
criterion_main!(benches);
