//! The product models in `models/`: every style at every size, loadable
//! (sha256, sketch version, golden output through the Rust runtime), and
//! producing an image that reads as a render of the molecule: a pure white
//! background away from the atoms, a darker molecule, no black corner blobs.

mod common;

use prot2prot::generator::SessionOptions;
use prot2prot::models::{Manifest, Registry};
use prot2prot::pipeline::{self, RenderRequest};
use prot2prot::structure::{Filters, LoadLimits, Structure};
use prot2prot::viewport::Viewport;

const STYLES: [&str; 3] = ["simple_surf", "chalk", "chalk_shadow"];
const SIZES: [u32; 3] = [256, 512, 1024];

fn shipped() -> Registry {
    let dir = common::root().join("models");
    let r = Registry::load(&dir, &SessionOptions::default()).expect("models/ loads");
    if let Some(refused) = r.refused.first() {
        panic!("shipped model {} refused: {}", refused.id, refused.error);
    }
    r
}

/// 5IY4 (PCNA), the README's example.
fn pcna() -> Structure {
    Structure::from_path(
        &common::structure("examples/5iy4.pdb"),
        &Filters::default(),
        &LoadLimits::default(),
    )
    .unwrap()
}

#[test]
fn every_style_is_served_at_every_size() {
    let models = shipped();
    for style in STYLES {
        for size in SIZES {
            let m = models
                .find(style, size)
                .unwrap_or_else(|e| panic!("{style} at {size}: {e}"));
            assert!(m.reference.passed, "{}", m.reference.summary());
            assert!(m.reference.max_abs_diff <= m.reference.tolerance.max_abs);
        }
    }
}

#[test]
fn renders_have_a_white_background_and_a_darker_molecule() {
    let models = shipped();
    let s = pcna();
    // Fitted, then pulled back so the corners are background.
    let vp = Viewport::parse(r#"{"fit": true}"#).unwrap();
    for style in STYLES {
        let size = 256;
        let req = RenderRequest {
            style,
            size,
            viewport: vp,
            frame: 0,
            colorize: None,
            selections: Default::default(),
            background: Default::default(),
        };
        let out = pipeline::render(&s, &models, &req).unwrap();
        let mask = &out.sketched.sketch.full;
        let (mut bg, mut bg_white, mut fg_sum, mut fg_n) = (0u64, 0u64, 0f64, 0u64);
        for (x, y, p) in out.image.enumerate_pixels() {
            let lum = (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0;
            // Background: no atom within 6 px in the sketch (pixel filter, DoF, shadows reach a bit).
            let near_atom = (y.saturating_sub(6)..(y + 7).min(size)).any(|yy| {
                (x.saturating_sub(6)..(x + 7).min(size))
                    .any(|xx| mask.get_pixel(xx, yy).0 != [0, 0, 0])
            });
            if !near_atom && (style != "chalk_shadow" || y < size / 2) {
                bg += 1;
                bg_white += (lum >= 250.0) as u64;
            }
            if mask.get_pixel(x, y).0 != [0, 0, 0] {
                fg_sum += lum;
                fg_n += 1;
            }
        }
        assert!(
            bg > 1000 && fg_n > 1000,
            "{style}: view has too little background or molecule"
        );
        let white = bg_white as f64 / bg as f64;
        assert!(
            white > 0.97,
            "{style}: only {:.1}% of the background is white",
            white * 100.0
        );
        let fg = fg_sum / fg_n as f64;
        assert!(fg < 235.0, "{style}: molecule too light (mean {fg:.0})");
        for (cx, cy) in [(0, 0), (size - 1, 0)] {
            let p = out.image.get_pixel(cx, cy);
            assert!(
                p.0.iter().all(|&c| c >= 245),
                "{style}: corner ({cx},{cy}) is {:?}, not white",
                p.0
            );
        }
    }
}

/// chalk_shadow is served as chalk with the computed floor shadow: the same
/// pixels wherever atoms cover them and above the horizon, a shadow (10+
/// grey levels darker) on the floor below the molecule.
#[test]
fn chalk_shadow_is_chalk_on_the_shadowed_floor() {
    let models = shipped();
    let s = pcna();
    let render = |style| {
        let req = RenderRequest {
            style,
            size: 256,
            viewport: Viewport::parse(r#"{"dist": 150}"#).unwrap(),
            frame: 0,
            colorize: None,
            selections: Default::default(),
            background: Default::default(),
        };
        pipeline::render(&s, &models, &req).unwrap()
    };
    let (chalk, shadow) = (render("chalk"), render("chalk_shadow"));
    assert!(models.find("chalk_shadow", 256).unwrap().entry.floor_shadow);
    let coverage = shadow
        .sketched
        .sketch
        .coverage
        .as_ref()
        .expect("drawn for the floor");
    let mut shadowed = 0;
    for (x, y, px) in shadow.image.enumerate_pixels() {
        let same = px == chalk.image.get_pixel(x, y);
        let a = coverage.get_pixel(x, y).0[0];
        if a == 255 || y < 128 {
            assert!(
                same,
                "({x},{y}) differs from chalk where the floor is hidden or absent"
            );
        } else if a == 0 && px.0[0] + 10 < chalk.image.get_pixel(x, y).0[0] {
            // (Elsewhere the render's faint halo may lighten towards the
            // over-exposed lit floor, as the teacher's blends with it.)
            shadowed += 1;
        }
    }
    assert!(shadowed > 500, "only {shadowed} pixels of floor shadow");
}

/// Every model or golden file in `models/` is named by a manifest entry: files a new
/// round replaced (e.g. per-style files after a shared generator) must not ride along
/// in git history, the container image and `verify`'s view of what ships.
#[test]
fn every_file_in_models_is_named_by_the_manifest() {
    let dir = common::root().join("models");
    let manifest = Manifest::read(&dir).expect("models/manifest.json reads");
    let named: std::collections::BTreeSet<&str> = manifest
        .models
        .iter()
        .flat_map(|m| {
            let files = m.files().into_iter().map(|(f, _)| f);
            files.chain([m.golden.input.as_str(), m.golden.output.as_str()])
        })
        .collect();
    let mut stray = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if name != "manifest.json" && !named.contains(name.as_str()) {
            stray.push(name);
        }
    }
    assert!(
        stray.is_empty(),
        "models/ holds files no manifest entry names: {stray:?}"
    );
}
