//! The live reference check: Python onnxruntime runs on the exact input
//! tensor the Rust pipeline built for a real structure and viewport. On the
//! CPU EP in f32 the output tensors must be bit-identical and the final PNG
//! pixels equal; on the OpenVINO plugin in bf16 (the fast path) Python runs
//! the same plugin and precision, and both stay within the model's bf16
//! tolerance of the CPU EP f32 output.

mod common;

use std::process::Command;

use ndarray::Array4;
use prot2prot::error::ModelError;
use prot2prot::generator::{self, Backend, EpChoice, PrecisionChoice, SessionOptions};
use prot2prot::models::Registry;
use prot2prot::pipeline;
use prot2prot::sketch::SketchMode;
use prot2prot::structure::{Filters, LoadLimits, Structure};
use prot2prot::viewport::Viewport;

/// A real 256² sketch of 5IY4 as the pipeline builds it: the tensor, and
/// the tensor (.npy) and sketch (PNG) files for Python.
fn sketch_5iy4(dir: &std::path::Path) -> (Array4<f32>, std::path::PathBuf, std::path::PathBuf) {
    let s = Structure::from_path(
        &common::structure("examples/5iy4.pdb"),
        &Filters::default(),
        &LoadLimits::default(),
    )
    .unwrap();
    let v = Viewport::parse(r#"{"euler": {"x": 35, "y": -20, "z": 10}, "fit": true}"#).unwrap();
    let sk = pipeline::sketch(&s, 0, &v, 256, SketchMode::Precise, &Default::default()).unwrap();
    let input = generator::to_tensor(&sk.sketch.full);
    let (in_npy, sketch_png) = (dir.join("in.npy"), dir.join("sketch.png"));
    ndarray_npy::write_npy(&in_npy, &input).unwrap();
    sk.sketch.full.save(&sketch_png).unwrap();
    (input, in_npy, sketch_png)
}

#[test]
fn rust_and_python_onnxruntime_agree_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let (input, in_npy, sketch_png) = sketch_5iy4(dir.path());

    let models = common::test_models();
    let cpu = SessionOptions::default().cpu_f32();
    let registry = Registry::load(&models, &cpu).unwrap();
    assert!(registry.ready(), "{:?}", registry.refused);
    let model = registry.find("test", 256).unwrap();
    assert_eq!(model.generator.backend, Backend::CPU_F32);
    let ours = model.generator.run(input.view()).unwrap();

    let (theirs, out_png) = python_reference(
        &models.join(&model.entry.file),
        &model.entry.output,
        &in_npy,
        &sketch_png,
        "cpu",
        dir.path(),
    );
    let (differing, max_diff, _) = compare(&ours, &theirs);
    eprintln!(
        "reference cpu-f32: {differing} of {} values differ, max |Δ| = {max_diff:e}",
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

/// Runs tests/reference/ort_reference.py on `in_npy` with Python onnxruntime
/// (`ep`: cpu | openvino-bf16), reading the graph output `output` (an entry's
/// own: a shared file has one per style); returns its output tensor and PNG path.
fn python_reference(
    model: &std::path::Path,
    output: &str,
    in_npy: &std::path::Path,
    sketch_png: &std::path::Path,
    ep: &str,
    dir: &std::path::Path,
) -> (Array4<f32>, std::path::PathBuf) {
    let (out_npy, out_png) = (
        dir.join(format!("out-{ep}.npy")),
        dir.join(format!("out-{ep}.png")),
    );
    let script = common::root().join("tests/reference/ort_reference.py");
    let out = Command::new(common::python())
        .arg(&script)
        .args(["--ep", ep, "--output-name", output, "--model"])
        .arg(model)
        .arg("--input")
        .arg(in_npy)
        .arg("--sketch")
        .arg(sketch_png)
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
    (ndarray_npy::read_npy(&out_npy).unwrap(), out_png)
}

/// (values whose bits differ, max |Δ|, mean |Δ|).
fn compare(a: &Array4<f32>, b: &Array4<f32>) -> (usize, f32, f32) {
    assert_eq!(a.dim(), b.dim());
    let differing = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.to_bits() != y.to_bits())
        .count();
    let max = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    let mean = a
        .iter()
        .zip(b)
        .map(|(x, y)| f64::from((x - y).abs()))
        .sum::<f64>()
        / a.len() as f64;
    (differing, max, mean as f32)
}

#[test]
fn the_openvino_bf16_path_matches_python_and_stays_near_f32() {
    // A shipped model (it records a bf16 tolerance) at a size it serves.
    let dir = tempfile::tempdir().unwrap();
    let (input, in_npy, sketch_png) = sketch_5iy4(dir.path());

    let models = common::root().join("models");
    let opts = SessionOptions {
        ep: EpChoice::Openvino,
        precision: PrecisionChoice::Bf16,
        ..SessionOptions::default()
    };
    if !common::openvino_serves_this_cpu() {
        // Forced, the fast path is refused with the reason, never replaced.
        let e = Registry::load(&models, &opts).err().expect("refused");
        assert!(
            e.to_string().contains(common::NOT_SERVED_BY_OPENVINO),
            "{e}"
        );
        return;
    }
    let registry =
        Registry::load(&models, &opts).expect("the OpenVINO plugin loads (make setup installs it)");
    let model = registry.find("chalk", 256).unwrap();
    assert_eq!(model.generator.backend, Backend::OPENVINO_BF16);
    let ours = model.generator.run(input.view()).unwrap();
    let file = models.join(&model.entry.file);
    let output = &model.entry.output;
    let (same_path, _) = python_reference(
        &file,
        output,
        &in_npy,
        &sketch_png,
        "openvino-bf16",
        dir.path(),
    );
    let (f32_ref, _) = python_reference(&file, output, &in_npy, &sketch_png, "cpu", dir.path());
    let (differing, max, mean) = compare(&ours, &same_path);
    eprintln!(
        "reference openvino-bf16 vs Python on the same plugin: {differing} of {} values differ, max |Δ| = {max:e}",
        ours.len()
    );
    let tol = model
        .entry
        .golden
        .bf16
        .expect("shipped models record a bf16 tolerance");
    // Measured: bit-identical (same plugin, same precision, same machine).
    assert_eq!(differing, 0, "same path: max {max}, mean {mean}");
    let (differing, max, mean) = compare(&ours, &f32_ref);
    eprintln!(
        "reference openvino-bf16 vs CPU EP f32: {differing} values differ, max |Δ| = {max:e}, mean |Δ| = {:.3} grey levels",
        mean * 127.5
    );
    assert!(
        differing > 0,
        "bf16 really ran (it cannot match f32 bit for bit)"
    );
    assert!(
        max <= tol.max_abs && mean <= tol.mean_abs,
        "vs f32: max {max}, mean {mean}"
    );
}

/// The multi-style test model's manifest, to tamper with in a copy.
fn multi_manifest(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap()
}

/// The three-style test model in `dir`, loaded on the default backend plan
/// and on the CPU EP in f32, every entry served.
fn three_styles_on_each_backend(dir: &std::path::Path) -> Vec<Registry> {
    [
        SessionOptions::default(),
        SessionOptions::default().cpu_f32(),
    ]
    .iter()
    .map(|opts| {
        let registry = Registry::load(dir, opts).unwrap();
        assert!(registry.ready(), "{:?}", registry.refused);
        assert_eq!(registry.models.len(), 3);
        registry
    })
    .collect()
}

#[test]
fn entries_naming_one_file_share_one_session_and_each_serve_their_output() {
    let dir = common::test_models_multi();
    for registry in three_styles_on_each_backend(&dir) {
        assert_eq!(registry.by_session().len(), 1, "one session for one file");
        let first = registry.models[0].generator.session();
        assert!(
            registry
                .models
                .iter()
                .all(|m| m.generator.session().same_as(first))
        );
        let img = image::open(dir.join("test-multi.golden-in.png"))
            .unwrap()
            .to_rgb8();
        let input = generator::to_tensor(&img);
        let goldens: Vec<Array4<f32>> = registry
            .models
            .iter()
            .map(|m| ndarray_npy::read_npy(dir.join(&m.entry.golden.output)).unwrap())
            .collect();
        for (i, m) in registry.models.iter().enumerate() {
            assert!(m.reference.passed, "{}", m.reference.summary());
            let ours = m.generator.run(input.view()).unwrap();
            let (differing, max, _) = compare(&ours, &goldens[i]);
            if m.generator.backend == Backend::CPU_F32 {
                assert_eq!(differing, 0, "{}: max |Δ| = {max:e}", m.entry.id);
            }
            assert!(max <= m.entry.golden.tolerance, "{}: {max:e}", m.entry.id);
            // Its own output, not a neighbour's.
            for (j, other) in goldens.iter().enumerate() {
                if j != i {
                    assert!(
                        compare(&ours, other).1 > 0.01,
                        "{} = output {j}",
                        m.entry.id
                    );
                }
            }
        }
    }
}

#[test]
fn split_graphs_share_one_weights_file_and_each_serve_their_style() {
    // A graph per style (one session each), the multi file's numbers exactly.
    let dir = common::test_models_split();
    let multi = common::test_models_multi();
    let img = image::open(dir.join("test-split.golden-in.png"))
        .unwrap()
        .to_rgb8();
    let input = generator::to_tensor(&img);
    for registry in three_styles_on_each_backend(&dir) {
        assert_eq!(registry.by_session().len(), 3, "a session per graph");
        for (k, m) in registry.models.iter().enumerate() {
            assert!(m.reference.passed, "{}", m.reference.summary());
            let x = m.entry.external_data.as_ref().expect("external data named");
            assert_eq!(x.file, "test-split.weights");
            if m.generator.backend == Backend::CPU_F32 {
                let ours = m.generator.run(input.view()).unwrap();
                let theirs: Array4<f32> = ndarray_npy::read_npy(
                    multi.join(format!("test-multi-{}.golden-out.npy", ["a", "b", "c"][k])),
                )
                .unwrap();
                assert_eq!(compare(&ours, &theirs).0, 0, "{}", m.entry.id);
            }
        }
    }
}

#[test]
fn graphs_read_their_weights_from_the_file_the_manifest_checks() {
    // ONNX Runtime reads each tensor's external-data location from the graph;
    // the loader checks the manifest's external_data file: they must agree.
    let script = "import json, sys, onnx\n\
        d = sys.argv[1]\n\
        for e in json.load(open(d + '/manifest.json'))['models']:\n\
        \x20   g = onnx.load(d + '/' + e['file'], load_external_data=False).graph\n\
        \x20   locs = {kv.value for t in g.initializer if t.data_location == 1 for kv in t.external_data if kv.key == 'location'}\n\
        \x20   want = {e['external_data']['file']} if e.get('external_data') else set()\n\
        \x20   assert locs == want, (e['id'], locs, want)\n\
        \x20   print(e['id'], sorted(locs))\n";
    for dir in [common::test_models_split(), common::root().join("models")] {
        let o = Command::new(common::python())
            .args(["-c", script])
            .arg(&dir)
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{}: {out}{}",
            dir.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(out.contains(".weights"), "{out}");
    }
}

#[test]
fn a_manifest_names_files_in_its_own_folder_only() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_dir(&common::test_models_split(), dir.path());
    let mut m = multi_manifest(dir.path());
    m["models"][0]["external_data"]["file"] = "../test-split.weights".into();
    m["models"][1]["golden"]["input"] = "/etc/hostname".into();
    std::fs::write(dir.path().join("manifest.json"), m.to_string()).unwrap();
    let r = Registry::load(dir.path(), &SessionOptions::default().cpu_f32()).unwrap();
    assert_eq!(r.refused.len(), 2);
    for (refused, name) in r
        .refused
        .iter()
        .zip(["../test-split.weights", "/etc/hostname"])
    {
        let e = refused.error.to_string();
        assert!(e.contains(name) && e.contains("no folders"), "{e}");
    }
    assert_eq!(r.models.len(), 1);
}

