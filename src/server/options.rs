//! Render options as clients send them (JSON body, multipart `options`
//! part, or GET query), validated into a [`Job`] before any work starts.

use serde::{Deserialize, Serialize};

use super::problem::Problem;
use crate::alpha::Background;
use crate::colorize::Colorize;
use crate::encode::{Encoding, Format};
use crate::selection::{self, ColorBy, Selections};
use crate::structure::Filters;
use crate::viewport::Viewport;

pub use crate::pipeline::{DEFAULT_SIZE, DEFAULT_STYLE};

/// Deserializes JSON, naming the field of an error (``options part, field
/// `waters`: invalid type…``) so a client can tell what to change.
pub fn parse_json<T: serde::de::DeserializeOwned>(
    data: &[u8],
    what: &str,
    problem: fn(String) -> Problem,
) -> Result<T, Problem> {
    let mut de = serde_json::Deserializer::from_slice(data);
    let value = serde_path_to_error::deserialize(&mut de)
        .map_err(|e| problem(field_error(what, e.path(), e.inner())))?;
    de.end().map_err(|e| problem(format!("{what}: {e}")))?;
    Ok(value)
}

/// A JSON render body: `pdb_id` or inline `structure`, and the options.
/// The options are read from the rest of the object (not through serde's
/// `flatten`, which loses the field name of an error).
pub fn parse_json_request(
    data: &[u8],
) -> Result<(Option<String>, Option<String>, RenderOptions), Problem> {
    let value: serde_json::Value = parse_json(data, "JSON body", Problem::bad_request)?;
    let serde_json::Value::Object(mut fields) = value else {
        return Err(Problem::bad_request(
            "JSON body: expected an object with `pdb_id` or `structure` and render options",
        ));
    };
    let mut text = |key: &str| match fields.remove(key) {
        None => Ok(None),
        Some(serde_json::Value::String(s)) => Ok(Some(s)),
        Some(other) => Err(Problem::bad_request(format!(
            "JSON body, field `{key}`: expected a string, got {other}"
        ))),
    };
    let (pdb_id, structure) = (text("pdb_id")?, text("structure")?);
    let options = serde_path_to_error::deserialize(serde_json::Value::Object(fields))
        .map_err(|e| Problem::bad_request(field_error("JSON body", e.path(), e.inner())))?;
    Ok((pdb_id, structure, options))
}

/// The same for a URL query (`?size=big` → ``query, field `size`: …``).
pub fn parse_query<T: serde::de::DeserializeOwned>(query: Option<&str>) -> Result<T, Problem> {
    let q = query.unwrap_or("").as_bytes();
    serde_path_to_error::deserialize(serde_urlencoded::Deserializer::new(form_urlencoded::parse(
        q,
    )))
    .map_err(|e| Problem::invalid_options(field_error("query", e.path(), e.inner())))
}

fn field_error(what: &str, path: &serde_path_to_error::Path, e: &dyn std::fmt::Display) -> String {
    match path.to_string().as_str() {
        "." | "?" => format!("{what}: {e}"),
        field => format!("{what}, field `{field}`: {e}"),
    }
}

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
    /// Tints by selection: an array of entries (or the same JSON as a
    /// string), see `selection::parse_colors`.
    pub colors: Option<serde_json::Value>,
    // Choices are strings here so that a wrong one is reported by name
    // ([`choice`]) from every carrier.
    pub color_by: Option<String>,
    pub background: Option<String>,
    /// Image format; without it the Accept header chooses.
    pub format: Option<String>,
    /// JPEG quality.
    pub quality: Option<u32>,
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
    /// As JSON text.
    pub colors: Option<String>,
    pub color_by: Option<String>,
    pub background: Option<String>,
    pub format: Option<String>,
    pub quality: Option<u32>,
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
            colors: self.colors.map(serde_json::Value::String),
            color_by: self.color_by,
            background: self.background,
            format: self.format,
            quality: self.quality,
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
    pub selections: Selections,
    pub background: Background,
    /// The `format` option; `None` lets the Accept header choose
    /// ([`Job::encoding`]).
    pub format: Option<Format>,
    pub quality: Option<u32>,
}

