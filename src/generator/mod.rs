//! The generator stage: one ONNX Runtime session per model file, on the
//! execution provider [`backend`] chose ([`runtime`] finds and loads the
//! libraries), and the tensor conversions of the original (NCHW,
//! x/127.5 − 1, and back to bytes with clamping).

pub mod backend;
pub mod runtime;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, TryLockError};

use image::RgbImage;
use ndarray::{Array4, ArrayView4};
use ort::environment::Environment;
use ort::session::builder::GraphOptimizationLevel;
use ort::session::{OutputSelector, RunOptions, Session};
use ort::value::TensorRef;

use crate::error::ModelError;
pub use backend::{Backend, EpChoice, PrecisionChoice};
pub use runtime::{ORT_LIB_NAME, environment, runtime_candidates};

/// How sessions are made: the libraries, the execution provider and
/// precision, threads. Flags (and `PROT2PROT_*` variables) of every command
/// that runs models.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct SessionOptions {
    /// Path to libonnxruntime.so.1.31.1 (default: ORT_DYLIB_PATH, then the project's .venv).
    #[arg(long, env = "PROT2PROT_ORT_LIB")]
    pub ort_lib: Option<PathBuf>,
    /// Intra-op threads per inference (0 = all cores).
    #[arg(long = "threads", env = "PROT2PROT_THREADS", default_value_t = 0)]
    pub intra_threads: usize,
    /// Execution provider: auto = OpenVINO when its plugin loads, else the CPU EP.
    #[arg(long, env = "PROT2PROT_EP", value_enum, default_value_t = EpChoice::Auto)]
    pub ep: EpChoice,
    /// Inference precision: auto = bf16 on CPUs with AMX or AVX512-BF16 (OpenVINO only), else f32.
    #[arg(long, env = "PROT2PROT_PRECISION", value_enum, default_value_t = PrecisionChoice::Auto)]
    pub precision: PrecisionChoice,
    /// Path to the OpenVINO EP plugin (libonnxruntime_providers_openvino_plugin.so; default: the project's .venv).
    #[arg(long, env = "PROT2PROT_OPENVINO_LIB")]
    pub openvino_lib: Option<PathBuf>,
    /// Sessions per model file and backend: how many inferences of one file
    /// may run at once (0 counts as 1). The service sets its render workers.
    #[arg(skip)]
    pub sessions_per_file: usize,
}

impl SessionOptions {
    /// The CPU EP in f32: the reference path.
    pub fn cpu_f32(&self) -> SessionOptions {
        SessionOptions {
            ep: EpChoice::Cpu,
            precision: PrecisionChoice::F32,
            ..self.clone()
        }
    }
}

const OPENVINO_EP: &str = "OpenVINOExecutionProvider";
const CPU_EP: &str = "CPUExecutionProvider";

/// The ONNX Runtime sessions of one model file and backend, shared by the
/// [`Generator`]s that read its outputs (one per style when a file holds
/// several). `Session::run` needs exclusive access, so a file has a small
/// pool, one session per render worker: styles of one file no longer queue
/// for one session on a host with several workers. Each run already uses
/// its worker's intra-op threads.
#[derive(Clone)]
pub struct SharedSession {
    pool: Arc<Pool>,
    path: PathBuf,
    inputs: Vec<String>,
    outputs: Vec<String>,
    pub backend: Backend,
}

struct Pool {
    slots: Vec<Mutex<Session>>,
    next: AtomicUsize,
}