#[test]
fn loading_one_style_loads_its_models_only_and_still_names_every_style() {
    let dir = common::test_models_split();
    let opts = SessionOptions::default().cpu_f32();
    let r = Registry::load_where(&dir, &opts, |e| e.style == "test_b").unwrap();
    let ids: Vec<&str> = r.models.iter().map(|m| m.entry.id.as_str()).collect();
    assert_eq!(ids, ["test-split-b"]);
    assert!(r.find("test_b", 128).is_ok());
    let e = r.find("test_z", 128).err().unwrap().to_string();
    assert!(e.contains("available: test_a, test_b, test_c"), "{e}");
    // A style no entry has: everything loads, so the error can list it all.
    let r = Registry::load_where(&dir, &opts, |e| e.style == "test_z").unwrap();
    assert_eq!(r.models.len(), 3);
}

#[test]
fn a_changed_or_missing_weights_file_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_dir(&common::test_models_split(), dir.path());
    let weights = dir.path().join("test-split.weights");
    let mut bytes = std::fs::read(&weights).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 1;
    std::fs::write(&weights, &bytes).unwrap();
    let registry = Registry::load(dir.path(), &SessionOptions::default().cpu_f32()).unwrap();
    assert!(registry.models.is_empty());
    assert_eq!(registry.refused.len(), 3);
    for r in &registry.refused {
        let e = r.error.to_string();
        assert!(
            matches!(r.error, ModelError::Checksum { .. }) && e.contains("test-split.weights"),
            "{e}"
        );
    }
    std::fs::remove_file(&weights).unwrap();
    let registry = Registry::load(dir.path(), &SessionOptions::default().cpu_f32()).unwrap();
    assert_eq!(registry.refused.len(), 3);
    let e = registry.refused[0].error.to_string();
    assert!(e.contains("test-split.weights"), "{e}");
}

