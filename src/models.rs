//! The model registry: `models/manifest.json` lists each generator with its
//! style, sizes, tensor names, sketch version, sha256, provenance and
//! measured quality. Loading checks the checksum and the sketch version,
//! creates the session once, and runs the in-process reference check: the
//! golden input (a real sketch) must reproduce the golden output computed by
//! Python onnxruntime at export time within `tolerance`.

use std::path::{Path, PathBuf};

use ndarray::Array4;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::ModelError;
use crate::generator::{self, Generator, SessionOptions};
use crate::sketch::SketchMode;

pub const MANIFEST_FORMAT: &str = "prot2prot-models";
/// Default reference-check tolerance (max |Δ| over the output tensor).
pub const DEFAULT_TOLERANCE: f32 = 1e-4;

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub format: String,
    pub version: u32,
    #[serde(default)]
    pub models: Vec<ModelEntry>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelEntry {
    pub id: String,
    /// Style id, e.g. `chalk`.
    pub style: String,
    pub display_name: String,
    /// What the look is (lighting, materials, colour scheme).
    pub description: String,
    /// Image sizes this model serves.
    pub sizes: Vec<u32>,
    /// ONNX file, relative to the manifest.
    pub file: String,
    pub sha256: String,
    pub input: String,
    pub output: String,
    pub sketch_version: String,
    pub golden: Golden,
    /// How the model was made (data, steps, time, hyper-parameters).
    #[serde(default)]
    pub provenance: serde_json::Value,
    /// Measured quality (SSIM/PSNR on held-out structures).
    #[serde(default)]
    pub quality: serde_json::Value,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Golden {
    /// A sketch PNG, relative to the manifest.
    pub input: String,
    /// The `.npy` float32 NCHW output of Python onnxruntime for it.
    pub output: String,
    #[serde(default = "default_tolerance")]
    pub tolerance: f32,
}

fn default_tolerance() -> f32 {
    DEFAULT_TOLERANCE
}

/// Outcome of the reference check for one model.
#[derive(Clone, Debug, Serialize)]
pub struct ReferenceCheck {
    pub max_abs_diff: f32,
    pub tolerance: f32,
    pub passed: bool,
}

pub struct LoadedModel {
    pub entry: ModelEntry,
    pub sketch_mode: SketchMode,
    pub generator: Generator,
    pub reference: ReferenceCheck,
}

/// A model the registry refused, and why.
#[derive(Debug)]
pub struct Refused {
    pub id: String,
    pub error: ModelError,
}

pub struct Registry {
    pub dir: PathBuf,
    pub models: Vec<LoadedModel>,
    pub refused: Vec<Refused>,
}

pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    let bytes = std::fs::read(path)?;
    Ok(hex::encode(Sha256::digest(&bytes)))
}

impl Manifest {
    pub fn read(dir: &Path) -> Result<Manifest, ModelError> {
        let path = dir.join("manifest.json");
        let err = |message: String| ModelError::Manifest {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(&path).map_err(|e| err(e.to_string()))?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| err(e.to_string()))?;
        if m.format != MANIFEST_FORMAT || m.version != 1 {
            return Err(err(format!(
                "expected format {MANIFEST_FORMAT:?} version 1, found {:?} version {}",
                m.format, m.version
            )));
        }
        Ok(m)
    }
}

impl Registry {
    /// Loads every model of the manifest in `dir`. Models that fail a check
    /// are refused (listed in `refused`), never served.
    pub fn load(
        dir: &Path,
        ort_lib: Option<&Path>,
        opts: SessionOptions,
    ) -> Result<Registry, ModelError> {
        let manifest = Manifest::read(dir)?;
        let mut models = Vec::new();
        let mut refused = Vec::new();
        if manifest.models.is_empty() {
            return Ok(Registry {
                dir: dir.to_path_buf(),
                models,
                refused,
            });
        }
        let env = generator::environment(ort_lib)?;
        for entry in manifest.models {
            let id = entry.id.clone();
            match load_one(dir, env, entry, opts) {
                Ok(m) => models.push(m),
                Err(error) => refused.push(Refused { id, error }),
            }
        }
        Ok(Registry {
            dir: dir.to_path_buf(),
            models,
            refused,
        })
    }

    /// All models loaded and none refused.
    pub fn ready(&self) -> bool {
        !self.models.is_empty() && self.refused.is_empty()
    }