impl Pool {
    /// A free session if there is one, else a wait on the next in turn.
    fn any(&self) -> MutexGuard<'_, Session> {
        for slot in &self.slots {
            match slot.try_lock() {
                Ok(g) => return g,
                Err(TryLockError::Poisoned(p)) => return p.into_inner(),
                Err(TryLockError::WouldBlock) => {}
            }
        }
        let i = self.next.fetch_add(1, Ordering::Relaxed) % self.slots.len();
        self.slot(i)
    }

    fn slot(&self, i: usize) -> MutexGuard<'_, Session> {
        self.slots[i].lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl SharedSession {
    /// `copies` sessions of the model at `path` (at least one).
    pub fn load(
        env: &Environment,
        path: &Path,
        backend: Backend,
        intra_threads: usize,
        copies: usize,
    ) -> Result<SharedSession, ModelError> {
        let sessions = (0..copies.max(1))
            .map(|_| build_session(env, path, backend, intra_threads))
            .collect::<Result<Vec<_>, _>>()?;
        let names = |o: &[ort::value::Outlet]| o.iter().map(|o| o.name().to_string()).collect();
        Ok(SharedSession {
            inputs: names(sessions[0].inputs()),
            outputs: names(sessions[0].outputs()),
            pool: Arc::new(Pool {
                slots: sessions.into_iter().map(Mutex::new).collect(),
                next: AtomicUsize::new(0),
            }),
            path: path.to_path_buf(),
            backend,
        })
    }

    /// How many sessions the pool holds (inferences of this file at once).
    pub fn copies(&self) -> usize {
        self.pool.slots.len()
    }

    /// The graph's output names.
    pub fn outputs(&self) -> &[String] {
        &self.outputs
    }

    /// Whether `other` is this very pool (not merely the same file).
    pub fn same_as(&self, other: &SharedSession) -> bool {
        Arc::ptr_eq(&self.pool, &other.pool)
    }

    /// A generator reading `output`, fed through `input`; both must be in the graph.
    pub fn generator(&self, input: &str, output: &str) -> Result<Generator, ModelError> {
        let has = |names: &[String], want: &str| names.iter().any(|n| n == want);
        if !has(&self.inputs, input) || !has(&self.outputs, output) {
            return Err(ModelError::Runtime(format!(
                "{}: expected input {input:?} and output {output:?}, the graph has inputs {:?} and outputs {:?}",
                self.path.display(),
                self.inputs,
                self.outputs
            )));
        }
        Ok(Generator {
            session: self.clone(),
            input: input.to_string(),
            output: output.to_string(),
            backend: self.backend,
        })
    }

    /// Runs the network on an NCHW float tensor fed to `input`, returning
    /// only `outputs`, in that order, on whichever session is free. ONNX
    /// Runtime 1.31 still runs every node (measured: asking one output of
    /// three costs the same, even with heavy per-output heads); selecting
    /// spares the others' buffers.
    pub fn run(
        &self,
        input: &str,
        x: ArrayView4<f32>,
        outputs: &[&str],
    ) -> Result<Vec<Array4<f32>>, ModelError> {
        run_session(&mut self.pool.any(), input, x, outputs)
    }

    /// [`SharedSession::run`] on session `copy` of the pool (warm-up runs
    /// every one).
    pub fn run_on(
        &self,
        copy: usize,
        input: &str,
        x: ArrayView4<f32>,
        outputs: &[&str],
    ) -> Result<Vec<Array4<f32>>, ModelError> {
        run_session(&mut self.pool.slot(copy), input, x, outputs)
    }
}

fn build_session(
    env: &Environment,
    path: &Path,
    backend: Backend,
    intra_threads: usize,
) -> Result<Session, ModelError> {
    let map = |e: ort::Error<_>| ModelError::Runtime(e.to_string());
    let mut builder = Session::builder(env)?
        .with_optimization_level(GraphOptimizationLevel::All)
        .map_err(map)?;
    if intra_threads > 0 {
        builder = builder.with_intra_threads(intra_threads).map_err(map)?;
    }
    if backend.ep == backend::Ep::Cpu {
        // The process's one CPU arena (see `runtime::shared_cpu_arena`).
        runtime::shared_cpu_arena(env)?;
        builder = builder.with_env_allocators().map_err(map)?;
    }
    // Always name the EP's device: once the OpenVINO plugin is
    // registered, a session that names none may be placed on it.
    let (ep_name, options) = match backend.ep {
        backend::Ep::Openvino => (
            OPENVINO_EP,
            vec![(
                format!("{OPENVINO_EP}.load_config"),
                backend::openvino_load_config(backend.precision, intra_threads),
            )],
        ),
        backend::Ep::Cpu => (CPU_EP, Vec::new()),
    };
    let devices: Vec<_> = runtime::cpu_devices(env, ep_name).collect();
    if devices.is_empty() {
        return Err(ModelError::Backend(format!(
            "ONNX Runtime offers no CPU device for {ep_name}"
        )));
    }
    builder = builder.with_devices(devices, Some(&options)).map_err(map)?;
    builder
        .commit_from_file(path)
        .map_err(|e| ModelError::Runtime(format!("{}: {e}", path.display())))
}