#[test]
fn warm_up_runs_once_per_session_and_size() {
    let registry = Registry::load(
        &common::test_models_multi(),
        &SessionOptions::default().cpu_f32(),
    )
    .unwrap();
    let runs: Vec<(String, u32)> = registry
        .warm_up()
        .unwrap()
        .into_iter()
        .map(|(ids, size, _)| (ids, size))
        .collect();
    // Three entries, eight (entry, size) pairs, one session: three runs.
    let all = "test-multi-a,test-multi-b,test-multi-c".to_string();
    assert_eq!(
        runs,
        [
            (all.clone(), 64),
            (all, 128),
            ("test-multi-a,test-multi-b".to_string(), 256)
        ]
    );
}

#[test]
fn a_pool_of_sessions_serves_one_file_to_several_workers_at_once() {
    let dir = common::test_models_multi();
    let opts = SessionOptions {
        sessions_per_file: 2,
        ..SessionOptions::default().cpu_f32()
    };
    let registry = Registry::load(&dir, &opts).unwrap();
    assert!(registry.ready(), "{:?}", registry.refused);
    assert_eq!(registry.by_session().len(), 1, "one pool for one file");
    assert_eq!(registry.models[0].generator.session().copies(), 2);
    // Every session of the pool warms up: twice the runs of one session.
    assert_eq!(registry.warm_up().unwrap().len(), 6);
    // Each style from its own thread at once: all three run (no deadlock,
    // a free session or a wait), each giving its golden output exactly.
    let img = image::open(dir.join("test-multi.golden-in.png"))
        .unwrap()
        .to_rgb8();
    let input = generator::to_tensor(&img);
    std::thread::scope(|scope| {
        let runs: Vec<_> = registry
            .models
            .iter()
            .map(|m| {
                let input = input.view();
                scope.spawn(move || {
                    let mut out = m.generator.run(input).unwrap();
                    for _ in 0..2 {
                        out = m.generator.run(input).unwrap();
                    }
                    out
                })
            })
            .collect();
        for (m, run) in registry.models.iter().zip(runs) {
            let ours = run.join().unwrap();
            let golden: Array4<f32> =
                ndarray_npy::read_npy(dir.join(&m.entry.golden.output)).unwrap();
            assert_eq!(compare(&ours, &golden).0, 0, "{}", m.entry.id);
        }
    });
}

