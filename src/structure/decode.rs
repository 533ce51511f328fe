//! Decoding input bytes: gzip and the size limit for every format, then for
//! text formats binary rejection and Latin-1 tolerance, and telling PDB
//! from mmCIF by content, not file name (BinaryCIF: `bcif::is_binary_cif`).

use std::borrow::Cow;
use std::io::Read;

use super::Format;
use crate::error::StructureError;

/// The input, gunzipped if it is gzip, within `max_bytes`.
pub(super) fn decompress<'b>(
    bytes: &'b [u8],
    source: &str,
    max_bytes: usize,
) -> Result<Cow<'b, [u8]>, StructureError> {
    let raw = if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        let mut dec = flate2::read::MultiGzDecoder::new(bytes).take(max_bytes as u64 + 1);
        dec.read_to_end(&mut out)
            .map_err(|e| StructureError::Compression {
                source_name: source.to_string(),
                message: e.to_string(),
            })?;
        Cow::Owned(out)
    } else {
        Cow::Borrowed(bytes)
    };
    if raw.len() > max_bytes {
        return Err(StructureError::TooLarge {
            source_name: source.to_string(),
            limit_bytes: max_bytes,
        });
    }
    Ok(raw)
}

/// Decompressed bytes of a text format as text.
pub(super) fn text(raw: Cow<[u8]>, source: &str) -> Result<String, StructureError> {
    if raw.contains(&0) {
        return Err(StructureError::NotAStructure {
            source_name: source.to_string(),
            detail: "the content is binary, and not BinaryCIF (a MessagePack map with dataBlocks)"
                .into(),
        });
    }
    // Some old files carry Latin-1 in REMARK lines; coordinates are ASCII.
    Ok(match String::from_utf8(raw.into_owned()) {
        Ok(s) => s,
        Err(e) => String::from_utf8_lossy(e.as_bytes()).into_owned(),
    })
}

/// Decides PDB vs mmCIF from the text itself, not the file name.
pub fn detect_format(text: &str) -> Option<Format> {
    const PDB_RECORDS: [&str; 12] = [
        "ATOM  ", "HETATM", "HEADER", "CRYST1", "MODEL ", "REMARK", "TITLE ", "COMPND", "SEQRES",
        "EXPDTA", "AUTHOR", "ORIGX1",
    ];
    for line in text.lines().take(2000) {
        let t = line.trim_start();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        if t.starts_with("data_") || t.starts_with("loop_") || t.starts_with("_atom_site.") {
            return Some(Format::Mmcif);
        }
        if PDB_RECORDS.iter().any(|r| line.starts_with(r.trim_end())) {
            return Some(Format::Pdb);
        }
    }
    None
}

/// What the text starts with, for the error when it is neither format.
pub(super) fn describe_first_line(text: &str) -> String {
    match text.lines().find(|l| !l.trim().is_empty()) {
        None => "the input is empty".into(),
        Some(l) => {
            let snippet: String = l.chars().take(60).collect();
            format!(
                "expected PDB records (ATOM/HETATM/HEADER...) or an mmCIF data_ block, found {snippet:?} on the first line"
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_detection_uses_content() {
        assert_eq!(detect_format("data_1ABC\n#\n"), Some(Format::Mmcif));
        assert_eq!(detect_format("HEADER    x\nATOM      1"), Some(Format::Pdb));
        assert_eq!(detect_format("ATOM      1  N   ALA"), Some(Format::Pdb));
        assert_eq!(detect_format("hello world\n"), None);
        assert_eq!(detect_format(""), None);
    }
}