fn run_session(
    session: &mut Session,
    input: &str,
    x: ArrayView4<f32>,
    outputs: &[&str],
) -> Result<Vec<Array4<f32>>, ModelError> {
    let selector = outputs
        .iter()
        .fold(OutputSelector::no_default(), |s, &name| s.with(name));
    let options = RunOptions::new()?.with_outputs(selector);
    let tensor = TensorRef::from_array_view(x)?;
    let values = session.run_with_options(ort::inputs![input => tensor], &options)?;
    outputs
        .iter()
        .map(|&name| {
            let value = values.get(name).ok_or_else(|| {
                ModelError::Runtime(format!("the run returned no output {name:?}"))
            })?;
            let view = value.try_extract_array::<f32>()?;
            let out = view
                .into_dimensionality::<ndarray::Ix4>()
                .map_err(|e| ModelError::Runtime(format!("output {name:?} is not 4-D: {e}")))?;
            Ok(out.to_owned())
        })
        .collect()
}

/// One output of a [`SharedSession`]: what a model entry serves.
pub struct Generator {
    session: SharedSession,
    input: String,
    output: String,
    pub backend: Backend,
}

impl Generator {
    /// Runs the network on an NCHW float tensor; only this generator's
    /// output is asked for.
    pub fn run(&self, input: ArrayView4<f32>) -> Result<Array4<f32>, ModelError> {
        let mut out = self.session.run(&self.input, input, &[&self.output])?;
        Ok(out.pop().expect("one output asked for, one returned"))
    }

    pub fn session(&self) -> &SharedSession {
        &self.session
    }

    pub fn input(&self) -> &str {
        &self.input
    }

    pub fn output(&self) -> &str {
        &self.output
    }
}

/// Image → tensor: float32 NCHW [1, 3, H, W], value = pixel / 127.5 − 1.
pub fn to_tensor(img: &RgbImage) -> Array4<f32> {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let mut t = Array4::<f32>::zeros((1, 3, h, w));
    for (i, px) in img.as_raw().chunks_exact(3).enumerate() {
        let (y, x) = (i / w, i % w);
        for c in 0..3 {
            t[[0, c, y, x]] = px[c] as f32 / 127.5 - 1.0;
        }
    }
    t
}

/// Tensor → image: pixel = (y + 1)·127.5, rounded half up, clamped.
pub fn to_image(t: ArrayView4<f32>) -> Result<RgbImage, ModelError> {
    let (n, c, h, w) = t.dim();
    if n != 1 || c != 3 {
        return Err(ModelError::Runtime(format!(
            "expected an output of shape [1, 3, H, W], got [{n}, {c}, {h}, {w}]"
        )));
    }
    let mut img = RgbImage::new(w as u32, h as u32);
    for (i, px) in img.as_mut().chunks_exact_mut(3).enumerate() {
        let (y, x) = (i / w, i % w);
        for (k, v) in px.iter_mut().enumerate() {
            *v = to_byte(t[[0, k, y, x]]);
        }
    }
    Ok(img)
}

#[inline]
pub fn to_byte(y: f32) -> u8 {
    ((y + 1.0) * 127.5 + 0.5).floor().clamp(0.0, 255.0) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tensor_round_trip_is_exact_for_bytes() {
        let mut img = RgbImage::new(4, 3);
        for (i, v) in img.as_mut().iter_mut().enumerate() {
            *v = (i * 7 % 256) as u8;
        }
        let t = to_tensor(&img);
        assert_eq!(t.dim(), (1, 3, 3, 4));
        assert_eq!(t[[0, 0, 0, 0]], -1.0);
        assert_eq!(t[[0, 1, 0, 0]], 7.0 / 127.5 - 1.0);
        assert_eq!(to_image(t.view()).unwrap(), img);
        assert_eq!(to_byte(-3.0), 0);
        assert_eq!(to_byte(3.0), 255);
        assert_eq!(to_byte(f32::NAN), 0);
    }
}