#[test]
fn an_output_the_graph_lacks_is_refused_and_the_file_still_serves_the_others() {
    let dir = tempfile::tempdir().unwrap();
    common::copy_dir(&common::test_models_multi(), dir.path());
    let mut m = multi_manifest(dir.path());
    let mut bad = m["models"][0].clone();
    bad["id"] = "test-multi-z".into();
    bad["style"] = "test_z".into();
    bad["output"] = "render_z".into();
    m["models"].as_array_mut().unwrap().insert(1, bad);
    std::fs::write(dir.path().join("manifest.json"), m.to_string()).unwrap();

    let registry = Registry::load(dir.path(), &SessionOptions::default()).unwrap();
    let ids: Vec<&str> = registry
        .models
        .iter()
        .map(|m| m.entry.id.as_str())
        .collect();
    assert_eq!(ids, ["test-multi-a", "test-multi-b", "test-multi-c"]);
    assert_eq!(registry.by_session().len(), 1);
    assert_eq!(registry.refused.len(), 1);
    let r = &registry.refused[0];
    let e = r.error.to_string();
    assert_eq!(r.id, "test-multi-z");
    assert!(
        e.contains("\"render_z\"") && e.contains(r#"outputs ["render_a", "render_b", "render_c"]"#),
        "{e}"
    );
}

#[test]
fn sessions_are_shared_per_file_and_backend() {
    // The plumbing model beside the multi-style one: two files, two sessions.
    // Entry b's tolerance only the CPU EP meets (it computed the golden
    // output): b falls back to its own CPU session while a and c share the
    // first backend's, unless that is the CPU EP too.
    let dir = tempfile::tempdir().unwrap();
    // The multi-style manifest last: it is the one kept.
    common::copy_dir(&common::test_models(), dir.path());
    common::copy_dir(&common::test_models_multi(), dir.path());
    let mut m = multi_manifest(dir.path());
    let single: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::test_models().join("manifest.json")).unwrap(),
    )
    .unwrap();
    m["models"][1]["golden"]["tolerance"] = 1e-12.into();
    m["models"]
        .as_array_mut()
        .unwrap()
        .push(single["models"][0].clone());
    std::fs::write(dir.path().join("manifest.json"), m.to_string()).unwrap();

    let registry = Registry::load(dir.path(), &SessionOptions::default()).unwrap();
    assert!(registry.ready(), "{:?}", registry.refused);
    let [a, b, c, unet] = &registry.models[..] else {
        panic!("four models served")
    };
    assert_eq!(b.generator.backend, Backend::CPU_F32);
    assert!(a.generator.session().same_as(c.generator.session()));
    assert!(!unet.generator.session().same_as(a.generator.session()));
    if a.generator.backend == Backend::CPU_F32 {
        assert!(b.generator.session().same_as(a.generator.session()));
        assert_eq!(registry.by_session().len(), 2);
    } else {
        assert!(
            b.fallbacks
                .iter()
                .any(|f| f.contains("reference check failed")),
            "{:?}",
            b.fallbacks
        );
        assert!(!b.generator.session().same_as(a.generator.session()));
        assert_eq!(registry.by_session().len(), 3);
    }
}
