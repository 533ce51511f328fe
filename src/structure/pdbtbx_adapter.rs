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
            // Only a refusal of the models themselves: any other fatal error
            // is reported as it is, with its line in the whole file.
            if errors.iter().any(|e| {
                e.fails(pdbtbx::StrictnessLevel::Loose)
                    && MODELS_DIFFER.contains(&e.short_description())
            }) {
                match format {
                    Format::Pdb => return parse_models_separately(text, source),
                    // RCSB numbers atoms on across models, so every ensemble
                    // "differs"; each model parses on its own.
                    Format::Mmcif => {
                        if let Some(docs) = mmcif_models(text) {
                            return merge_models(&docs, Format::Mmcif, source);
                        }
                    }
                    Format::Bcif => {}
                }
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

/// pdbtbx's refusals of a multi-model file whose models hold different atoms,
/// or a different number of them (NMR ensembles often do); such files load
/// model by model instead.
const MODELS_DIFFER: [&str; 2] = ["Atoms in Models not corresponding", "Invalid Model"];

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
    merge_models(&blocks, Format::Pdb, source)
}

/// Splits mmCIF text into one document per model: the `_atom_site` loop's
/// header with that model's rows (`pdbx_PDB_model_num`), in file order.
/// `None` when the loop cannot be split row by row (a row over several
/// lines, no model column), so the caller reports the parser's error.
fn mmcif_models(text: &str) -> Option<Vec<String>> {
    let lines: Vec<&str> = text.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.trim_start().starts_with("_atom_site."))?;
    let tags: Vec<&str> = lines[start..]
        .iter()
        .take_while(|l| l.trim_start().starts_with("_atom_site."))
        .map(|l| l.trim())
        .collect();
    let model_col = tags
        .iter()
        .position(|t| *t == "_atom_site.pdbx_PDB_model_num")?;
    let header = format!("data_models\nloop_\n{}\n", tags.join("\n"));
    let mut models: Vec<(String, String)> = Vec::new();
    for line in &lines[start + tags.len()..] {
        let t = line.trim_start();
        if t.is_empty() {
            continue;
        }
        if t.starts_with('#')
            || t.starts_with('_')
            || t.starts_with("loop_")
            || t.starts_with("data_")
        {
            break;
        }
        let values = cif_tokens(line);
        if values.len() != tags.len() {
            return None;
        }
        let model = values[model_col];
        match models.iter_mut().find(|(m, _)| m == model) {
            Some((_, rows)) => {
                rows.push_str(line);
                rows.push('\n');
            }
            None => models.push((model.to_string(), format!("{header}{line}\n"))),
        }
    }
    (models.len() > 1).then(|| models.into_iter().map(|(_, doc)| doc).collect())
}

/// The values of one mmCIF data line: whitespace-separated, with '…' and
/// "…" quoting (a quote closes only before whitespace or the line's end).
fn cif_tokens(line: &str) -> Vec<&str> {
    let b = line.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        if b[i] == b'\'' || b[i] == b'"' {
            let q = b[i];
            i += 1;
            while i < b.len()
                && !(b[i] == q && (i + 1 == b.len() || b[i + 1].is_ascii_whitespace()))
            {
                i += 1;
            }
            i = (i + 1).min(b.len());
        } else {
            while i < b.len() && !b[i].is_ascii_whitespace() {
                i += 1;
            }
        }
        out.push(&line[start..i]);
    }
    out
}

/// Parses each model's text on its own and collects the models into one
/// structure: every frame keeps its own atoms.
fn merge_models(
    blocks: &[String],
    format: Format,
    source: &str,
) -> Result<(pdbtbx::PDB, usize), StructureError> {
    let mut merged: Option<pdbtbx::PDB> = None;
    let mut warnings = 0;
    for (k, block) in blocks.iter().enumerate() {
        let (pdb, w) = parse_with_pdbtbx(block, format, &format!("{source} (model {})", k + 1))?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cif_values_split_on_whitespace_and_keep_quoted_primes() {
        assert_eq!(
            cif_tokens("HETATM 7 C \"C1'\" 'O5''x' A . 1.5"),
            ["HETATM", "7", "C", "\"C1'\"", "'O5''x'", "A", ".", "1.5"]
        );
        assert_eq!(cif_tokens("  a  'b c'  "), ["a", "'b c'"]);
        // An unterminated quote runs to the end of the line, never past it.
        assert_eq!(cif_tokens("a 'b c"), ["a", "'b c"]);
    }

    #[test]
    fn mmcif_rows_group_by_model_and_odd_loops_are_left_to_the_parser() {
        let head =
            "data_x\nloop_\n_atom_site.id\n_atom_site.type_symbol\n_atom_site.pdbx_PDB_model_num\n";
        let docs = mmcif_models(&format!("{head}1 C 1\n2 N 1\n3 C 2\n#\n")).unwrap();
        assert_eq!(docs.len(), 2);
        assert!(docs[0].ends_with("1 C 1\n2 N 1\n") && docs[1].ends_with("3 C 2\n"));
        // One model, a short row, or no model column: not split.
        assert!(mmcif_models(&format!("{head}1 C 1\n")).is_none());
        assert!(mmcif_models(&format!("{head}1 C 1\n2 N\n")).is_none());
        assert!(mmcif_models("data_x\nloop_\n_atom_site.id\n1\n2\n").is_none());
    }
}
