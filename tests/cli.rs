//! The `prot2prot` binary end to end: render through ONNX Runtime with the
//! test model, sketch with scene JSON, verify and model refusal, errors.

mod common;

use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(common::bin())
        .args(args)
        .current_dir(common::root())
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn renders_the_example_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.png");
    let sketch = dir.path().join("s.png");
    let models = common::test_models();
    let o = run(&[
        "render",
        common::structure("examples/5iy4.pdb").to_str().unwrap(),
        "--models",
        models.to_str().unwrap(),
        "--style",
        "test",
        "--size",
        "256",
        "--viewport",
        r#"{"fit": true, "euler": {"x": 30}}"#,
        "--color",
        "#33aa55",
        "--out",
        out.to_str().unwrap(),
        "--sketch-out",
        sketch.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&out).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (256, 256));
    assert_eq!(
        image::open(&sketch).unwrap().to_rgb8().dimensions(),
        (256, 256)
    );
    // The effective viewport on stdout can be pasted back.
    let vp = String::from_utf8_lossy(&o.stdout).into_owned();
    let v = prot2prot::viewport::Viewport::parse(vp.trim()).unwrap();
    assert!(!v.fit && v.dist > 100.0, "{vp}");
    assert!(stderr(&o).contains("model test-unet"));
}

