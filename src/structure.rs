//! Structure input: PDB or mmCIF (plain or gzip) → frames of atom positions
//! and elements, after the user's filters. Parsing is done by `pdbtbx`; this
//! module adds what real files need on top: content-based format detection,
//! element inference for files without an element column, one conformer per
//! residue, and typed errors that say which file and where.

use std::io::Read;
use std::panic::{AssertUnwindSafe, catch_unwind};

use glam::Vec3;
use serde::Serialize;

use crate::error::StructureError;

/// Which atoms to keep. The defaults drop waters and keep everything else.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Filters {
    /// Keep water molecules.
    pub waters: bool,
    /// Keep hydrogen (and deuterium) atoms.
    pub hydrogens: bool,
    /// Keep hetero groups (ligands, ions). Modified residues of polymer
    /// chains (e.g. MSE) are polymer residues and always kept.
    pub hetero: bool,
    /// Keep only these chain ids (case-sensitive); `None` keeps all.
    pub chains: Option<Vec<String>>,
}

impl Default for Filters {
    fn default() -> Self {
        Filters {
            waters: false,
            hydrogens: true,
            hetero: true,
            chains: None,
        }
    }
}

/// Guards against inputs that would exhaust memory or time.
#[derive(Clone, Copy, Debug)]
pub struct LoadLimits {
    /// Maximum size of the (decompressed) text in bytes.
    pub max_bytes: usize,
    /// Maximum number of atoms kept in one frame.
    pub max_atoms: usize,
    /// Maximum number of frames (models).
    pub max_frames: usize,
}

impl Default for LoadLimits {
    fn default() -> Self {
        LoadLimits {
            max_bytes: 1 << 30,
            max_atoms: 5_000_000,
            max_frames: 10_000,
        }
    }
}

/// Coordinates beyond this magnitude (Å) are treated as corrupt: no real
/// structure is a hundred micrometres across.
pub const MAX_ABS_COORDINATE: f32 = 1.0e5;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    Pdb,
    Mmcif,
}

/// An upper-case element symbol of one or two letters, stored inline so a
/// million-atom frame needs no per-atom allocation.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Element {
    bytes: [u8; 2],
    len: u8,
}

impl Element {
    /// Parses a symbol such as "C", "Fe" or "FE"; `None` if not 1–2 letters.
    pub fn new(symbol: &str) -> Option<Element> {
        let s = symbol.trim().as_bytes();
        if s.is_empty() || s.len() > 2 || !s.iter().all(u8::is_ascii_alphabetic) {
            return None;
        }
        let mut bytes = [b' '; 2];
        for (b, c) in bytes.iter_mut().zip(s) {
            *b = c.to_ascii_uppercase();
        }
        Some(Element {
            bytes,
            len: s.len() as u8,
        })
    }

    pub fn as_str(&self) -> &str {
        // Only ASCII letters are ever stored.
        std::str::from_utf8(&self.bytes[..self.len as usize]).unwrap_or("C")
    }

    pub fn is_hydrogen(&self) -> bool {
        matches!(self.as_str(), "H" | "D")
    }
}

impl std::fmt::Debug for Element {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for Element {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

/// One model of the file after filtering.
#[derive(Clone, Debug, Default)]
pub struct Frame {
    pub positions: Vec<Vec3>,
    pub elements: Vec<Element>,
}

impl Frame {
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}

/// What loading did, for logs, headers and the user.
#[derive(Clone, Debug, Default, Serialize)]
pub struct LoadReport {
    /// Atoms read in the first model before filtering.
    pub atoms_read: usize,
    /// Atoms kept per frame (frame 0).
    pub atoms_kept: usize,
    pub waters_dropped: usize,
    pub hydrogens_dropped: usize,
    pub hetero_dropped: usize,
    pub chain_filtered: usize,
    /// Atoms of alternate conformers beyond the first.
    pub altloc_dropped: usize,
    /// Atoms whose element column was empty and was inferred from the name.
    pub elements_guessed: usize,
    /// Non-fatal parser warnings.
    pub warnings: usize,
}

#[derive(Clone, Debug)]
pub struct Structure {
    /// Where the structure came from (file name or request id), for errors.
    pub source: String,
    pub format: Format,
    pub frames: Vec<Frame>,
    pub report: LoadReport,
}

impl Structure {
    /// Reads a structure file from disk (format from content, gzip allowed).
    pub fn from_path(
        path: &std::path::Path,
        filters: &Filters,
        limits: &LoadLimits,
    ) -> Result<Structure, StructureError> {
        let source = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| StructureError::Io {
            source_name: source.clone(),
            message: e.to_string(),
        })?;
        Structure::from_bytes(&bytes, &source, filters, limits)
    }

