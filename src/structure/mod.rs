//! Structure input: PDB, mmCIF or BinaryCIF (plain or gzip) → frames of
//! atom positions and elements, after the user's filters. Parsing is done by
//! `pdbtbx` (BinaryCIF is decoded here into pdbtbx's structure); this
//! module adds what real files need on top: content-based format detection,
//! element inference for files without an element column, one conformer per
//! residue, and typed errors that say which file and where.
//!
//! This file holds the public API ([`Structure`], [`Filters`],
//! [`LoadLimits`], [`LoadReport`], [`Format`]) and the load sequence; the
//! rest is one concern per file:
//! - `elements.rs`: [`Element`], [`infer_element`], [`ElementClass`] and
//!   [`vdw_radius`] — every per-element fact (`geometry` re-exports the
//!   class and radius);
//! - `residues.rs`: residue tables (water, standard protein/nucleic
//!   residues, polymer membership);
//! - `decode.rs`: bytes → text (gzip, size limit, binary) and
//!   [`detect_format`];
//! - `bcif.rs`: BinaryCIF: [`is_binary_cif`], MessagePack and the column
//!   encodings → the `_atom_site` columns;
//! - `bcif_atoms.rs`: those columns → pdbtbx's structure, as pdbtbx's
//!   mmCIF reader maps the atom_site loop;
//! - `pdb_text.rs`: PDB column patching before pdbtbx sees the text;
//! - `pdbtbx_adapter.rs`: the pdbtbx call, its errors and its panic hook;
//! - `filter.rs`: models → frames under the filters, with the counts;
//! - `frames.rs`: [`Frame`];
//! - `inspect.rs`: [`inspect`], a summary for the `inspect` command.

mod bcif;
mod bcif_atoms;
mod decode;
mod elements;
mod filter;
mod frames;
mod inspect;
mod pdb_text;
mod pdbtbx_adapter;
mod residues;

use serde::Serialize;

use crate::error::StructureError;

pub use bcif::is_binary_cif;
pub use decode::detect_format;
pub use elements::{Element, ElementClass, infer_element, vdw_radius};
pub use frames::Frame;
pub use inspect::{FrameSummary, Inspection, inspect};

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
    /// BinaryCIF (MessagePack-encoded mmCIF columns).
    Bcif,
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

    /// Parses structure bytes (PDB, mmCIF or BinaryCIF, plain or gzip).
    pub fn from_bytes(
        bytes: &[u8],
        source: &str,
        filters: &Filters,
        limits: &LoadLimits,
    ) -> Result<Structure, StructureError> {
        let data = decode::decompress(bytes, source, limits.max_bytes)?;
        let mut report = LoadReport::default();
        let (format, pdb) = if is_binary_cif(&data) {
            (Format::Bcif, bcif::read(&data, source, limits.max_bytes)?)
        } else {
            let text = decode::text(data, source)?;
            let format = detect_format(&text).ok_or_else(|| StructureError::NotAStructure {
                source_name: source.to_string(),
                detail: decode::describe_first_line(&text),
            })?;
            let text = match format {
                Format::Pdb => pdb_text::sanitize_pdb(&text, source, &mut report.elements_guessed)?,
                Format::Mmcif | Format::Bcif => text,
            };
            (
                format,
                pdbtbx_adapter::parse_with_pdbtbx(&text, format, source)?,
            )
        };
        report.warnings = pdb.1;
        let frames = filter::collect_frames(&pdb.0, filters, limits, source, &mut report)?;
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
