//! Prot2Prot: photorealistic images of macromolecules from a simple
//! "sketch" of atom discs and a trained pix2pix generator (ONNX).
//!
//! Stages, one module each: [`structure`] (PDB/mmCIF input) → [`viewport`]
//! and [`scene`] (camera; geometry in [`geometry`]) → [`sketch`] →
//! [`generator`] (ONNX Runtime; models in [`models`]) → [`colorize`]
//! (selections in [`selection`]) → [`floor`] (chalk_shadow's ground
//! shadow) → [`alpha`] (transparent backgrounds) →
//! [`encode`] (PNG, WebP, JPEG). [`pipeline`] strings them together for every caller;
//! [`animation`] plans frames and renders each through it. The HTTP
//! service (`server`) is the default feature `server`; without it nothing
//! here depends on an HTTP stack.

// Per-channel loops (`for k in 0..3`) read clearer than zipped iterators
// in the pixel code.
#![allow(clippy::needless_range_loop)]

pub mod alpha;
pub mod animation;
pub mod batch;
pub mod colorize;
pub mod encode;
pub mod error;
pub mod floor;
pub mod generator;
pub mod geometry;
pub mod models;
pub mod pipeline;
pub mod scene;
pub mod selection;
#[cfg(feature = "server")]
pub mod server;
pub mod sketch;
pub mod structure;
pub mod viewport;

pub use error::{Error, Result};