    /// Parses structure bytes (PDB or mmCIF, plain or gzip).
    pub fn from_bytes(
        bytes: &[u8],
        source: &str,
        filters: &Filters,
        limits: &LoadLimits,
    ) -> Result<Structure, StructureError> {
        let text = decode_text(bytes, source, limits.max_bytes)?;
        let format = detect_format(&text).ok_or_else(|| StructureError::NotAStructure {
            source_name: source.to_string(),
            detail: describe_first_line(&text),
        })?;
        let mut report = LoadReport::default();
        let text = match format {
            Format::Pdb => sanitize_pdb(&text, source, &mut report.elements_guessed)?,
            Format::Mmcif => text,
        };
        let pdb = parse_with_pdbtbx(&text, format, source)?;
        report.warnings = pdb.1;
        let frames = collect_frames(&pdb.0, filters, limits, source, &mut report)?;
        report.atoms_kept = frames[0].len();
        Ok(Structure {
            source: source.to_string(),
            format,
            frames,
            report,
        })
    }

    pub fn frame(&self, index: usize) -> Result<&Frame, StructureError> {
        self.frames
            .get(index)
            .ok_or_else(|| StructureError::FrameOutOfRange {
                source_name: self.source.clone(),
                requested: index,
                available: self.frames.len(),
            })
    }
}

fn decode_text(bytes: &[u8], source: &str, max_bytes: usize) -> Result<String, StructureError> {
    let raw = if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        let mut dec = flate2::read::MultiGzDecoder::new(bytes).take(max_bytes as u64 + 1);
        dec.read_to_end(&mut out)
            .map_err(|e| StructureError::Compression {
                source_name: source.to_string(),
                message: e.to_string(),
            })?;
        out
    } else {
        bytes.to_vec()
    };
    if raw.len() > max_bytes {
        return Err(StructureError::TooLarge {
            source_name: source.to_string(),
            limit_bytes: max_bytes,
        });
    }
    if raw.contains(&0) {
        return Err(StructureError::NotAStructure {
            source_name: source.to_string(),
            detail: "the content is binary, not PDB or mmCIF text".into(),
        });
    }
    // Some old files carry Latin-1 in REMARK lines; coordinates are ASCII.
    Ok(match String::from_utf8(raw) {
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

fn describe_first_line(text: &str) -> String {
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

/// Residue names whose atoms are water.
fn is_water(res: &str) -> bool {
    matches!(
        res,
        "HOH"
            | "WAT"
            | "H2O"
            | "DOD"
            | "D2O"
            | "TIP"
            | "TIP3"
            | "TIP4"
            | "TIP5"
            | "T3P"
            | "T4P"
            | "SPC"
            | "SOL"
            | "SWM4"
    )
}

/// Standard residues of proteins and nucleic acids, including common
/// force-field spellings (CHARMM/AMBER).
fn is_standard_polymer(res: &str) -> bool {
    matches!(
        res,
        "ALA"
            | "ARG"
            | "ASN"
            | "ASP"
            | "CYS"
            | "GLN"
            | "GLU"
            | "GLY"
            | "HIS"
            | "ILE"
            | "LEU"
            | "LYS"
            | "MET"
            | "PHE"
            | "PRO"
            | "SER"
            | "THR"
            | "TRP"
            | "TYR"
            | "VAL"
            | "SEC"
            | "PYL"
            | "HSD"
            | "HSE"
            | "HSP"
            | "HID"
            | "HIE"
            | "HIP"
            | "CYX"
            | "CYM"
            | "ASH"
            | "GLH"
            | "LYN"
            | "NME"
            | "ACE"
            | "DA"
            | "DC"
            | "DG"
            | "DT"
            | "DU"
            | "A"
            | "C"
            | "G"
            | "U"
            | "T"
            | "ADE"
            | "CYT"
            | "GUA"
            | "URA"
            | "THY"
            | "RA"
            | "RC"
            | "RG"
            | "RU"
    )
}

/// Ion residue names of MD force fields whose atoms carry no element column.
fn ion_element(res: &str) -> Option<&'static str> {
    Some(match res {
        "POT" | "K" | "K+" => "K",
        "SOD" | "NA" | "NA+" => "NA",
        "CLA" | "CL" | "CL-" => "CL",
        "CAL" | "CA" => "CA",
        "MG" => "MG",
        "ZN" | "ZN2" => "ZN",
        "CES" => "CS",
        "LIT" | "LI" => "LI",
        _ => return None,
    })
}

/// Two-letter element symbols that commonly occur in hetero groups.
fn is_two_letter_element(s: &str) -> bool {
    matches!(
        s,
        "FE" | "ZN"
            | "MG"
            | "MN"
            | "CL"
            | "BR"
            | "NA"
            | "CA"
            | "CU"
            | "CO"
            | "NI"
            | "SE"
            | "AU"
            | "AG"
            | "LI"
            | "AL"
            | "AS"
            | "MO"
            | "RH"
            | "PB"
            | "BI"
            | "CD"
            | "HG"
            | "PT"
            | "CS"
            | "SR"
            | "BA"
            | "RB"
            | "GA"
            | "SI"
            | "XE"
            | "KR"
            | "YB"
            | "GD"
    )
}

/// Infers an element from the 4-character PDB atom-name field (columns
/// 13–16) and the residue name, the way PDB readers commonly do: in
/// standard residues and waters the first letter is the element (CA is an
/// alpha carbon); elsewhere a name starting in column 13 may be a two-letter
/// element (FE, CL); leading digits ("1HB") are skipped.
pub fn infer_element(name_field: &str, res_name: &str) -> Option<Element> {
    let name = name_field.trim();
    if let Some(ion) = ion_element(res_name) {
        let letters: String = name.chars().filter(char::is_ascii_alphabetic).collect();
        if letters.eq_ignore_ascii_case(res_name)
            || letters.eq_ignore_ascii_case(ion)
            || res_name.len() > 2
        {
            return Element::new(ion);
        }
    }
    let letters: String = name
        .trim_start_matches(|c: char| c.is_ascii_digit())
        .chars()
        .take_while(char::is_ascii_alphabetic)
        .collect::<String>()
        .to_ascii_uppercase();
    let first = letters.get(..1)?;
    let polymer_or_water = is_standard_polymer(res_name) || is_water(res_name);
    let starts_in_col13 = !name_field.starts_with(' ') && name_field.len() == 4;
    if !polymer_or_water && letters.len() >= 2 {
        let two = &letters[..2];
        if is_two_letter_element(two) && (starts_in_col13 || letters.len() == 2) {
            return Element::new(two);
        }
    }
    Element::new(first)
}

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
///   pdbtbx does not read an alpha carbon "CA" as calcium) and counted.
fn sanitize_pdb(text: &str, source: &str, guessed: &mut usize) -> Result<String, StructureError> {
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
        let bad = |message: String| StructureError::Parse {
            source_name: source.to_string(),
            message: format!(
                "line {}: {message}: {:?}",
                n + 1,
                line.chars().take(80).collect::<String>()
            ),
        };
        if !line.is_ascii() {
            return Err(bad("non-ASCII characters in a coordinate record".into()));
        }
        if line.len() < 54 {
            return Err(bad(format!(
                "{} record is truncated ({} characters; coordinates end at column 54)",
                &line[..line.len().min(6)].trim(),
                line.len()
            )));
        }
        for (axis, cols) in [("x", 30..38), ("y", 38..46), ("z", 46..54)] {
            match line[cols].trim().parse::<f64>() {
                Ok(v) if v.is_finite() => {}
                _ => {
                    return Err(bad(format!(
                        "{axis} coordinate {:?} is not a finite number",
                        line[30..54].split_whitespace().collect::<Vec<_>>()
                    )));
                }
            }
        }
        let mut rec = format!("{line:<80}");
        match rec[6..11].trim().parse::<usize>() {
            Ok(n) => serial = n,
            Err(_) => {
                serial = (serial + 1) % 100_000;
                rec.replace_range(6..11, &format!("{serial:>5}"));
            }
        }
        if rec[54..60].trim().is_empty() {
            rec.replace_range(54..60, "  1.00");
        }
        if rec[60..66].trim().is_empty() {
            rec.replace_range(60..66, "  0.00");
        }
        if rec[76..78].trim().is_empty() {
            if let Some(el) = infer_element(&rec[12..16], rec[17..21].trim()) {
                rec.replace_range(76..78, &format!("{:>2}", el.as_str()));
                *guessed += 1;
            }
        }
        out.push_str(rec.trim_end());
        out.push('\n');
    }
    Ok(out)
}

fn parse_with_pdbtbx(
    text: &str,
    format: Format,
    source: &str,
) -> Result<(pdbtbx::PDB, usize), StructureError> {
    let mut opts = pdbtbx::ReadOptions::new();
    opts.set_level(pdbtbx::StrictnessLevel::Loose)
        .set_format(match format {
            Format::Pdb => pdbtbx::Format::Pdb,
            Format::Mmcif => pdbtbx::Format::Mmcif,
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

/// Whether a residue belongs to a polymer chain: a standard residue, or a
/// modified one that still has an amino-acid backbone or a sugar-phosphate.
fn is_polymer_residue(conformer: &pdbtbx::Conformer) -> bool {
    if is_standard_polymer(conformer.name()) || conformer.is_amino_acid() {
        return true;
    }
    let has = |n: &str| conformer.atoms().any(|a| a.name() == n);
    (has("N") && has("CA") && has("C")) || (has("P") && (has("C1'") || has("O5'")))
}

fn collect_frames(
    pdb: &pdbtbx::PDB,
    filters: &Filters,
    limits: &LoadLimits,
    source: &str,
    report: &mut LoadReport,
) -> Result<Vec<Frame>, StructureError> {
    let model_count = pdb.model_count();
    if model_count > limits.max_frames {
        return Err(StructureError::TooManyFrames {
            source_name: source.to_string(),
            frames: model_count,
            limit: limits.max_frames,
        });
    }
    let mut frames = Vec::with_capacity(model_count);
    for (model_index, model) in pdb.models().enumerate() {
        let first = model_index == 0;
        let mut frame = Frame::default();
        for chain in model.chains() {
            let chain_ok = filters
                .chains
                .as_ref()
                .is_none_or(|keep| keep.iter().any(|c| c == chain.id()));
            for residue in chain.residues() {
                let mut seen_altloc: Option<&str> = None;
                for conformer in residue.conformers() {
                    let n = conformer.atom_count();
                    if first {
                        report.atoms_read += n;
                    }
                    // One conformer: atoms without altloc plus the first altloc.
                    if let Some(alt) = conformer.alternative_location() {
                        match seen_altloc {
                            None => seen_altloc = Some(alt),
                            Some(kept) if kept != alt => {
                                if first {
                                    report.altloc_dropped += n;
                                }
                                continue;
                            }
                            Some(_) => {}
                        }
                    }
                    if !chain_ok {
                        if first {
                            report.chain_filtered += n;
                        }
                        continue;
                    }
                    let water = is_water(conformer.name());
                    if water && !filters.waters {
                        if first {
                            report.waters_dropped += n;
                        }
                        continue;
                    }
                    if !water && !filters.hetero && !is_polymer_residue(conformer) {
                        if first {
                            report.hetero_dropped += n;
                        }
                        continue;
                    }
                    for atom in conformer.atoms() {
                        let element = atom
                            .element()
                            .and_then(|e| Element::new(e.symbol()))
                            .or_else(|| infer_element(atom.name(), conformer.name()))
                            .unwrap_or(Element::new("C").expect("C is a valid symbol"));
                        if element.is_hydrogen() && !filters.hydrogens {
                            if first {
                                report.hydrogens_dropped += 1;
                            }
                            continue;
                        }
                        let (x, y, z) = atom.pos();
                        let p = Vec3::new(x as f32, y as f32, z as f32);
                        if !p.is_finite() || p.abs().max_element() > MAX_ABS_COORDINATE {
                            return Err(StructureError::BadCoordinate {
                                source_name: source.to_string(),
                                atom: format!(
                                    "atom {} ({} {}{} chain {})",
                                    atom.serial_number(),
                                    atom.name(),
                                    conformer.name(),
                                    residue.serial_number(),
                                    chain.id()
                                ),
                                value: format!("({x}, {y}, {z})"),
                            });
                        }
                        frame.positions.push(p);
                        frame.elements.push(element);
                        if frame.positions.len() > limits.max_atoms {
                            return Err(StructureError::TooManyAtoms {
                                source_name: source.to_string(),
                                limit: limits.max_atoms,
                            });
                        }
                    }
                }
            }
        }
        frames.push(frame);
    }
    if frames.is_empty() || frames[0].is_empty() {
        return Err(StructureError::NoAtoms {
            source_name: source.to_string(),
            detail: if report.atoms_read == 0 {
                "the file has no ATOM/HETATM records".to_string()
            } else {
                format!(
                    "all {} atoms were removed by the filters (waters {}, hydrogens {}, hetero {}, chains {}); relax the filters to keep them",
                    report.atoms_read,
                    report.waters_dropped,
                    report.hydrogens_dropped,
                    report.hetero_dropped,
                    report.chain_filtered
                )
            },
        });
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn element_inference_follows_pdb_conventions() {
        let e = |n, r| infer_element(n, r).map(|e| e.as_str().to_string());
        assert_eq!(e(" CA ", "ALA").as_deref(), Some("C"));
        assert_eq!(e("CA  ", "CA").as_deref(), Some("CA"));
        assert_eq!(e("HD21", "ASN").as_deref(), Some("H"));
        assert_eq!(e("1HB ", "ALA").as_deref(), Some("H"));
        assert_eq!(e(" OH2", "TIP3").as_deref(), Some("O"));
        assert_eq!(e("FE  ", "HEM").as_deref(), Some("FE"));
        assert_eq!(e(" POT", "POT").as_deref(), Some("K"));
        assert_eq!(e(" CLA", "CLA").as_deref(), Some("CL"));
        assert_eq!(e(" SOD", "SOD").as_deref(), Some("NA"));
        assert_eq!(e(" C1'", "CYT").as_deref(), Some("C"));
        assert_eq!(e(" P  ", "GUA").as_deref(), Some("P"));
        assert_eq!(e("    ", "ALA"), None);
    }

    #[test]
    fn format_detection_uses_content() {
        assert_eq!(detect_format("data_1ABC\n#\n"), Some(Format::Mmcif));
        assert_eq!(detect_format("HEADER    x\nATOM      1"), Some(Format::Pdb));
        assert_eq!(detect_format("ATOM      1  N   ALA"), Some(Format::Pdb));
        assert_eq!(detect_format("hello world\n"), None);
        assert_eq!(detect_format(""), None);
    }
}
