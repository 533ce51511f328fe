//! The live reference check: Python onnxruntime runs on the exact input
//! tensor the Rust pipeline built for a real structure and viewport; the
//! output tensors must be bit-identical and the final PNG pixels equal.

mod common;

use std::process::Command;

use ndarray::Array4;
use prot2prot::generator::{self, SessionOptions};
use prot2prot::models::Registry;
use prot2prot::pipeline;
use prot2prot::sketch::SketchMode;
use prot2prot::structure::{Filters, LoadLimits, Structure};
use prot2prot::viewport::Viewport;

#[test]
fn rust_and_python_onnxruntime_agree_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let s = Structure::from_path(
        &common::structure("examples/5iy4.pdb"),
        &Filters::default(),
        &LoadLimits::default(),
    )
    .unwrap();
    let v = Viewport::parse(r#"{"euler": {"x": 35, "y": -20, "z": 10}, "fit": true}"#).unwrap();
    let sk = pipeline::sketch(&s, 0, &v, 256, SketchMode::Precise, false).unwrap();
    let input = generator::to_tensor(&sk.sketch.full);
    let (in_npy, sketch_png) = (dir.path().join("in.npy"), dir.path().join("sketch.png"));
    ndarray_npy::write_npy(&in_npy, &input).unwrap();
    sk.sketch.full.save(&sketch_png).unwrap();

    let models = common::test_models();
    let registry = Registry::load(&models, None, SessionOptions::default()).unwrap();
    assert!(registry.ready(), "{:?}", registry.refused);
    let model = registry.find("test", 256).unwrap();
    let ours = model.generator.run(input.view()).unwrap();

    let (out_npy, out_png) = (dir.path().join("out.npy"), dir.path().join("out.png"));
    let script = common::root().join("tests/reference/ort_reference.py");
    let out = Command::new(common::python())
        .arg(&script)
        .arg("--model")
        .arg(models.join(&model.entry.file))
        .arg("--input")
        .arg(&in_npy)
        .arg("--sketch")
        .arg(&sketch_png)
        .arg("--output")
        .arg(&out_npy)
        .arg("--png")
        .arg(&out_png)
        .output()
        .expect("the project's Python (.venv, `make setup`) runs");
    assert!(
        out.status.success(),
        "reference script failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // Python rebuilt the tensor from the PNG: the Rust pre-processing
    // matches numpy's x / 127.5 − 1 exactly.
    assert_eq!(report["input_max_abs_diff"], 0.0, "{report}");
    assert_eq!(report["onnxruntime"], "1.31.1");

    let theirs: Array4<f32> = ndarray_npy::read_npy(&out_npy).unwrap();
    assert_eq!(ours.dim(), theirs.dim());
    let differing = ours
        .iter()
        .zip(theirs.iter())
        .filter(|(a, b)| a.to_bits() != b.to_bits())
        .count();
    let max_diff = ours
        .iter()
        .zip(theirs.iter())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    eprintln!(
        "reference: {differing} of {} values differ, max |Δ| = {max_diff:e}",
        ours.len()
    );
    assert_eq!(differing, 0, "max |Δ| = {max_diff:e}");

    let ours_png = generator::to_image(ours.view()).unwrap();
    let theirs_png = image::open(&out_png).unwrap().to_rgb8();
    assert_eq!(ours_png, theirs_png, "final pixels differ");
    // The model is not constant: the check compares something.
    let first = ours_png.get_pixel(0, 0);
    assert!(ours_png.pixels().any(|p| p != first));
}