    /// The model serving `style` at `size`.
    pub fn find(&self, style: &str, size: u32) -> Result<&LoadedModel, ModelError> {
        if self.models.is_empty() {
            // Say why nothing is usable: refused models, or none installed.
            if let Some(r) = self.refused.first() {
                return Err(ModelError::Invalid {
                    id: r.id.clone(),
                    message: format!(
                        "refused at load ({} model(s) refused): {}",
                        self.refused.len(),
                        r.error
                    ),
                });
            }
            return Err(ModelError::NoModels {
                dir: self.dir.display().to_string(),
            });
        }
        let of_style: Vec<&LoadedModel> = self
            .models
            .iter()
            .filter(|m| m.entry.style == style)
            .collect();
        if of_style.is_empty() {
            let mut styles: Vec<&str> =
                self.models.iter().map(|m| m.entry.style.as_str()).collect();
            styles.dedup();
            return Err(ModelError::UnknownStyle {
                style: style.to_string(),
                available: styles.join(", "),
            });
        }
        of_style
            .iter()
            .find(|m| m.entry.sizes.contains(&size))
            .copied()
            .ok_or_else(|| {
                let mut sizes: Vec<u32> = of_style
                    .iter()
                    .flat_map(|m| m.entry.sizes.clone())
                    .collect();
                sizes.sort_unstable();
                ModelError::UnsupportedSize {
                    style: style.to_string(),
                    size,
                    available: sizes
                        .iter()
                        .map(u32::to_string)
                        .collect::<Vec<_>>()
                        .join(", "),
                }
            })
    }

    /// Distinct style ids, in manifest order.
    pub fn styles(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for m in &self.models {
            if !out.contains(&m.entry.style.as_str()) {
                out.push(&m.entry.style);
            }
        }
        out
    }
}

fn load_one(
    dir: &Path,
    env: &ort::environment::Environment,
    entry: ModelEntry,
    opts: SessionOptions,
) -> Result<LoadedModel, ModelError> {
    let path = dir.join(&entry.file);
    let invalid = |message: String| ModelError::Invalid {
        id: entry.id.clone(),
        message,
    };
    let actual = sha256_file(&path).map_err(|e| invalid(format!("{}: {e}", path.display())))?;
    if !actual.eq_ignore_ascii_case(&entry.sha256) {
        return Err(ModelError::Checksum {
            id: entry.id.clone(),
            path: path.display().to_string(),
            expected: entry.sha256.clone(),
            actual,
        });
    }
    let sketch_mode = SketchMode::from_version(&entry.sketch_version).ok_or_else(|| {
        ModelError::SketchVersion {
            id: entry.id.clone(),
            model: entry.sketch_version.clone(),
            ours: [SketchMode::Precise, SketchMode::Compat]
                .map(SketchMode::version)
                .join(" or "),
        }
    })?;
    let generator = Generator::load(env, &path, &entry.input, &entry.output, opts)?;
    let reference = reference_check(dir, &entry, &generator)?;
    if !reference.passed {
        return Err(ModelError::ReferenceMismatch {
            id: entry.id.clone(),
            max_abs_diff: reference.max_abs_diff,
            limit: reference.tolerance,
        });
    }
    Ok(LoadedModel {
        entry,
        sketch_mode,
        generator,
        reference,
    })
}

/// Runs the golden input through `generator` and compares with the golden
/// output.
pub fn reference_check(
    dir: &Path,
    entry: &ModelEntry,
    generator: &Generator,
) -> Result<ReferenceCheck, ModelError> {
    let invalid = |message: String| ModelError::Invalid {
        id: entry.id.clone(),
        message,
    };
    let input_path = dir.join(&entry.golden.input);
    let img = image::open(&input_path)
        .map_err(|e| invalid(format!("golden input {}: {e}", input_path.display())))?
        .to_rgb8();
    let output_path = dir.join(&entry.golden.output);
    let expected: Array4<f32> = ndarray_npy::read_npy(&output_path)
        .map_err(|e| invalid(format!("golden output {}: {e}", output_path.display())))?;
    let got = generator.run(generator::to_tensor(&img).view())?;
    if got.dim() != expected.dim() {
        return Err(invalid(format!(
            "golden output has shape {:?}, the model produced {:?}",
            expected.dim(),
            got.dim()
        )));
    }
    let max_abs_diff = got
        .iter()
        .zip(expected.iter())
        .map(|(a, b)| (a - b).abs())
        .fold(
            0.0f32,
            |m, d| if d.is_nan() { f32::INFINITY } else { m.max(d) },
        );
    Ok(ReferenceCheck {
        max_abs_diff,
        tolerance: entry.golden.tolerance,
        passed: max_abs_diff <= entry.golden.tolerance,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn find_explains_why_nothing_is_usable() {
        let empty = Registry {
            dir: "models".into(),
            models: Vec::new(),
            refused: Vec::new(),
        };
        let e = empty.find("chalk", 512).err().unwrap().to_string();
        assert!(e.contains("no product model is installed in models"), "{e}");
        let refused = Registry {
            refused: vec![Refused {
                id: "chalk-512".into(),
                error: ModelError::Invalid {
                    id: "chalk-512".into(),
                    message: "bad".into(),
                },
            }],
            ..empty
        };
        let e = refused.find("chalk", 512).err().unwrap().to_string();
        assert!(
            e.contains("refused at load") && e.contains("chalk-512"),
            "{e}"
        );
    }
}