/// A choice option's value, or an error naming the option and the values
/// it takes.
fn choice<T: clap::ValueEnum>(option: &str, value: Option<&str>) -> Result<Option<T>, Problem> {
    let Some(value) = value else {
        return Ok(None);
    };
    T::from_str(value, false).map(Some).map_err(|_| {
        let names: Vec<String> = T::value_variants()
            .iter()
            .filter_map(|v| v.to_possible_value().map(|p| p.get_name().to_string()))
            .collect();
        Problem::invalid_options(format!(
            "{option}: expected one of {}, got {value:?}",
            names.join(", ")
        ))
    })
}

impl RenderOptions {
    pub fn validate(self, max_size: u32) -> Result<Job, Problem> {
        let color_by: Option<ColorBy> = choice("color_by", self.color_by.as_deref())?;
        let background: Option<Background> = choice("background", self.background.as_deref())?;
        let format: Option<Format> = choice("format", self.format.as_deref())?;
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
        if self.color.is_none()
            && color_by.is_none()
            && (self.color_strength.is_some() || self.color_blend.is_some())
        {
            return Err(Problem::invalid_options(
                "color_strength and color_blend need a color or color_by",
            ));
        }
        let colorize = self
            .color
            .as_deref()
            .map(|c| Colorize::new(c, self.color_strength, self.color_blend))
            .transpose()
            .map_err(|e| Problem::invalid_options(e.to_string()))?;
        let colors = match &self.colors {
            None => Vec::new(),
            Some(serde_json::Value::String(text)) => {
                let value = serde_json::from_str(text).map_err(|e| {
                    Problem::invalid_options(format!("colors is not valid JSON: {e}"))
                })?;
                selection::parse_colors(&value)?
            }
            Some(value) => selection::parse_colors(value)?,
        };
        let selections = Selections {
            color_by: color_by
                .map(|by| selection::color_by(by, self.color_strength, self.color_blend))
                .transpose()?,
            colors,
        };
        let background = background.unwrap_or_default();
        let output = self.output.unwrap_or_default();
        if background == Background::Transparent && output == Output::Sketch {
            return Err(Problem::invalid_options(
                "background transparent applies to output render (a sketch is the generator's input, drawn on black)",
            ));
        }
        if let Some(format) = format {
            let encoding = Encoding::new(format, self.quality)?;
            if background == Background::Transparent && !encoding.format.has_alpha() {
                return Err(Problem::invalid_options(
                    "format jpeg has no alpha channel: a transparent background needs format png or webp",
                ));
            }
        }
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
            output,
            selections,
            background,
            format,
            quality: self.quality,
        })
    }
}

/// Specificity of an Accept media range for a format's media type: 3
/// exact, 2 `image/*`, 1 `*/*`, 0 no match.
fn specificity(range: &str, media_type: &str) -> u8 {
    match range {
        "*/*" => 1,
        "image/*" => 2,
        r if r == media_type => 3,
        _ => 0,
    }
}

