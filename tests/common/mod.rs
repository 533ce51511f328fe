//! Shared helpers for the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared/structures/<rel>` beside the repository.
pub fn structure(rel: &str) -> PathBuf {
    root().join("../shared/structures").join(rel)
}

/// The plumbing test model built by `make test-model`
/// (tests/reference/build_test_model.py).
pub fn test_models() -> PathBuf {
    let dir = std::env::var_os("PROT2PROT_TEST_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target/test-model"));
    assert!(
        dir.join("manifest.json").is_file(),
        "test model missing in {}: run `make test-model` (the README's test command does)",
        dir.display()
    );
    dir
}

/// The multi-style test model (one file, an output per style) that
/// `make test-model` writes beside the plumbing model.
pub fn test_models_multi() -> PathBuf {
    test_models_beside("multi")
}

/// The multi-style test model split as export.py ships one: a graph per
/// style, the weights in one external data file they share.
pub fn test_models_split() -> PathBuf {
    test_models_beside("split")
}

fn test_models_beside(kind: &str) -> PathBuf {
    let mut dir = test_models().into_os_string();
    dir.push(format!("-{kind}"));
    let dir = PathBuf::from(dir);
    assert!(
        dir.join("manifest.json").is_file(),
        "{kind} test model missing in {}: run `make test-model`",
        dir.display()
    );
    dir
}

pub fn python() -> PathBuf {
    std::env::var_os("PROT2PROT_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv/bin/python"))
}

pub fn bin() -> &'static Path {
    Path::new(env!("CARGO_BIN_EXE_prot2prot"))
}

/// Copies a model directory so a test can tamper with it.
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

/// Whether the OpenVINO EP plugin can serve this machine: it offers Intel
/// CPUs only. Read from /proc/cpuinfo, not from the plugin, so a plugin
/// that stops offering an Intel CPU fails the fast-path tests instead of
/// passing them on the fallback.
pub fn openvino_serves_this_cpu() -> bool {
    std::fs::read_to_string("/proc/cpuinfo").is_ok_and(|s| {
        s.lines()
            .any(|l| l.starts_with("vendor_id") && l.ends_with("GenuineIntel"))
    })
}

/// What the CLI and service say on a CPU the OpenVINO plugin does not serve.
pub const NOT_SERVED_BY_OPENVINO: &str = "it serves Intel CPUs only";
