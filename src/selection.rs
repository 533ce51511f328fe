//! Colour by selection: `colors` entries (chains, residue ranges or
//! elements, each with its own tint) and `color_by: chain` (a colour-blind
//! safe palette). Against a frame they resolve into selection groups: each
//! atom in at most one, that of the last entry selecting it (`color_by`
//! comes first, so entries go over it). The sketch draws one mask per group
//! (`sketch::Groups`), and `colorize` tints each with the original formula.

use serde::{Deserialize, Serialize};

use crate::colorize::{self, Colorize, Field};
use crate::error::Error;
use crate::structure::{Element, Frame};

/// Most `colors` entries in one request (each costs a mask and a blur).
pub const MAX_ENTRIES: usize = 32;

/// `color_by: chain` colours, chain k (in file order) taking entry
/// k mod 7: the Okabe–Ito palette (Okabe & Ito 2008, "Color Universal
/// Design"), distinguishable under every common colour-vision deficiency,
/// without its black (tints are mixed into shading, black would only
/// darken). Orange, sky blue, bluish green, yellow, blue, vermillion,
/// reddish purple.
pub const CHAIN_PALETTE: [[u8; 3]; 7] = [
    [0xE6, 0x9F, 0x00],
    [0x56, 0xB4, 0xE9],
    [0x00, 0x9E, 0x73],
    [0xF0, 0xE4, 0x42],
    [0x00, 0x72, 0xB2],
    [0xD5, 0x5E, 0x00],
    [0xCC, 0x79, 0xA7],
];

/// What `color_by` colours by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum ColorBy {
    /// Each chain its own colour from [`CHAIN_PALETTE`].
    Chain,
}

/// A residue range of one chain, inclusive (author numbering).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ResidueRange {
    pub chain: String,
    pub start: i32,
    pub end: i32,
}

/// Which atoms a `colors` entry selects.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Selector {
    Chains(Vec<String>),
    Residues(Vec<ResidueRange>),
    Elements(Vec<Element>),
}

/// One `colors` entry: its atoms and their tint.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SelectionColor {
    pub selector: Selector,
    pub tint: Colorize,
}

/// Everything a request colours by selection.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Selections {
    /// `color_by`, with the strength and blend of its tints.
    pub color_by: Option<(ColorBy, f32, f32)>,
    /// `colors` entries, in order (later over earlier).
    pub colors: Vec<SelectionColor>,
}

/// Selection groups of one frame: group g (1-based) of atom i is
/// `of_atom[i]`, tinted with `tints[g − 1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Resolved {
    pub of_atom: Vec<u8>,
    pub tints: Vec<Colorize>,
}

/// An option error at `path` (e.g. `colors[1].residues`).
fn bad(path: &str, message: impl std::fmt::Display) -> Error {
    Error::Options {
        option: "colors",
        message: format!("{path}: {message}"),
    }
}

const SELECTORS: [&str; 3] = ["chains", "residues", "elements"];
const ENTRY_FIELDS: [&str; 6] = [
    "chains", "residues", "elements", "color", "strength", "blend",
];

/// Parses the `colors` option: an array of entries, each one selector
/// (`chains`: array of chain ids; `residues`: "CHAIN:START-END", several
/// comma-separated; `elements`: array of symbols) plus `color` and
/// optional `strength` and `blend`. Errors name the entry and field.
pub fn parse_colors(value: &serde_json::Value) -> Result<Vec<SelectionColor>, Error> {
    let entries = value.as_array().ok_or_else(|| {
        bad(
            "colors",
            format!("expected an array of entries, got {value}"),
        )
    })?;
    if entries.len() > MAX_ENTRIES {
        return Err(bad(
            "colors",
            format!(
                "{} entries; at most {MAX_ENTRIES} are allowed",
                entries.len()
            ),
        ));
    }
    entries
        .iter()
        .enumerate()
        .map(|(i, e)| parse_entry(&format!("colors[{i}]"), e))
        .collect()
}

