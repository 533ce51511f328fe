//! Render options as clients send them (JSON body, multipart `options`
//! part, or GET query), validated into a [`Job`] before any work starts.

use serde::{Deserialize, Serialize};

use super::problem::Problem;
use crate::colorize::Colorize;
use crate::structure::Filters;
use crate::viewport::Viewport;

pub use crate::pipeline::{DEFAULT_SIZE, DEFAULT_STYLE};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Output {
    #[default]
    Render,
    Sketch,
}

/// Options of a render request; every field is optional.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderOptions {
    /// The web app's viewport (object, or the same JSON as a string).
    pub viewport: Option<serde_json::Value>,
    pub style: Option<String>,
    pub size: Option<u32>,
    pub color: Option<String>,
    pub color_strength: Option<f32>,
    pub color_blend: Option<f32>,
    pub waters: Option<bool>,
    pub hydrogens: Option<bool>,
    pub hetero: Option<bool>,
    pub chains: Option<Vec<String>>,
    pub frame: Option<usize>,
    pub output: Option<Output>,
}

/// JSON request body: a structure (by ID or inline text) plus options.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JsonRequest {
    pub pdb_id: Option<String>,
    pub structure: Option<String>,
    #[serde(flatten)]
    pub options: RenderOptions,
}

/// GET query: the same options, flat (viewport as JSON text, chains
/// comma-separated).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Query {
    pub pdb_id: String,
    pub viewport: Option<String>,
    pub style: Option<String>,
    pub size: Option<u32>,
    pub color: Option<String>,
    pub color_strength: Option<f32>,
    pub color_blend: Option<f32>,
    pub waters: Option<bool>,
    pub hydrogens: Option<bool>,
    pub hetero: Option<bool>,
    pub chains: Option<String>,
    pub frame: Option<usize>,
    pub output: Option<Output>,
}

impl Query {
    pub fn into_parts(self) -> (String, RenderOptions) {
        let opts = RenderOptions {
            viewport: self.viewport.map(serde_json::Value::String),
            style: self.style,
            size: self.size,
            color: self.color,
            color_strength: self.color_strength,
            color_blend: self.color_blend,
            waters: self.waters,
            hydrogens: self.hydrogens,
            hetero: self.hetero,
            chains: self.chains.map(|c| {
                c.split(',')
                    .map(|s| s.trim().to_string())
                    .filter(|s| !s.is_empty())
                    .collect()
            }),
            frame: self.frame,
            output: self.output,
        };
        (self.pdb_id, opts)
    }
}

/// Validated options.
#[derive(Clone, Debug)]
pub struct Job {
    pub style: String,
    pub size: u32,
    pub viewport: Viewport,
    pub colorize: Option<Colorize>,
    pub filters: Filters,
    pub frame: usize,
    pub output: Output,
}

impl RenderOptions {
    pub fn validate(self, max_size: u32) -> Result<Job, Problem> {
        let viewport = match &self.viewport {
            None => Ok(Viewport::default()),
            Some(serde_json::Value::String(s)) => Viewport::parse(s),
            Some(v @ serde_json::Value::Object(_)) => Viewport::parse(&v.to_string()),
            Some(other) => {
                return Err(Problem::invalid_options(format!(
                    "viewport must be an object or a JSON string, got {other}"
                )));
            }
        }
        .map_err(|e| Problem::invalid_options(e.to_string()))?;
        let size = self.size.unwrap_or(DEFAULT_SIZE);
        let smallest = *crate::pipeline::SKETCH_SIZES.start();
        if !(smallest..=max_size).contains(&size) {
            return Err(Problem::invalid_options(format!(
                "size must be between {smallest} and {max_size} pixels, got {size}"
            )));
        }
        if self.color.is_none() && (self.color_strength.is_some() || self.color_blend.is_some()) {
            return Err(Problem::invalid_options(
                "color_strength and color_blend need a color",
            ));
        }
        let colorize = self
            .color
            .as_deref()
            .map(|c| Colorize::new(c, self.color_strength, self.color_blend))
            .transpose()
            .map_err(|e| Problem::invalid_options(e.to_string()))?;
        let defaults = Filters::default();
        Ok(Job {
            style: self.style.unwrap_or_else(|| DEFAULT_STYLE.to_string()),
            size,
            viewport,
            colorize,
            filters: Filters {
                waters: self.waters.unwrap_or(defaults.waters),
                hydrogens: self.hydrogens.unwrap_or(defaults.hydrogens),
                hetero: self.hetero.unwrap_or(defaults.hetero),
                chains: self.chains,
            },
            frame: self.frame.unwrap_or(0),
            output: self.output.unwrap_or_default(),
        })
    }
}

impl Job {
    /// Canonical form of everything that changes the image, for cache keys
    /// and ETags.
    pub fn canonical(&self) -> String {
        serde_json::json!({
            "style": self.style,
            "size": self.size,
            "viewport": self.viewport.to_json(),
            "color": self.colorize.map(|c| (c.color, c.strength.to_bits(), c.blend.to_bits())),
            "filters": self.filters,
            "frame": self.frame,
            "output": self.output,
        })
        .to_string()
    }
}
