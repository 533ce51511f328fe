//! The generator stage: ONNX Runtime, loaded dynamically from the shared
//! library of the PyPI `onnxruntime==1.31.1` wheel, one session per model,
//! and the tensor conversions of the original (NCHW, x/127.5 − 1, and back
//! to bytes with clamping).

use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use image::RgbImage;
use ndarray::{Array4, ArrayView4};
use ort::environment::Environment;
use ort::session::Session;
use ort::session::builder::GraphOptimizationLevel;
use ort::value::TensorRef;

use crate::error::ModelError;

/// The ONNX Runtime release this build is written and tested against.
pub const ORT_LIB_NAME: &str = "libonnxruntime.so.1.31.1";

static ENVIRONMENT: OnceLock<Result<Environment, String>> = OnceLock::new();

/// Where to look for the ONNX Runtime library, in order: an explicit path,
/// `ORT_DYLIB_PATH`, next to the executable (and its `lib/`), the project's
/// `.venv` (made by `make setup`) from the working directory or the
/// executable's ancestors, and `/usr/local/lib` (the Docker image).
pub fn runtime_candidates(explicit: Option<&Path>) -> Vec<PathBuf> {
    let mut c = Vec::new();
    if let Some(p) = explicit {
        c.push(p.to_path_buf());
        return c;
    }
    if let Some(p) = std::env::var_os("ORT_DYLIB_PATH") {
        c.push(PathBuf::from(p));
        return c;
    }
    let venv = Path::new(".venv/lib/python3.11/site-packages/onnxruntime/capi").join(ORT_LIB_NAME);
    if let Ok(exe) = std::env::current_exe() {
        if let Some(dir) = exe.parent() {
            c.push(dir.join(ORT_LIB_NAME));
            c.push(dir.join("lib").join(ORT_LIB_NAME));
            c.extend(dir.ancestors().skip(1).take(4).map(|a| a.join(&venv)));
        }
    }
    if let Ok(cwd) = std::env::current_dir() {
        c.push(cwd.join(&venv));
    }
    c.push(Path::new("/usr/local/lib").join(ORT_LIB_NAME));
    c
}

/// Loads ONNX Runtime once per process and returns its environment.
pub fn environment(explicit_lib: Option<&Path>) -> Result<&'static Environment, ModelError> {
    let result = ENVIRONMENT.get_or_init(|| {
        let candidates = runtime_candidates(explicit_lib);
        let Some(lib) = candidates.iter().find(|p| p.is_file()) else {
            return Err(ModelError::RuntimeNotFound {
                searched: candidates
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
            }
            .to_string());
        };
        ort::init_from(lib)
            .map_err(|e| format!("cannot load {}: {e}", lib.display()))?
            .with_name("prot2prot")
            .build()
            .map_err(|e| e.to_string())
    });
    result.as_ref().map_err(|e| ModelError::Runtime(e.clone()))
}

/// Session settings.
#[derive(Clone, Copy, Debug, Default)]
pub struct SessionOptions {
    /// Threads for one inference; 0 lets ONNX Runtime use all cores.
    pub intra_threads: usize,
}

/// One ONNX session, created once and reused. `Session::run` needs
/// exclusive access, so concurrent callers take turns; each run already
/// uses all intra-op threads.
pub struct Generator {
    session: Mutex<Session>,
    input: String,
    output: String,
}

impl Generator {
    pub fn load(
        env: &Environment,
        path: &Path,
        input: &str,
        output: &str,
        opts: SessionOptions,
    ) -> Result<Generator, ModelError> {
        let map = |e: ort::Error<_>| ModelError::Runtime(e.to_string());
        let mut builder = Session::builder(env)?
            .with_optimization_level(GraphOptimizationLevel::All)
            .map_err(map)?;
        if opts.intra_threads > 0 {
            builder = builder
                .with_intra_threads(opts.intra_threads)
                .map_err(map)?;
        }
        let session = builder
            .commit_from_file(path)
            .map_err(|e| ModelError::Runtime(format!("{}: {e}", path.display())))?;
        let has = |names: Vec<&str>, want: &str| names.contains(&want);
        if !has(session.inputs().iter().map(|o| o.name()).collect(), input)
            || !has(session.outputs().iter().map(|o| o.name()).collect(), output)
        {
            return Err(ModelError::Runtime(format!(
                "{}: expected input {input:?} and output {output:?}, the graph has inputs {:?} and outputs {:?}",
                path.display(),
                session
                    .inputs()
                    .iter()
                    .map(|o| o.name())
                    .collect::<Vec<_>>(),
                session
                    .outputs()
                    .iter()
                    .map(|o| o.name())
                    .collect::<Vec<_>>()
            )));
        }
        Ok(Generator {
            session: Mutex::new(session),
            input: input.to_string(),
            output: output.to_string(),
        })
    }

    /// Runs the network on an NCHW float tensor.
    pub fn run(&self, input: ArrayView4<f32>) -> Result<Array4<f32>, ModelError> {
        let tensor = TensorRef::from_array_view(input)?;
        let mut session = self
            .session
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let outputs = session.run(ort::inputs![self.input.as_str() => tensor])?;
        let view = outputs[self.output.as_str()].try_extract_array::<f32>()?;
        let out = view
            .into_dimensionality::<ndarray::Ix4>()
            .map_err(|e| ModelError::Runtime(format!("output is not 4-D: {e}")))?;
        Ok(out.to_owned())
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