fn parse_entry(path: &str, entry: &serde_json::Value) -> Result<SelectionColor, Error> {
    let obj = entry.as_object().ok_or_else(|| {
        bad(
            path,
            format!(
                r##"expected an object like {{"chains": ["A"], "color": "#e41a1c"}}, got {entry}"##
            ),
        )
    })?;
    if let Some(k) = obj.keys().find(|k| !ENTRY_FIELDS.contains(&k.as_str())) {
        return Err(bad(
            path,
            format!(
                "unknown field `{k}`; expected one of {}",
                ENTRY_FIELDS.join(", ")
            ),
        ));
    }
    let given: Vec<&str> = SELECTORS
        .into_iter()
        .filter(|s| obj.contains_key(*s))
        .collect();
    let selector = match given.as_slice() {
        ["chains"] => Selector::Chains(strings(
            &format!("{path}.chains"),
            &obj["chains"],
            "chain ids",
        )?),
        ["residues"] => Selector::Residues(parse_residues(
            &format!("{path}.residues"),
            &obj["residues"],
        )?),
        ["elements"] => {
            let field = format!("{path}.elements");
            Selector::Elements(
                strings(&field, &obj["elements"], "element symbols")?
                    .iter()
                    .map(|s| {
                        Element::new(s).ok_or_else(|| {
                            bad(
                                &field,
                                format!(r#"expected element symbols like "C" or "FE", got {s:?}"#),
                            )
                        })
                    })
                    .collect::<Result<_, _>>()?,
            )
        }
        _ => {
            return Err(bad(
                path,
                format!(
                    "give exactly one of chains, residues or elements, got {}",
                    if given.is_empty() {
                        "none".to_string()
                    } else {
                        given.join(" and ")
                    }
                ),
            ));
        }
    };
    let color = match obj.get("color") {
        Some(serde_json::Value::String(s)) => s.as_str(),
        Some(other) => {
            return Err(bad(
                &format!("{path}.color"),
                format!("expected a hex colour string like \"#e41a1c\", got {other}"),
            ));
        }
        None => return Err(bad(path, "missing `color` (a hex colour like \"#e41a1c\")")),
    };
    let number = |field: &str| -> Result<Option<f32>, Error> {
        match obj.get(field) {
            None => Ok(None),
            Some(v) => v.as_f64().map(|x| Some(x as f32)).ok_or_else(|| {
                bad(
                    &format!("{path}.{field}"),
                    format!("expected a number, got {v}"),
                )
            }),
        }
    };
    let tint = Colorize::checked(color, number("strength")?, number("blend")?).map_err(
        |(field, message)| {
            // An entry's own names for the inputs.
            let name = match field {
                Field::Color => "color",
                Field::Strength => "strength",
                Field::Blend => "blend",
            };
            bad(&format!("{path}.{name}"), message)
        },
    )?;
    Ok(SelectionColor { selector, tint })
}

/// A non-empty array of non-empty strings.
fn strings(path: &str, v: &serde_json::Value, what: &str) -> Result<Vec<String>, Error> {
    let expected = || {
        bad(
            path,
            format!("expected a non-empty array of {what}, got {v}"),
        )
    };
    let items = v
        .as_array()
        .filter(|a| !a.is_empty())
        .ok_or_else(expected)?;
    items
        .iter()
        .map(|s| {
            s.as_str()
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(str::to_string)
                .ok_or_else(expected)
        })
        .collect()
}

/// "CHAIN:START-END" (or "CHAIN:N"), comma-separated; numbers may be
/// negative ("A:-5-10").
fn parse_residues(path: &str, v: &serde_json::Value) -> Result<Vec<ResidueRange>, Error> {
    let text = v.as_str().ok_or_else(|| {
        bad(
            path,
            format!("expected a string like \"B:10-45\" (comma-separated for several), got {v}"),
        )
    })?;
    text.split(',')
        .map(|part| {
            let part = part.trim();
            let expected = || bad(path, format!("expected CHAIN:START-END, got {part:?}"));
            let (chain, range) = part.split_once(':').ok_or_else(expected)?;
            let (chain, range) = (chain.trim(), range.trim());
            if chain.is_empty() {
                return Err(expected());
            }
            // The separator is the first '-' after the first character (a
            // leading '-' is the start's sign).
            let (start, end) = match range.get(1..).and_then(|r| r.find('-')) {
                Some(i) => (&range[..i + 1], &range[i + 2..]),
                None => (range, range),
            };
            let number = |s: &str| s.trim().parse::<i32>().map_err(|_| expected());
            let (start, end) = (number(start)?, number(end)?);
            if start > end {
                return Err(bad(
                    path,
                    format!("{part:?}: START {start} is after END {end}"),
                ));
            }
            Ok(ResidueRange {
                chain: chain.to_string(),
                start,
                end,
            })
        })
        .collect()
}

impl Selections {
    pub fn is_empty(&self) -> bool {
        self.color_by.is_none() && self.colors.is_empty()
    }

    /// The frame's selection groups (`None` when nothing is selected).
    /// Groups that select no atom are left out. A chain that the frame
    /// does not have is an error naming the entry.
    pub fn resolve(&self, frame: &Frame) -> Result<Option<Resolved>, Error> {
        if self.is_empty() {
            return Ok(None);
        }
        let mut of_atom = vec![0u8; frame.len()];
        let mut tints: Vec<Colorize> = Vec::new();
        if let Some((ColorBy::Chain, strength, blend)) = self.color_by {
            let used = frame.chain_ids.len().min(CHAIN_PALETTE.len());
            tints.extend(CHAIN_PALETTE[..used].iter().map(|&color| Colorize {
                color,
                strength,
                blend,
            }));
            for (g, &chain) in of_atom.iter_mut().zip(&frame.chains) {
                *g = (chain as usize % CHAIN_PALETTE.len()) as u8 + 1;
            }
        }
        let chain_index = |path: String, id: &str| -> Result<u32, Error> {
            frame
                .chain_ids
                .iter()
                .position(|c| c == id)
                .map(|i| i as u32)
                .ok_or_else(|| {
                    bad(
                        &path,
                        format!(
                            "chain {id:?} is not among the structure's loaded chains ({})",
                            frame.chain_ids.join(", ")
                        ),
                    )
                })
        };
        for (k, entry) in self.colors.iter().enumerate() {
            tints.push(entry.tint);
            let group = tints.len() as u8;
            let mut assign = |selected: &dyn Fn(usize) -> bool| {
                for (i, g) in of_atom.iter_mut().enumerate() {
                    if selected(i) {
                        *g = group;
                    }
                }
            };
            match &entry.selector {
                Selector::Chains(ids) => {
                    let wanted = ids
                        .iter()
                        .map(|id| chain_index(format!("colors[{k}].chains"), id))
                        .collect::<Result<Vec<_>, _>>()?;
                    assign(&|i| wanted.contains(&frame.chains[i]));
                }
                Selector::Residues(ranges) => {
                    let wanted = ranges
                        .iter()
                        .map(|r| Ok((chain_index(format!("colors[{k}].residues"), &r.chain)?, r)))
                        .collect::<Result<Vec<_>, Error>>()?;
                    assign(&|i| {
                        let (chain, number) = (frame.chains[i], frame.residues[i]);
                        wanted
                            .iter()
                            .any(|(c, r)| *c == chain && (r.start..=r.end).contains(&number))
                    });
                }
                Selector::Elements(elements) => {
                    assign(&|i| elements.contains(&frame.elements[i]));
                }
            }
        }
        Ok(Some(drop_empty_groups(of_atom, tints)))
    }
}

/// Renumbers the groups that hold atoms 1..=n, in order.
fn drop_empty_groups(mut of_atom: Vec<u8>, tints: Vec<Colorize>) -> Resolved {
    let mut used = vec![false; tints.len() + 1];
    for &g in &of_atom {
        used[g as usize] = true;
    }
    let mut renumber = vec![0u8; tints.len() + 1];
    let mut kept = Vec::new();
    for (g, tint) in tints.into_iter().enumerate() {
        if used[g + 1] {
            kept.push(tint);
            renumber[g + 1] = kept.len() as u8;
        }
    }
    for g in &mut of_atom {
        *g = renumber[*g as usize];
    }
    Resolved {
        of_atom,
        tints: kept,
    }
}

/// The `color_by` option with the whole-molecule strength and blend
/// options (`color_strength`, `color_blend`), which it shares.
pub fn color_by(
    by: ColorBy,
    strength: Option<f32>,
    blend: Option<f32>,
) -> Result<(ColorBy, f32, f32), Error> {
    let (strength, blend) =
        colorize::strength_and_blend(strength, blend).map_err(|(field, message)| {
            Error::Options {
                option: field.option(),
                message,
            }
        })?;
    Ok((by, strength, blend))
}

#[cfg(test)]
mod tests {
    use glam::Vec3;
    use serde_json::json;

    use super::*;

    fn message(e: Error) -> String {
        e.to_string()
    }

    #[test]
    fn parses_each_selector_with_defaults_and_bounds() {
        let c = parse_colors(&json!([
            {"chains": ["A", "B"], "color": "#e41a1c"},
            {"residues": "B:10-45, C:-5--1,D:7", "color": "00f", "strength": 1, "blend": 0},
            {"elements": ["c", "Fe"], "color": "#00ff00"},
        ]))
        .unwrap();
        assert_eq!(
            c[0].selector,
            Selector::Chains(vec!["A".into(), "B".into()])
        );
        assert_eq!(c[0].tint.color, [0xe4, 0x1a, 0x1c]);
        assert_eq!(c[0].tint.strength, colorize::DEFAULT_STRENGTH);
        let range = |chain: &str, start, end| ResidueRange {
            chain: chain.into(),
            start,
            end,
        };
        assert_eq!(
            c[1].selector,
            Selector::Residues(vec![
                range("B", 10, 45),
                range("C", -5, -1),
                range("D", 7, 7)
            ])
        );
        assert_eq!((c[1].tint.strength, c[1].tint.blend), (1.0, 0.0));
        assert_eq!(
            c[2].selector,
            Selector::Elements(vec![
                Element::new("C").unwrap(),
                Element::new("FE").unwrap()
            ])
        );
    }

    #[test]
    fn bad_entries_name_the_field_and_what_was_expected() {
        let err = |v: serde_json::Value| message(parse_colors(&v).unwrap_err());
        assert!(
            err(json!([{"chains": ["A"], "color": "#fff"}, {"residues": "B10", "color": "#fff"}]))
                .contains(r#"colors[1].residues: expected CHAIN:START-END, got "B10""#)
        );
        assert!(
            err(json!([{"residues": "B:45-10", "color": "#fff"}]))
                .contains("START 45 is after END 10")
        );
        assert!(
            err(json!([{"residues": ":1-2", "color": "#fff"}]))
                .contains("colors[0].residues: expected")
        );
        assert!(
            err(json!([{"chains": "A", "color": "#fff"}]))
                .contains("colors[0].chains: expected a non-empty array")
        );
        assert!(err(json!([{"chains": [], "color": "#fff"}])).contains("colors[0].chains"));
        assert!(
            err(json!([{"elements": ["Xyz"], "color": "#fff"}])).contains("colors[0].elements")
        );
        assert!(err(json!([{"color": "#fff"}])).contains("colors[0]: give exactly one of"));
        assert!(
            err(json!([{"chains": ["A"], "elements": ["C"], "color": "#fff"}]))
                .contains("chains and elements")
        );
        assert!(err(json!([{"chains": ["A"]}])).contains("colors[0]: missing `color`"));
        assert!(
            err(json!([{"chains": ["A"], "color": "red"}]))
                .contains("colors[0].color: expected a hex colour")
        );
        assert!(
            err(json!([{"chains": ["A"], "color": "#fff", "strength": 2}]))
                .contains("colors[0].strength: must be between 0 and 1")
        );
        assert!(
            err(json!([{"chains": ["A"], "color": "#fff", "blend": "x"}]))
                .contains("colors[0].blend: expected a number")
        );
        assert!(
            err(json!([{"chain": ["A"], "color": "#fff"}]))
                .contains("colors[0]: unknown field `chain`")
        );
        assert!(err(json!({"chains": ["A"]})).contains("colors: expected an array"));
        assert!(err(json!([5])).contains("colors[0]: expected an object"));
        let many: Vec<_> = (0..=MAX_ENTRIES)
            .map(|_| json!({"chains": ["A"], "color": "#fff"}))
            .collect();
        assert!(err(json!(many)).contains("at most"));
    }

    /// Chains A (residues 1–3), B (residues 1–2), then A again; elements vary.
    fn frame() -> Frame {
        let mut f = Frame::default();
        for (chain, residue, el) in [
            ("A", 1, "C"),
            ("A", 2, "N"),
            ("A", 3, "C"),
            ("B", 1, "O"),
            ("B", 2, "C"),
            ("A", 4, "S"),
        ] {
            f.push(Vec3::ZERO, Element::new(el).unwrap(), chain, residue);
        }
        f
    }

    #[test]
    fn later_entries_win_and_empty_groups_are_dropped() {
        let colors = parse_colors(&json!([
            {"chains": ["A"], "color": "#f00"},
            {"elements": ["SE"], "color": "#0f0"},
            {"residues": "A:2-3,B:2-9", "color": "#00f"},
            {"elements": ["C"], "color": "#ff0"},
        ]))
        .unwrap();
        let s = Selections {
            color_by: None,
            colors,
        };
        let r = s.resolve(&frame()).unwrap().unwrap();
        // Group 1: chain A; SE selects nothing (dropped); 2: the residues;
        // 3: carbons, over the rest.
        assert_eq!(r.of_atom, vec![3, 2, 3, 0, 3, 1]);
        let colors: Vec<_> = r.tints.iter().map(|t| t.color).collect();
        assert_eq!(colors, vec![[255, 0, 0], [0, 0, 255], [255, 255, 0]]);
    }

    #[test]
    fn color_by_chain_uses_the_palette_and_entries_go_over_it() {
        let s = Selections {
            color_by: Some(color_by(ColorBy::Chain, Some(0.7), None).unwrap()),
            colors: parse_colors(&json!([{"elements": ["S"], "color": "#000"}])).unwrap(),
        };
        let r = s.resolve(&frame()).unwrap().unwrap();
        assert_eq!(r.of_atom, vec![1, 1, 1, 2, 2, 3]);
        assert_eq!(r.tints[0].color, CHAIN_PALETTE[0]);
        assert_eq!(r.tints[1].color, CHAIN_PALETTE[1]);
        assert_eq!(
            (r.tints[0].strength, r.tints[0].blend),
            (0.7, colorize::DEFAULT_BLEND)
        );
        assert!(color_by(ColorBy::Chain, Some(1.5), None).is_err());
        // Chains beyond the palette reuse it in order.
        let mut many = Frame::default();
        for k in 0..9 {
            many.push(Vec3::ZERO, Element::new("C").unwrap(), &format!("C{k}"), 1);
        }
        let r = Selections {
            color_by: s.color_by,
            colors: vec![],
        }
        .resolve(&many)
        .unwrap()
        .unwrap();
        assert_eq!(r.of_atom, vec![1, 2, 3, 4, 5, 6, 7, 1, 2]);
    }

    #[test]
    fn an_unknown_chain_names_the_entry_and_the_chains_there_are() {
        let s = Selections {
            color_by: None,
            colors: parse_colors(&json!([{"chains": ["A"], "color": "#fff"}, {"residues": "Z:1-5", "color": "#fff"}])).unwrap(),
        };
        let e = message(s.resolve(&frame()).unwrap_err());
        assert!(
            e.contains(
                r#"colors[1].residues: chain "Z" is not among the structure's loaded chains (A, B)"#
            ),
            "{e}"
        );
        assert_eq!(Selections::default().resolve(&frame()).unwrap(), None);
    }
}