/// Content negotiation (RFC 9110 §12.5.1): each format takes the q of the
/// most specific range matching it; the highest q wins, ties going to a
/// format named explicitly, then in [`Format::ALL`] order (PNG first, so
/// `*/*` and `image/*` give PNG). No header is `*/*`. `None` when nothing
/// `allowed` is acceptable.
pub fn negotiate(accept: Option<&str>, allowed: impl Fn(Format) -> bool) -> Option<Format> {
    let ranges: Vec<(String, f32)> = accept
        .unwrap_or("*/*")
        .split(',')
        .filter_map(|item| {
            let mut parts = item.split(';');
            let range = parts.next()?.trim().to_ascii_lowercase();
            let q = parts
                .filter_map(|p| p.trim().strip_prefix("q="))
                .find_map(|q| q.trim().parse::<f32>().ok())
                .unwrap_or(1.0);
            (!range.is_empty()).then_some((range, q))
        })
        .collect();
    Format::ALL
        .into_iter()
        .filter(|f| allowed(*f))
        .filter_map(|f| {
            let (spec, q) = ranges
                .iter()
                .map(|(r, q)| (specificity(r, f.media_type()), *q))
                .filter(|(spec, _)| *spec > 0)
                .max_by_key(|(spec, _)| *spec)?;
            (q > 0.0).then_some((f, spec == 3, q))
        })
        // max_by keeps the last of equals: iterate in reverse preference.
        .rev()
        .max_by(|a, b| {
            (a.2, a.1)
                .partial_cmp(&(b.2, b.1))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .map(|(f, _, _)| f)
}

impl Job {
    /// The encoding: the `format` option, else the best the Accept header
    /// allows (only formats with alpha for a transparent background).
    pub fn encoding(&self, accept: Option<&str>) -> Result<Encoding, Problem> {
        let transparent = self.background == Background::Transparent;
        let format = match self.format {
            Some(f) => f,
            None => negotiate(accept, |f| !transparent || f.has_alpha()).ok_or_else(|| {
                let offered: Vec<&str> = Format::ALL
                    .into_iter()
                    .filter(|f| !transparent || f.has_alpha())
                    .map(Format::media_type)
                    .collect();
                Problem::not_acceptable(format!(
                    "Accept {:?} allows none of {}{}; accept one of them, or send the format option",
                    accept.unwrap_or(""),
                    offered.join(", "),
                    if transparent { " (a transparent background needs alpha: no JPEG)" } else { "" }
                ))
            })?,
        };
        Ok(Encoding::new(format, self.quality)?)
    }

    /// Canonical form of everything that changes the image, for cache keys
    /// and ETags (the encoding is hashed beside it).
    pub fn canonical(&self) -> String {
        serde_json::json!({
            "style": self.style,
            "size": self.size,
            "viewport": self.viewport.to_json(),
            "color": self.colorize.map(|c| (c.color, c.strength.to_bits(), c.blend.to_bits())),
            "selections": self.selections,
            "background": self.background,
            "filters": self.filters,
            "frame": self.frame,
            "output": self.output,
        })
        .to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accept_chooses_the_format() {
        let any = |_: Format| true;
        let alpha = |f: Format| f.has_alpha();
        assert_eq!(negotiate(None, any), Some(Format::Png));
        assert_eq!(negotiate(Some("*/*"), any), Some(Format::Png));
        assert_eq!(negotiate(Some("image/*"), any), Some(Format::Png));
        assert_eq!(negotiate(Some("image/jpeg"), any), Some(Format::Jpeg));
        assert_eq!(negotiate(Some("IMAGE/WEBP"), any), Some(Format::Webp));
        // A browser's image Accept: WebP is named, PNG only by wildcard.
        let browser = "image/avif,image/webp,image/apng,image/svg+xml,image/*,*/*;q=0.8";
        assert_eq!(negotiate(Some(browser), any), Some(Format::Webp));
        assert_eq!(
            negotiate(Some("image/png;q=0.5, image/jpeg"), any),
            Some(Format::Jpeg)
        );
        assert_eq!(
            negotiate(Some("image/*, image/png;q=0"), any),
            Some(Format::Webp)
        );
        assert_eq!(negotiate(Some("text/html"), any), None);
        assert_eq!(negotiate(Some("application/json, text/*"), any), None);
        assert_eq!(negotiate(Some("image/jpeg"), alpha), None);
        assert_eq!(
            negotiate(Some("image/jpeg, */*;q=0.1"), alpha),
            Some(Format::Png)
        );
    }
}
