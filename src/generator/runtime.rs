//! Where the native libraries are and loading them once per process: ONNX
//! Runtime itself (the PyPI `onnxruntime==1.31.1` wheel's shared library)
//! and the OpenVINO execution-provider plugin (the PyPI
//! `onnxruntime-ep-openvino` wheel), both installed by `make setup` into
//! the project's `.venv`, or into `/usr/local/lib` in the container image.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ort::AsPointer;
use ort::device::Device;
use ort::environment::Environment;
use ort::memory::{AllocationDevice, AllocatorType, DeviceType, MemoryInfo, MemoryType};

use crate::error::ModelError;

/// The ONNX Runtime release this build is written and tested against.
pub const ORT_LIB_NAME: &str = "libonnxruntime.so.1.31.1";
/// The OpenVINO EP plugin library, and its folder in site-packages.
pub const OPENVINO_PLUGIN_NAME: &str = "libonnxruntime_providers_openvino_plugin.so";
const OPENVINO_PLUGIN_DIR: &str = "onnxruntime_ep_openvino";
/// The venv `make setup` creates, relative to the repository root.
const VENV_SITE: &str = ".venv/lib/python3.11/site-packages";

static ENVIRONMENT: OnceLock<Result<Environment, String>> = OnceLock::new();
static OPENVINO: OnceLock<Result<PathBuf, String>> = OnceLock::new();
static CPU_ARENA: OnceLock<Result<(), String>> = OnceLock::new();

/// Candidate paths for a library: an explicit path (alone), then `env_var`,
/// then next to the executable (and its `lib/`), the project's `.venv` from
/// the executable's ancestors and the working directory, and `image` (where
/// the container image puts it). `site_rel` is its path inside site-packages.
fn candidates(
    explicit: Option<&Path>,
    env_var: Option<&str>,
    site_rel: &Path,
    image: &Path,
) -> Vec<PathBuf> {
    if let Some(p) = explicit {
        return vec![p.to_path_buf()];
    }
    if let Some(p) = env_var.and_then(std::env::var_os) {
        return vec![PathBuf::from(p)];
    }
    let file = site_rel.file_name().map(PathBuf::from).unwrap_or_default();
    let venv = Path::new(VENV_SITE).join(site_rel);
    let mut c = Vec::new();
    if let Ok(exe) = std::env::current_exe()
        && let Some(dir) = exe.parent()
    {
        c.push(dir.join(&file));
        c.push(dir.join("lib").join(&file));
        c.extend(dir.ancestors().skip(1).take(4).map(|a| a.join(&venv)));
    }
    if let Ok(cwd) = std::env::current_dir() {
        c.push(cwd.join(&venv));
    }
    c.push(image.to_path_buf());
    c
}

/// Where to look for ONNX Runtime: `--ort-lib`, `ORT_DYLIB_PATH`, then the
/// usual places (see [`candidates`]).
pub fn runtime_candidates(explicit: Option<&Path>) -> Vec<PathBuf> {
    let rel = Path::new("onnxruntime/capi").join(ORT_LIB_NAME);
    candidates(
        explicit,
        Some("ORT_DYLIB_PATH"),
        &rel,
        &Path::new("/usr/local/lib").join(ORT_LIB_NAME),
    )
}

/// Where to look for the OpenVINO plugin: `--openvino-lib`, then the usual
/// places. The plugin finds its OpenVINO libraries next to itself (RPATH
/// `$ORIGIN`), so its folder stays whole, in the image too.
pub fn openvino_candidates(explicit: Option<&Path>) -> Vec<PathBuf> {
    let rel = Path::new(OPENVINO_PLUGIN_DIR).join(OPENVINO_PLUGIN_NAME);
    candidates(
        explicit,
        None,
        &rel,
        &Path::new("/usr/local/lib").join(&rel),
    )
}

fn first_file(c: &[PathBuf]) -> Result<&PathBuf, String> {
    c.iter().find(|p| p.is_file()).ok_or_else(|| {
        c.iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    })
}

