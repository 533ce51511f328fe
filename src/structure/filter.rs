//! The filter pass: pdbtbx models → [`Frame`]s, keeping one conformer per
//! residue and the atoms the user's [`Filters`] allow, counting what was
//! dropped (first model only) and checking coordinates and limits.
//!
//! Per conformer, in this order: count it as read; drop it if it is a
//! second alternate location; then if its chain is not kept; then if it is
//! water and waters are off; then if it is a non-polymer hetero group and
//! hetero is off. Per atom of a kept conformer: drop hydrogens if they are
//! off, reject bad coordinates, enforce the atom limit.

use glam::Vec3;

use super::elements::{Element, infer_element};
use super::residues::{is_polymer_residue, is_water};
use super::{Filters, Frame, LoadLimits, LoadReport, MAX_ABS_COORDINATE};
use crate::error::StructureError;

/// What one load is filtering by, and for whom (errors name `source`).
struct Pass<'a> {
    filters: &'a Filters,
    limits: &'a LoadLimits,
    source: &'a str,
}

/// Why a whole conformer was dropped.
#[derive(Clone, Copy)]
enum Dropped {
    Altloc,
    Chain,
    Water,
    Hetero,
}

impl LoadReport {
    fn count_dropped(&mut self, why: Dropped, atoms: usize) {
        let counter = match why {
            Dropped::Altloc => &mut self.altloc_dropped,
            Dropped::Chain => &mut self.chain_filtered,
            Dropped::Water => &mut self.waters_dropped,
            Dropped::Hetero => &mut self.hetero_dropped,
        };
        *counter += atoms;
    }
}

/// Filters every model into a frame. `report` receives the counts of the
/// first model; later models are filtered alike but not counted.
pub(super) fn collect_frames(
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
    let pass = Pass {
        filters,
        limits,
        source,
    };
    let mut frames = Vec::with_capacity(model_count);
    let mut uncounted = LoadReport::default();
    for (model_index, model) in pdb.models().enumerate() {
        let counts = if model_index == 0 {
            &mut *report
        } else {
            &mut uncounted
        };
        frames.push(pass.model(model, counts)?);
    }
    if frames.is_empty() || frames[0].is_empty() {
        return Err(no_atoms(source, report));
    }
    Ok(frames)
}

impl Pass<'_> {
    fn model(
        &self,
        model: &pdbtbx::Model,
        counts: &mut LoadReport,
    ) -> Result<Frame, StructureError> {
        let mut frame = Frame::default();
        for chain in model.chains() {
            let chain_kept = self.keeps_chain(chain.id());
            for residue in chain.residues() {
                self.residue(chain, residue, chain_kept, counts, &mut frame)?;
            }
        }
        Ok(frame)
    }

    fn keeps_chain(&self, id: &str) -> bool {
        self.filters
            .chains
            .as_ref()
            .is_none_or(|keep| keep.iter().any(|c| c == id))
    }

    /// One conformer per residue: atoms without altloc plus the first
    /// altloc seen.
    fn residue(
        &self,
        chain: &pdbtbx::Chain,
        residue: &pdbtbx::Residue,
        chain_kept: bool,
        counts: &mut LoadReport,
        frame: &mut Frame,
    ) -> Result<(), StructureError> {
        let mut kept_altloc: Option<&str> = None;
        for conformer in residue.conformers() {
            let n = conformer.atom_count();
            counts.atoms_read += n;
            match self.conformer_drop(conformer, chain_kept, &mut kept_altloc) {
                Some(why) => counts.count_dropped(why, n),
                None => self.atoms(chain, residue, conformer, counts, frame)?,
            }
        }
        Ok(())
    }

    /// Whether (and why) a whole conformer is dropped; remembers the first
    /// alternate location of the residue in `kept_altloc`.
    fn conformer_drop<'c>(
        &self,
        conformer: &'c pdbtbx::Conformer,
        chain_kept: bool,
        kept_altloc: &mut Option<&'c str>,
    ) -> Option<Dropped> {
        if let Some(alt) = conformer.alternative_location() {
            match *kept_altloc {
                None => *kept_altloc = Some(alt),
                Some(kept) if kept != alt => return Some(Dropped::Altloc),
                Some(_) => {}
            }
        }
        if !chain_kept {
            return Some(Dropped::Chain);
        }
        let water = is_water(conformer.name());
        if water && !self.filters.waters {
            return Some(Dropped::Water);
        }
        if !water && !self.filters.hetero && !is_polymer_residue(conformer) {
            return Some(Dropped::Hetero);
        }
        None
    }

    /// Appends the atoms of a kept conformer (hydrogens filtered) to `frame`.
    fn atoms(
        &self,
        chain: &pdbtbx::Chain,
        residue: &pdbtbx::Residue,
        conformer: &pdbtbx::Conformer,
        counts: &mut LoadReport,
        frame: &mut Frame,
    ) -> Result<(), StructureError> {
        for atom in conformer.atoms() {
            let element = atom_element(atom, conformer.name());
            if element.is_hydrogen() && !self.filters.hydrogens {
                counts.hydrogens_dropped += 1;
                continue;
            }
            let p = self.position(chain, residue, conformer, atom)?;
            // Sequence numbers beyond i32 occur in no real file; saturate.
            let number = residue
                .serial_number()
                .clamp(i32::MIN as isize, i32::MAX as isize);
            frame.push(p, element, chain.id(), number as i32);
            if frame.positions.len() > self.limits.max_atoms {
                return Err(StructureError::TooManyAtoms {
                    source_name: self.source.to_string(),
                    limit: self.limits.max_atoms,
                });
            }
        }
        Ok(())
    }

    /// The atom's position, or an error naming the atom if it is not finite
    /// or beyond [`MAX_ABS_COORDINATE`].
    fn position(
        &self,
        chain: &pdbtbx::Chain,
        residue: &pdbtbx::Residue,
        conformer: &pdbtbx::Conformer,
        atom: &pdbtbx::Atom,
    ) -> Result<Vec3, StructureError> {
        let (x, y, z) = atom.pos();
        let p = Vec3::new(x as f32, y as f32, z as f32);
        if p.is_finite() && p.abs().max_element() <= MAX_ABS_COORDINATE {
            return Ok(p);
        }
        Err(StructureError::BadCoordinate {
            source_name: self.source.to_string(),
            atom: format!(
                "atom {} ({} {}{} chain {})",
                atom.serial_number(),
                atom.name(),
                conformer.name(),
                residue.serial_number(),
                chain.id()
            ),
            value: format!("({x}, {y}, {z})"),
        })
    }
}

/// The element column if it holds a symbol, else inferred from the atom and
/// residue names, else carbon.
fn atom_element(atom: &pdbtbx::Atom, res_name: &str) -> Element {
    atom.element()
        .and_then(|e| Element::new(e.symbol()))
        .or_else(|| infer_element(atom.name(), res_name))
        .unwrap_or(Element::CARBON)
}

/// The error when frame 0 ended up empty: no atoms at all, or all filtered.
fn no_atoms(source: &str, report: &LoadReport) -> StructureError {
    StructureError::NoAtoms {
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
    }
}
