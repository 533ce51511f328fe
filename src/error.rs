//! Typed errors. Every message names the input and says what was expected,
//! so a user can act on it; `kind()` lets the HTTP layer map them to status
//! codes without string matching.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum StructureError {
    #[error("{source_name}: cannot read: {message}")]
    Io {
        source_name: String,
        message: String,
    },
    #[error("{source_name}: corrupt or truncated gzip data: {message}")]
    Compression {
        source_name: String,
        message: String,
    },
    #[error("{source_name}: larger than the limit of {limit_bytes} bytes after decompression")]
    TooLarge {
        source_name: String,
        limit_bytes: usize,
    },
    #[error("{source_name}: not a PDB or mmCIF structure, nor BinaryCIF: {detail}")]
    NotAStructure { source_name: String, detail: String },
    #[error("{source_name}: {message}")]
    Parse {
        source_name: String,
        message: String,
    },
    /// A BinaryCIF file that cannot be decoded; `at` says where (the
    /// MessagePack document, a category, a column and its encoding step).
    #[error("{source_name}: BinaryCIF {at}: {problem}")]
    BinaryCif {
        source_name: String,
        at: String,
        problem: BinaryCifProblem,
    },
    #[error("{source_name}: no atoms to draw: {detail}")]
    NoAtoms { source_name: String, detail: String },
    #[error(
        "{source_name}: {atom} has an invalid coordinate {value}; expected finite values within ±100000 Å"
    )]
    BadCoordinate {
        source_name: String,
        atom: String,
        value: String,
    },
    #[error("{source_name}: more than {limit} atoms in one frame")]
    TooManyAtoms { source_name: String, limit: usize },
    #[error("{source_name}: {frames} models, more than the limit of {limit}")]
    TooManyFrames {
        source_name: String,
        frames: usize,
        limit: usize,
    },
    #[error(
        "{source_name}: frame {requested} requested, but the file has {available} frame(s) (numbered from 0)"
    )]
    FrameOutOfRange {
        source_name: String,
        requested: usize,
        available: usize,
    },
}

/// What is wrong at one place of a BinaryCIF file.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum BinaryCifProblem {
    #[error("corrupt or truncated MessagePack: {0}")]
    MessagePack(String),
    #[error("missing {0}")]
    Missing(String),
    #[error("`{field}` should be {expected}, found {found}")]
    WrongType {
        field: String,
        expected: &'static str,
        found: String,
    },
    #[error(
        "unknown encoding kind {0:?}; expected ByteArray, FixedPoint, IntervalQuantization, RunLength, Delta, IntegerPacking or StringArray"
    )]
    UnknownEncoding(String),
    #[error("{found} values, expected {expected}")]
    Length { expected: usize, found: usize },
    #[error("{0}")]
    Invalid(String),
}

#[derive(Debug, Error, PartialEq)]
pub enum ViewportError {
    #[error("viewport is not valid JSON: {0}")]
    Json(String),
    #[error("viewport field `{field}`: {message}")]
    Invalid {
        field: &'static str,
        message: String,
    },
    #[error(
        "viewport rotation is not a proper rotation: max |RᵀR − I| = {orthogonality:.2e}, det = {det:.6} (need ≤ {tolerance:.0e} and det = +1 ± {tolerance:.0e})"
    )]
    NotARotation {
        orthogonality: f32,
        det: f32,
        tolerance: f32,
    },
}

#[derive(Debug, Error)]
pub enum ModelError {
    #[error(
        "ONNX Runtime library not found (looked in: {searched}); run `make setup` or set ORT_DYLIB_PATH to {lib}",
        lib = crate::generator::ORT_LIB_NAME
    )]
    RuntimeNotFound { searched: String },
    #[error("ONNX Runtime: {0}")]
    Runtime(String),
    #[error("execution provider: {0}")]
    Backend(String),
    #[error("model manifest {path}: {message}")]
    Manifest { path: String, message: String },
    #[error(
        "no product model is installed in {dir}: its manifest lists no models. Train and export one (training/README.md), or pass --models DIR"
    )]
    NoModels { dir: String },
    #[error("unknown style {style:?}; available: {available}")]
    UnknownStyle { style: String, available: String },
    #[error("style {style} has no model for size {size}; available sizes: {available}")]
    UnsupportedSize {
        style: String,
        size: u32,
        available: String,
    },
    #[error(
        "model {id}: file {path} has sha256 {actual}, manifest says {expected}; refusing to load"
    )]
    Checksum {
        id: String,
        path: String,
        expected: String,
        actual: String,
    },
    #[error(
        "model {id} was trained on sketch version {model}, but this build draws {ours}; refusing to feed it"
    )]
    SketchVersion {
        id: String,
        model: String,
        ours: String,
    },
    #[error("model {id}: reference check failed on {backend}: {detail}")]
    ReferenceMismatch {
        id: String,
        backend: String,
        detail: String,
    },
    #[error("model {id}: {message}")]
    Invalid { id: String, message: String },
}

#[derive(Debug, Error)]
pub enum Error {
    #[error(transparent)]
    Structure(#[from] StructureError),
    #[error(transparent)]
    Viewport(#[from] ViewportError),
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error("invalid option `{option}`: {message}")]
    Options {
        option: &'static str,
        message: String,
    },
    #[error("image encoding failed: {0}")]
    Encode(String),
}

impl From<ort::Error> for ModelError {
    fn from(e: ort::Error) -> Self {
        ModelError::Runtime(e.to_string())
    }
}

impl From<ort::Error> for Error {
    fn from(e: ort::Error) -> Self {
        Error::Model(e.into())
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
