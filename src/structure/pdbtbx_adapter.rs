//! The pdbtbx adapter: runs the parser leniently, turns its errors (and its
//! panics, kept off stderr by a panic hook) into typed `StructureError`s.

use std::panic::{AssertUnwindSafe, catch_unwind};

use super::Format;
use crate::error::StructureError;

/// Parses text of a known format; returns the model and the number of
/// non-fatal warnings.
pub(super) fn parse_with_pdbtbx(
    text: &str,
    format: Format,
    source: &str,
) -> Result<(pdbtbx::PDB, usize), StructureError> {
    let mut opts = pdbtbx::ReadOptions::new();
    opts.set_level(pdbtbx::StrictnessLevel::Loose)
        .set_format(match format {
            Format::Pdb => pdbtbx::Format::Pdb,
            // BinaryCIF is not text: bcif_atoms.rs builds its PDB.
            Format::Mmcif | Format::Bcif => pdbtbx::Format::Mmcif,
        });
    // pdbtbx panics on a few malformed inputs; a panic must never reach the
    // user, so it becomes a parse error (and is kept off stderr).
    quiet_parser_panics();
    let result = catch_unwind(AssertUnwindSafe(|| {
        opts.read_raw(std::io::BufReader::new(text.as_bytes()))
    }))
    .map_err(|panic| StructureError::Parse {
        source_name: source.to_string(),
        message: format!(
            "the parser rejected the file: {}",
            panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("malformed record")
        ),
    })?;
    match result {
        Ok((pdb, warnings)) => Ok((pdb, warnings.len())),
        Err(errors) => {
            let first = errors
                .iter()
                .find(|e| e.fails(pdbtbx::StrictnessLevel::Loose))
                .or(errors.first());
            if format == Format::Pdb
                && first.is_some_and(|e| e.short_description() == MODELS_DIFFER)
            {
                return parse_models_separately(text, source);
            }
            if first.is_some_and(|e| e.short_description() == "No Atoms") {
                return Err(StructureError::NoAtoms {
                    source_name: source.to_string(),
                    detail: "the file has no ATOM/HETATM records".into(),
                });
            }
            Err(StructureError::Parse {
                source_name: source.to_string(),
                message: first
                    .map(format_pdbtbx_error)
                    .unwrap_or_else(|| "unreadable structure".into()),
            })
        }
    }
}

/// pdbtbx's refusal of a multi-model file whose models hold different atoms
/// (NMR ensembles often do); such files load model by model instead.
const MODELS_DIFFER: &str = "Atoms in Models not corresponding";

/// Parses each MODEL … ENDMDL block of PDB text on its own and collects the
/// models into one structure: every frame keeps its own atoms.
fn parse_models_separately(
    text: &str,
    source: &str,
) -> Result<(pdbtbx::PDB, usize), StructureError> {
    let mut blocks: Vec<String> = Vec::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        if line.starts_with("MODEL") {
            current = Some(String::new());
        } else if line.starts_with("ENDMDL") {
            blocks.extend(current.take());
        } else if let Some(block) = current.as_mut() {
            block.push_str(line);
            block.push('\n');
        }
    }
    blocks.extend(current.take().filter(|b| !b.trim().is_empty()));
    let mut merged: Option<pdbtbx::PDB> = None;
    let mut warnings = 0;
    for (k, block) in blocks.iter().enumerate() {
        let (pdb, w) =
            parse_with_pdbtbx(block, Format::Pdb, &format!("{source} (model {})", k + 1))?;
        warnings += w;
        match merged.as_mut() {
            None => merged = Some(pdb),
            Some(all) => {
                for model in pdb.models() {
                    all.add_model(model.clone());
                }
            }
        }
    }
    merged
        .map(|pdb| (pdb, warnings))
        .ok_or_else(|| StructureError::NoAtoms {
            source_name: source.to_string(),
            detail: "no MODEL block holds atoms".into(),
        })
}

/// Installs (once) a panic hook that stays silent for panics raised inside
/// pdbtbx, which `parse_with_pdbtbx` always catches and reports as typed
/// errors; every other panic goes to the previous hook unchanged.
fn quiet_parser_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let in_parser = info.location().is_some_and(|l| l.file().contains("pdbtbx"));
            if !in_parser {
                previous(info);
            }
        }));
    });
}

fn format_pdbtbx_error(e: &pdbtbx::PDBError) -> String {
    let context = e.context().to_string();
    let mut msg = format!("{}: {}", e.short_description(), e.long_description());
    // pdbtbx draws a box around the offending line; keep just the text.
    let context: String = context
        .chars()
        .map(|c| {
            if "╷╵│─·^".contains(c) {
                ' '
            } else {
                c
            }
        })
        .collect();
    let context = context.split_whitespace().collect::<Vec<_>>().join(" ");
    if context.starts_with(|c: char| c.is_ascii_digit()) {
        msg.push_str(&format!(" (line {context})"));
    } else if !context.is_empty() {
        msg.push_str(&format!(" ({context})"));
    }
    msg
}