#[test]
fn sketch_writes_scene_json_matching_the_image() {
    let dir = tempfile::tempdir().unwrap();
    let (png, simple, scene) = (
        dir.path().join("s.png"),
        dir.path().join("simple.png"),
        dir.path().join("scene.json"),
    );
    let vp = dir.path().join("vp.json");
    std::fs::write(
        &vp,
        r#"{"dist": 120, "rotation": [[0,0,1],[0,1,0],[-1,0,0]], "pan": {"x": 5, "y": 0}}"#,
    )
    .unwrap();
    let o = run(&[
        "sketch",
        common::structure("train/1a28.pdb.gz").to_str().unwrap(),
        "--size",
        "128",
        "--viewport",
        &format!("@{}", vp.display()),
        "--out",
        png.to_str().unwrap(),
        "--simple-out",
        simple.to_str().unwrap(),
        "--scene-out",
        scene.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&std::fs::read(&scene).unwrap()).unwrap();
    assert_eq!(j["format"], "prot2prot-scene");
    assert_eq!(j["image_size"], 128);
    assert_eq!(j["focal_px"], 1418.5 * 128.0 / 1024.0);
    assert_eq!(j["sketch_version"], "p2p-precise-1");
    let n = j["atoms_drawn"].as_u64().unwrap() as usize;
    assert_eq!(j["atoms"]["x"].as_array().unwrap().len(), n);
    assert_eq!(j["atoms"]["element"].as_array().unwrap().len(), n);
    assert_eq!(j["viewport"]["pan"]["x"], 5.0);
    // Every listed atom centre projects inside its drawn disc's canvas range,
    // and the sketch is non-black where the first atom is.
    let img = image::open(&png).unwrap().to_rgb8();
    let f = j["focal_px"].as_f64().unwrap();
    let (x, y, z) = (
        j["atoms"]["x"][0].as_f64().unwrap(),
        j["atoms"]["y"][0].as_f64().unwrap(),
        j["atoms"]["z"][0].as_f64().unwrap(),
    );
    let (u, v) = (x / z * f + 64.0, y / z * f + 64.0);
    if (0.0..128.0).contains(&u) && (0.0..128.0).contains(&v) {
        assert_ne!(img.get_pixel(u as u32, v as u32).0, [0, 0, 0]);
    }
    assert!(image::open(&simple).is_ok());

    // `redraw` repeats the sketch from the scene alone; p2p-near-1 draws the
    // same discs with depth from the nearest surface, so no channel of any
    // pixel (blue, the outlines' grey) exceeds the camera depth's.
    let redraw = |out: &std::path::Path, extra: &[&str]| {
        let (scene, out) = (scene.to_str().unwrap(), out.to_str().unwrap());
        run(&[&["redraw", scene, "--size", "128", "--out", out], extra].concat())
    };
    let (again, near) = (dir.path().join("again.png"), dir.path().join("near.png"));
    assert!(redraw(&again, &[]).status.success());
    assert_eq!(image::open(&again).unwrap().to_rgb8(), img);
    let o = redraw(&near, &["--sketch-version", "p2p-near-1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let near = image::open(&near).unwrap().to_rgb8();
    assert_ne!(near, img);
    assert!(near.as_raw().iter().zip(img.as_raw()).all(|(a, b)| a <= b));
    // p2p-surface-1: the same scale, other colours where atoms overlap, the
    // same background.
    let surface = dir.path().join("surface.png");
    let o = redraw(&surface, &["--sketch-version", "p2p-surface-1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let surface = image::open(&surface).unwrap().to_rgb8();
    assert_ne!(surface, near);
    let black = |p: &image::Rgb<u8>| p.0 == [0, 0, 0];
    let differ = surface
        .pixels()
        .zip(near.pixels())
        .filter(|(a, b)| black(a) != black(b));
    assert!(
        differ.count() * 100 < (128 * 128),
        "the footprints agree but for rim pixels"
    );
    // p2p-surface-2: the same pixels and element colours, blue on a
    // square-root scale, so never below p2p-surface-1's, and above it somewhere.
    let surface2 = dir.path().join("surface2.png");
    let o = redraw(&surface2, &["--sketch-version", "p2p-surface-2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let surface2 = image::open(&surface2).unwrap().to_rgb8();
    let mut deeper = 0;
    for (a, b) in surface2.pixels().zip(surface.pixels()) {
        assert_eq!(black(a), black(b));
        assert!(a.0[2] >= b.0[2], "{a:?} against {b:?}");
        deeper += usize::from(a.0[2] > b.0[2]);
    }
    assert!(deeper > 100, "{deeper} pixels deeper");
    let o = redraw(&again, &["--sketch-version", "p2p-precise-9"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("known: p2p-precise-1, p2p-near-1"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn verify_passes_and_refuses_tampered_models() {
    let models = common::test_models();
    let o = run(&["verify", "--models", models.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("PASS test-unet") && stdout.contains("max|Δ|"),
        "{stdout}"
    );

    // A changed model file: checksum refusal.
    let dir = tempfile::tempdir().unwrap();
    common::copy_dir(&models, dir.path());
    let onnx = dir.path().join("test-unet.onnx");
    let mut bytes = std::fs::read(&onnx).unwrap();
    let n = bytes.len();
    bytes[n - 10] ^= 0x55;
    std::fs::write(&onnx, bytes).unwrap();
    let o = run(&["verify", "--models", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(4));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("sha256"),
        "{:?}",
        o
    );

    // A sketch version this build does not draw.
    let dir = tempfile::tempdir().unwrap();
    common::copy_dir(&models, dir.path());
    let m = dir.path().join("manifest.json");
    let text = std::fs::read_to_string(&m)
        .unwrap()
        .replace("p2p-precise-1", "p2p-precise-0");
    std::fs::write(&m, text).unwrap();
    let o = run(&["verify", "--models", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(4));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("sketch version"),
        "{:?}",
        o
    );

    // A golden output that the session does not reproduce.
    let dir = tempfile::tempdir().unwrap();
    common::copy_dir(&models, dir.path());
    let golden = dir.path().join("test-unet.golden-out.npy");
    let mut g: ndarray::Array4<f32> = ndarray_npy::read_npy(&golden).unwrap();
    g[[0, 1, 5, 5]] += 1e-3;
    ndarray_npy::write_npy(&golden, &g).unwrap();
    let o = run(&["verify", "--models", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(4));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("reference check failed") && stdout.contains("1.0"),
        "{stdout}"
    );
}

/// Runs the CLI expecting failure with `code` and `needle` on stderr.
fn fails(args: &[&str], code: i32, needle: &str) {
    let o = run(args);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {}", stderr(&o));
    assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
}

#[test]
fn clear_errors_and_exit_codes() {
    let example = common::structure("examples/5iy4.pdb");
    let ex = example.to_str().unwrap();
    let models = common::test_models();
    let m = models.to_str().unwrap();
    let out = "/tmp/prot2prot-never.png";
    // The product manifest may be empty until models are trained; then
    // render says so. With models, an unknown style is refused by name.
    let o = run(&["render", ex, "--style", "no_such_style", "--out", out]);
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("no product model") || e.contains("unknown style"),
        "{e}"
    );
    let render = |extra: &[&'static str]| {
        let mut v = vec!["render", ex, "--models", m, "--style", "test", "--out", out];
        v.extend_from_slice(extra);
        v
    };
    fails(&render(&["--size", "100"]), 4, "available sizes");
    fails(&render(&["--color", "red"]), 3, "hex colour");
    // Bad viewport: measured deviation in the message, exit code 3.
    let bad_rotation = r#"{"rotation":[[2,0,0],[0,1,0],[0,0,1]]}"#;
    fails(
        &["sketch", ex, "--viewport", bad_rotation, "--out", out],
        3,
        "RᵀR",
    );
    fails(
        &["sketch", "Cargo.toml", "--out", out],
        3,
        "not a PDB or mmCIF",
    );
    fails(&["sketch", ex, "--frame", "3", "--out", out], 3, "frame 3");
    // Usage errors are clap's exit code 2.
    assert_eq!(run(&["render"]).status.code(), Some(2));
    assert!(!std::path::Path::new(out).exists());
}

#[test]
fn models_lists_the_manifest() {
    let models = common::test_models();
    let o = run(&["models", "--models", models.to_str().unwrap()]);
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("test-unet") && s.contains("p2p-precise-1"),
        "{s}"
    );
    // A file holding several styles: listed and counted with its first entry.
    let multi = common::test_models_multi();
    let o = run(&["models", "--models", multi.to_str().unwrap()]);
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        s.matches("shares test-multi.onnx with test-multi-a")
            .count(),
        2,
        "{s}"
    );
    assert!(
        s.contains("(output render_c)") && s.contains("3 models in 1 file(s), 0.0 MB"),
        "{s}"
    );
    // A graph per style sharing one weights file: each graph listed, the weights once.
    let split = common::test_models_split();
    let o = run(&["models", "--models", split.to_str().unwrap()]);
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        s.matches("MB + shares test-split.weights with test-split-a")
            .count(),
        2,
        "{s}"
    );
    assert!(s.contains("3 models in 4 file(s)"), "{s}");
}

#[test]
fn execution_provider_choice_falls_back_or_refuses_clearly() {
    let models = common::test_models();
    let m = models.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let corrupt = dir
        .path()
        .join("libonnxruntime_providers_openvino_plugin.so");
    std::fs::write(&corrupt, b"\x7fELF but not really a shared library").unwrap();
    let corrupt = corrupt.to_str().unwrap();
    for (lib, why) in [
        ("/nonexistent/plugin.so", "OpenVINO EP plugin not found"),
        (corrupt, "cannot load the OpenVINO EP plugin"),
    ] {
        // auto: a warning, and the CPU EP serves.
        let o = run(&["verify", "--models", m, "--openvino-lib", lib]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(stderr(&o).contains(why), "{}", stderr(&o));
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            out.contains("PASS test-unet") && out.contains("cpu-f32"),
            "{out}"
        );
        // forced: a start-up error naming the cause, exit code 4.
        fails(
            &[
                "verify",
                "--models",
                m,
                "--ep",
                "openvino",
                "--openvino-lib",
                lib,
            ],
            4,
            why,
        );
        fails(
            &[
                "serve",
                "--models",
                m,
                "--ep",
                "openvino",
                "--openvino-lib",
                lib,
                "--bind",
                "127.0.0.1:0",
            ],
            4,
            why,
        );
    }
    fails(
        &[
            "verify",
            "--models",
            m,
            "--ep",
            "cpu",
            "--precision",
            "bf16",
        ],
        4,
        "CPU EP runs f32 only",
    );
}

#[test]
fn a_model_without_a_bf16_tolerance_is_served_in_f32() {
    // The test model records no bf16 tolerance: auto passes over bf16 (and
    // says why); forcing bf16 refuses it.
    // On a CPU the plugin does not serve, the CPU EP does, and both
    // commands say why.
    let models = common::test_models();
    let m = models.to_str().unwrap();
    let o = run(&["verify", "--models", m]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    if !common::openvino_serves_this_cpu() {
        assert!(
            out.contains("PASS test-unet") && out.contains("cpu-f32"),
            "{out}"
        );
        assert!(
            stderr(&o).contains(common::NOT_SERVED_BY_OPENVINO),
            "{}",
            stderr(&o)
        );
        fails(
            &["verify", "--models", m, "--ep", "openvino"],
            4,
            common::NOT_SERVED_BY_OPENVINO,
        );
        return;
    }
    assert!(
        out.contains("PASS test-unet") && out.contains("openvino-f32"),
        "{out}"
    );
    assert!(
        out.contains("passed over openvino-bf16") && out.contains("no bf16 tolerance"),
        "{out}"
    );
    assert!(
        out.contains("cpu-f32: max|Δ| = 0.000e0"),
        "the CPU EP check is printed too: {out}"
    );
    let o = run(&[
        "verify",
        "--models",
        m,
        "--ep",
        "openvino",
        "--precision",
        "bf16",
    ]);
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("no bf16 tolerance"));
}

#[test]
fn inspect_reports_what_the_loader_read() {
    let rna = common::structure("train/1k5i_rna_solvated.pdb.gz");
    let o = run(&["inspect", rna.to_str().unwrap(), "--waters"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["format"], "pdb");
    // No element column in this CHARMM file: every element is inferred.
    assert_eq!(j["elements_guessed"], j["atoms_read"]);
    let f0 = &j["frame0"];
    assert!(f0["elements"]["P"].as_u64().unwrap() > 0, "{j}");
    assert_eq!(f0["hydrogens"], f0["elements"]["H"]);
    let sum: u64 = f0["elements"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(sum, f0["atoms"].as_u64().unwrap());
    // Filters apply as in render and sketch.
    let o = run(&["inspect", rna.to_str().unwrap(), "--no-hydrogens"]);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["frame0"]["hydrogens"], 0);
    assert!(j["hydrogens_dropped"].as_u64().unwrap() > 0);
    fails(&["inspect", "Cargo.toml"], 3, "not a PDB or mmCIF");
}

#[test]
fn a_model_no_backend_can_compile_is_refused_with_each_reason() {
    // A graph with an operator no execution provider implements, listed
    // beside the good test model: every backend of the plan is tried and
    // named in the refusal; the good model still passes.
    let dir = tempfile::tempdir().unwrap();
    common::copy_dir(&common::test_models(), dir.path());
    let bad = dir.path().join("bad.onnx");
    let script = "import onnx, sys\n\
        from onnx import helper as h, TensorProto as T\n\
        x = h.make_tensor_value_info('sketch', T.FLOAT, [1, 3, None, None])\n\
        y = h.make_tensor_value_info('render', T.FLOAT, [1, 3, None, None])\n\
        g = h.make_graph([h.make_node('NoSuchOp', ['sketch'], ['render'], domain='org.example')], 'bad', [x], [y])\n\
        m = h.make_model(g, opset_imports=[h.make_opsetid('', 17), h.make_opsetid('org.example', 1)])\n\
        onnx.save(m, sys.argv[1])\n";
    let o = std::process::Command::new(common::python())
        .args(["-c", script])
        .arg(&bad)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let sha = prot2prot::models::sha256_file(&bad).unwrap();
    let path = dir.path().join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let mut entry = m["models"][0].clone();
    entry["id"] = "bad".into();
    entry["style"] = "bad".into();
    entry["file"] = "bad.onnx".into();
    entry["sha256"] = sha.into();
    m["models"].as_array_mut().unwrap().push(entry);
    std::fs::write(&path, m.to_string()).unwrap();

    let o = run(&["verify", "--models", dir.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("PASS test-unet"), "{out}");
    let fail = out
        .lines()
        .find(|l| l.starts_with("FAIL bad"))
        .unwrap_or_else(|| panic!("{out}"));
    let plan: &[&str] = if common::openvino_serves_this_cpu() {
        &["openvino-bf16", "openvino-f32", "cpu-f32"]
    } else {
        // A plan of one backend: its own error is the refusal.
        &[]
    };
    for backend in plan {
        assert!(fail.contains(backend), "{backend} not named: {fail}");
    }
    assert!(fail.contains("NoSuchOp"), "{fail}");
}

#[test]
fn animate_writes_each_format_with_the_planned_frames() {
    let models = common::test_models();
    let m = models.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let example = common::structure("examples/5iy4.pdb");
    let nmr = common::structure("frames/2juy_nmr_24models.pdb");
    let animate = |input: &std::path::Path, extra: &[&str], out: &str| {
        let out = dir.path().join(out);
        let mut args = vec![
            "animate",
            input.to_str().unwrap(),
            "--models",
            m,
            "--style",
            "test",
            "--size",
            "64",
        ];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        let o = run(&args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        std::fs::read(out).unwrap()
    };
    // Turntable as GIF: 4 frames.
    let gif = animate(
        &example,
        &[
            "--kind",
            "turntable",
            "--frames",
            "4",
            "--viewport",
            r#"{"fit":true}"#,
        ],
        "t.gif",
    );
    let mut dec = gif::DecodeOptions::new()
        .read_info(std::io::Cursor::new(gif))
        .unwrap();
    let mut n = 0;
    while dec.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    assert_eq!(n, 4);
    // The NMR ensemble's own models as APNG: strided to 6 frames, and they differ.
    let apng = animate(
        &nmr,
        &[
            "--kind",
            "still",
            "--frames",
            "6",
            "--viewport",
            r#"{"fit":true}"#,
        ],
        "s.png",
    );
    let mut dec = png::Decoder::new(std::io::Cursor::new(&apng))
        .read_info()
        .unwrap();
    assert_eq!(dec.info().animation_control.unwrap().num_frames, 6);
    let mut a = vec![0; dec.output_buffer_size().unwrap()];
    let mut b = a.clone();
    dec.next_frame(&mut a).unwrap();
    dec.next_frame(&mut b).unwrap();
    assert_ne!(a, b, "models 0 and 5 of the ensemble render differently");
    // Rock as MP4: H.264, yuv420p, every frame (ffprobe counts them).
    animate(
        &example,
        &[
            "--kind",
            "rock",
            "--frames",
            "6",
            "--viewport",
            r#"{"fit":true}"#,
        ],
        "r.mp4",
    );
    let probe = std::process::Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-count_frames",
            "-select_streams",
            "v:0",
            "-show_entries",
        ])
        .args(["stream=codec_name,pix_fmt,nb_read_frames", "-of", "csv=p=0"])
        .arg(dir.path().join("r.mp4"))
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8_lossy(&probe.stdout).trim(),
        "h264,yuv420p,6"
    );
    // Zoom as a zip of PNGs.
    let zip = animate(
        &example,
        &[
            "--kind", "zoom", "--frames", "3", "--from", "200", "--to", "80",
        ],
        "z.zip",
    );
    assert_eq!(
        zip::ZipArchive::new(std::io::Cursor::new(&zip))
            .unwrap()
            .len(),
        3
    );
    // Deterministic: the same animation twice is the same file.
    let args = [
        "--kind", "zoom", "--frames", "3", "--from", "200", "--to", "80",
    ];
    assert!(
        zip == animate(&example, &args, "z2.zip"),
        "two runs of one animation differ"
    );
    // An unknown container is refused before any work, naming the choices.
    let ex = example.to_str().unwrap();
    let refused = |extra: &[&str], needle: &str| {
        let mut args = vec!["animate", ex, "--models", m, "--style", "test"];
        args.extend_from_slice(extra);
        fails(&args, 3, needle);
    };
    refused(&["--out", "/tmp/never.webm"], "--format apng|gif|mp4|zip");
    refused(&["--frames", "0", "--out", "/tmp/never.gif"], "frames");
}

/// `render` of 5IY4 with the test model at 128 px into `out`, plus `extra`.
fn render_to(out: &std::path::Path, extra: &[&str]) -> Output {
    let models = common::test_models();
    let example = common::structure("examples/5iy4.pdb");
    let mut args = vec![
        "render",
        example.to_str().unwrap(),
        "--models",
        models.to_str().unwrap(),
        "--style",
        "test",
        "--size",
        "128",
        "--viewport",
        r#"{"dist": 200}"#,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn render_writes_the_format_of_its_file_name_with_quality_and_background() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    for (name, extra, format) in [
        ("r.png", &[][..], image::ImageFormat::Png),
        ("r.webp", &[][..], image::ImageFormat::WebP),
        ("r.jpg", &["--quality", "40"][..], image::ImageFormat::Jpeg),
        ("r.JPEG", &[][..], image::ImageFormat::Jpeg),
    ] {
        let o = render_to(&path(name), extra);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let bytes = std::fs::read(path(name)).unwrap();
        assert_eq!(image::guess_format(&bytes).unwrap(), format, "{name}");
    }
    // Lossless: WebP and PNG hold the same pixels; quality 40 is smaller
    // than the default 90.
    let png = image::open(path("r.png")).unwrap().to_rgb8();
    assert_eq!(image::open(path("r.webp")).unwrap().to_rgb8(), png);
    let size = |n: &str| std::fs::metadata(path(n)).unwrap().len();
    assert!(size("r.jpg") < size("r.JPEG"));
    // Transparent: RGBA whose alpha is the sketch's coverage.
    let o = render_to(&path("t.png"), &["--background", "transparent"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = image::open(path("t.png")).unwrap();
    assert!(t.color().has_alpha());
    let s = prot2prot::structure::Structure::from_path(
        &common::structure("examples/5iy4.pdb"),
        &Default::default(),
        &Default::default(),
    )
    .unwrap();
    let v = prot2prot::viewport::Viewport::parse(r#"{"dist": 200}"#).unwrap();
    let layers = prot2prot::sketch::Layers {
        coverage: true,
        ..Default::default()
    };
    let coverage = prot2prot::pipeline::sketch(
        &s,
        0,
        &v,
        128,
        prot2prot::sketch::SketchMode::Precise,
        &layers,
    )
    .unwrap()
    .sketch
    .coverage
    .unwrap();
    let alpha: Vec<u8> = t.to_rgba8().pixels().map(|p| p.0[3]).collect();
    assert_eq!(alpha, coverage.into_raw());
    // Refusals name the fix, before any model loads (exit code 3).
    let fails_with = |name: &str, extra: &[&str], needle: &str| {
        let o = render_to(&path(name), extra);
        assert_eq!(o.status.code(), Some(3), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{name}: {}", stderr(&o));
        assert!(!path(name).exists());
    };
    fails_with(
        "r.gif",
        &[],
        "end the file name in .png, .webp, .jpg or .jpeg",
    );
    fails_with("q.png", &["--quality", "80"], "applies to JPEG only");
    fails_with("q.jpg", &["--quality", "101"], "between 1 and 100");
    fails_with(
        "t.jpg",
        &["--background", "transparent"],
        "JPEG has no alpha channel",
    );
}

#[test]
fn render_colours_by_selection_and_by_chain() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    let plain = render_to(&path("plain.png"), &[]);
    assert!(plain.status.success(), "{}", stderr(&plain));
    let colors = r##"[{"chains": ["A"], "color": "#ff0000", "strength": 1}, {"residues": "B:323-330", "color": "#00f"}]"##;
    let file = path("colors.json");
    std::fs::write(&file, colors).unwrap();
    let at_file = format!("@{}", file.display());
    for (name, extra) in [
        ("inline.png", vec!["--colors", colors]),
        ("file.png", vec!["--colors", at_file.as_str()]),
        (
            "chains.png",
            vec!["--color-by", "chain", "--color-strength", "0.8"],
        ),
    ] {
        let o = render_to(&path(name), &extra);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert_ne!(
            image::open(path(name)).unwrap().to_rgb8(),
            image::open(path("plain.png")).unwrap().to_rgb8(),
            "{name} is tinted"
        );
    }
    assert_eq!(
        std::fs::read(path("inline.png")).unwrap(),
        std::fs::read(path("file.png")).unwrap()
    );
    let fails_with = |extra: &[&str], code: i32, needle: &str| {
        let o = render_to(&path("bad.png"), extra);
        assert_eq!(o.status.code(), Some(code), "{extra:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{extra:?}: {}", stderr(&o));
    };
    fails_with(
        &[
            "--colors",
            r##"[{"chains": ["A"], "color": "#fff"}, {"residues": "B10", "color": "#fff"}]"##,
        ],
        3,
        r#"colors[1].residues: expected CHAIN:START-END, got "B10""#,
    );
    fails_with(
        &["--colors", r##"[{"chains": ["Q"], "color": "#fff"}]"##],
        3,
        r#"chain "Q" is not among"#,
    );
    fails_with(&["--colors", "[{"], 3, "--colors is not valid JSON");
    // A strength needs something to tint with (clap: usage, exit code 2).
    fails_with(&["--color-strength", "0.5"], 2, "--color");
}

#[test]
fn binary_cif_inspects_and_renders_like_its_mmcif() {
    let bcif = common::root().join("tests/data/1bd2.bcif");
    let cif = common::structure("train/1bd2.cif.gz");
    let inspect = |p: &std::path::Path| {
        let o = run(&["inspect", p.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let (b, c) = (inspect(&bcif), inspect(&cif));
    assert_eq!(b["format"], "bcif");
    assert_eq!(c["format"], "mmcif");
    assert_eq!(b["frame0"], c["frame0"]);
    assert_eq!(b["atoms_read"], c["atoms_read"]);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.png");
    let models = common::test_models();
    let o = run(&[
        "render",
        bcif.to_str().unwrap(),
        "--models",
        models.to_str().unwrap(),
        "--style",
        "test",
        "--size",
        "256",
        "--viewport",
        r#"{"fit": true}"#,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        image::open(&out).unwrap().to_rgb8().dimensions(),
        (256, 256)
    );
}

/// `floor` adds chalk_shadow's computed ground shadow to a render of a
/// scene: below the molecule (the floor is under it, the key light comes
/// from above), nothing above the horizon, the molecule's inside untouched.
#[test]
fn floor_shadows_the_floor_under_the_molecule_only() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_owned();
    let o = run(&[
        "sketch",
        common::structure("examples/5iy4.pdb").to_str().unwrap(),
        "--size",
        "256",
        "--viewport",
        r#"{"dist": 150}"#,
        "--out",
        &p("sketch.png"),
        "--scene-out",
        &p("scene.json"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // A white render with a grey molecule where the sketch has atoms.
    let sketch = image::open(p("sketch.png")).unwrap().to_rgb8();
    let render = image::RgbImage::from_fn(256, 256, |x, y| {
        let atom = sketch.get_pixel(x, y).0 != [0, 0, 0];
        image::Rgb(if atom { [180; 3] } else { [255; 3] })
    });
    render.save(p("render.png")).unwrap();
    let o = run(&[
        "floor",
        &p("scene.json"),
        "--render",
        &p("render.png"),
        "--out",
        &p("out.png"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = image::open(p("out.png")).unwrap().to_rgb8();
    let (mut shadow_below, mut changed_above, mut inner, mut inner_changed) = (0, 0, 0, 0);
    for (x, y, px) in out.enumerate_pixels() {
        let before = render.get_pixel(x, y);
        // Inside the molecule (atoms all around) nothing changes but
        // sub-pixel gaps; its rim blends with the floor as the teacher's
        // pixel filter does.
        let atom = |x: u32, y: u32| sketch.get_pixel(x, y).0 != [0, 0, 0];
        let inside = (x.saturating_sub(1)..=(x + 1).min(255))
            .all(|xx| (y.saturating_sub(1)..=(y + 1).min(255)).all(|yy| atom(xx, yy)));
        if inside {
            inner += 1;
            inner_changed += (px != before) as u32;
        } else if px != before {
            if y < 128 {
                changed_above += 1;
            } else if px.0[0] < 245 {
                shadow_below += 1;
            }
        }
    }
    assert_eq!(changed_above, 0, "the floor is drawn above the horizon");
    assert!(
        inner > 5000 && inner_changed * 100 < inner,
        "{inner_changed} of {inner} pixels inside the molecule changed"
    );
    assert!(
        shadow_below > 500,
        "only {shadow_below} shadowed floor pixels"
    );
    // A render that is not square is an input error naming the file.
    image::RgbImage::new(256, 128).save(p("wide.png")).unwrap();
    fails(
        &[
            "floor",
            &p("scene.json"),
            "--render",
            &p("wide.png"),
            "--out",
            &p("x.png"),
        ],
        3,
        "wide.png: the render is 256×128",
    );
}
