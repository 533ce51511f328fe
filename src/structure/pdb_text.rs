//! PDB column patching: rewrites PDB text into the subset pdbtbx's strict
//! record parsers accept, checking coordinate columns on the way.

use super::elements::infer_element;
use crate::error::StructureError;

/// Rewrites PDB text into the subset pdbtbx needs for coordinates, so real
/// files that pdbtbx's strict record parsers reject still load:
/// - only ATOM/HETATM/MODEL/ENDMDL/TER/END are kept; other records (REMARK
///   without a number, short ANISOU, odd CRYST1/SEQADV…) become blank lines,
///   so line numbers in errors still match the user's file;
/// - short ATOM/HETATM lines are padded and get default occupancy 1.00 and
///   B-factor 0.00 where those columns are empty;
/// - serial numbers that overflowed ("*****") or use hybrid-36 are
///   renumbered (serials are not used for drawing);
/// - a missing element (columns 77–78) is inferred from the atom name (so
///   pdbtbx does not read an alpha carbon "CA" as calcium) and counted;
/// - a charge field (columns 79–80) that is not a charge ("2+", "1-") is
///   blanked: some tools write other data there, and charges are not drawn.
pub(super) fn sanitize_pdb(
    text: &str,
    source: &str,
    guessed: &mut usize,
) -> Result<String, StructureError> {
    let mut out = String::with_capacity(text.len() + text.len() / 8);
    let mut serial = 0usize;
    for (n, line) in text.lines().enumerate() {
        let is_atom = line.starts_with("ATOM") || line.starts_with("HETATM");
        if !is_atom {
            if ["MODEL", "ENDMDL", "TER", "END"]
                .iter()
                .any(|r| line.starts_with(r))
            {
                out.push_str(line.trim_end());
            }
            out.push('\n');
            continue;
        }
        let rec = patch_atom_record(line, &mut serial, guessed).map_err(|message| {
            StructureError::Parse {
                source_name: source.to_string(),
                message: format!(
                    "line {}: {message}: {:?}",
                    n + 1,
                    line.chars().take(80).collect::<String>()
                ),
            }
        })?;
        out.push_str(rec.trim_end());
        out.push('\n');
    }
    Ok(out)
}

/// Checks and pads one ATOM/HETATM line (see [`sanitize_pdb`]); the error
/// says what is wrong with the line, without its number.
fn patch_atom_record(
    line: &str,
    serial: &mut usize,
    guessed: &mut usize,
) -> Result<String, String> {
    if !line.is_ascii() {
        return Err("non-ASCII characters in a coordinate record".into());
    }
    if line.len() < 54 {
        return Err(format!(
            "{} record is truncated ({} characters; coordinates end at column 54)",
            &line[..line.len().min(6)].trim(),
            line.len()
        ));
    }
    for (axis, cols) in [("x", 30..38), ("y", 38..46), ("z", 46..54)] {
        match line[cols].trim().parse::<f64>() {
            Ok(v) if v.is_finite() => {}
            _ => {
                return Err(format!(
                    "{axis} coordinate {:?} is not a finite number",
                    line[30..54].split_whitespace().collect::<Vec<_>>()
                ));
            }
        }
    }
    let mut rec = format!("{line:<80}");
    match rec[6..11].trim().parse::<usize>() {
        Ok(n) => *serial = n,
        Err(_) => {
            *serial = (*serial + 1) % 100_000;
            rec.replace_range(6..11, &format!("{:>5}", *serial));
        }
    }
    if rec[54..60].trim().is_empty() {
        rec.replace_range(54..60, "  1.00");
    }
    if rec[60..66].trim().is_empty() {
        rec.replace_range(60..66, "  0.00");
    }
    let charge = &rec.as_bytes()[78..80];
    let is_charge = charge[0].is_ascii_digit() && matches!(charge[1], b'+' | b'-');
    if !is_charge && !rec[78..80].trim().is_empty() {
        rec.replace_range(78..80, "  ");
    }
    if rec[76..78].trim().is_empty()
        && let Some(el) = infer_element(&rec[12..16], rec[17..21].trim())
    {
        rec.replace_range(76..78, &format!("{:>2}", el.as_str()));
        *guessed += 1;
    }
    Ok(rec)
}