/// Loads ONNX Runtime once per process and returns its environment.
pub fn environment(explicit_lib: Option<&Path>) -> Result<&'static Environment, ModelError> {
    let result = ENVIRONMENT.get_or_init(|| {
        let candidates = runtime_candidates(explicit_lib);
        let lib = first_file(&candidates)
            .map_err(|searched| ModelError::RuntimeNotFound { searched }.to_string())?;
        ort::init_from(lib)
            .map_err(|e| format!("cannot load {}: {e}", lib.display()))?
            .with_name("prot2prot")
            .build()
            .map_err(|e| e.to_string())
    });
    result.as_ref().map_err(|e| ModelError::Runtime(e.clone()))
}

/// Registers the OpenVINO plugin with the environment, once per process;
/// returns the library used, or why it is unusable.
pub fn register_openvino(env: &Environment, explicit: Option<&Path>) -> Result<PathBuf, String> {
    OPENVINO
        .get_or_init(|| {
            let candidates = openvino_candidates(explicit);
            let lib = first_file(&candidates).map_err(|searched| {
                format!(
                    "OpenVINO EP plugin not found (looked in: {searched}); run `make setup` or pass --openvino-lib"
                )
            })?;
            env.register_ep_library("openvino", lib)
                .map_err(|e| format!("cannot load the OpenVINO EP plugin {}: {e}", lib.display()))?;
            openvino_offers_cpu(env).map_err(|why| format!("the OpenVINO EP plugin {}: {why}", lib.display()))?;
            Ok(lib.clone())
        })
        .clone()
}

/// Whether the registered plugin offers this machine's CPU. It offers
/// Intel devices only (its factory skips any other vendor), so on an AMD
/// server every model is served by the CPU EP, and this says why.
fn openvino_offers_cpu(env: &Environment) -> Result<(), String> {
    if cpu_devices(env, super::OPENVINO_EP).next().is_some() {
        return Ok(());
    }
    let vendor = cpu_devices(env, super::CPU_EP)
        .next()
        .and_then(|d| d.hardware_device().vendor().ok().map(str::to_owned))
        .unwrap_or_default();
    Err(
        if vendor.is_empty() || vendor.eq_ignore_ascii_case("intel") {
            "it offers no CPU device on this machine".to_string()
        } else {
            format!(
                "it offers no CPU device: it serves Intel CPUs only, and this CPU is {vendor}'s"
            )
        },
    )
}

/// The CPU devices ONNX Runtime offers for the execution provider `ep`.
pub fn cpu_devices<'e>(env: &'e Environment, ep: &str) -> impl Iterator<Item = Device<'e>> {
    env.devices().filter(move |d| {
        d.ep().is_ok_and(|n| n == ep) && d.hardware_device().ty() == DeviceType::CPU
    })
}

/// Registers one CPU arena allocator with the environment, once per
/// process, for the CPU EP's sessions to share. Each session's own arena
/// keeps the buffers of its largest run (~1 GB a model at 1024²), so three
/// models held ~3.5 GB after warm-up, past the Deployment's 3 GiB; one
/// arena holds the largest run's (runs on it at once add up). An arena
/// freed after each run instead (no arena) made renders 2.5× slower.
pub fn shared_cpu_arena(env: &Environment) -> Result<(), ModelError> {
    let result = CPU_ARENA.get_or_init(|| {
        let info = MemoryInfo::new(
            AllocationDevice::CPU,
            0,
            AllocatorType::Arena,
            MemoryType::Default,
        )
        .map_err(|e| e.to_string())?;
        let create = ort::api().CreateAndRegisterAllocator;
        // SAFETY: both pointers are live for the call (ONNX Runtime copies
        // what it keeps); a null arena config means the defaults; the
        // returned status is taken over and released by `result_from_status`.
        unsafe {
            ort::Error::result_from_status(create(
                env.ptr().cast_mut(),
                info.ptr(),
                std::ptr::null(),
            ))
        }
        .map_err(|e| format!("cannot register the shared CPU arena: {e}"))
    });
    result.clone().map_err(ModelError::Runtime)
}
