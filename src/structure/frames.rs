//! [`Frame`]: one model of the file after filtering.

use glam::Vec3;

use super::Element;

/// One model of the file after filtering. The per-atom columns
/// (`positions`, `elements`, `chains`, `residues`) have one entry per atom;
/// [`Frame::push`] keeps them so.
#[derive(Clone, Debug, Default)]
pub struct Frame {
    pub positions: Vec<Vec3>,
    pub elements: Vec<Element>,
    /// Per atom, its chain as an index into `chain_ids`.
    pub chains: Vec<u32>,
    /// The frame's chain ids (author ids, as `--chains` filters them), in
    /// the order first seen.
    pub chain_ids: Vec<String>,
    /// Per atom, its residue's sequence number (the author numbering the
    /// file shows; insertion codes are not kept).
    pub residues: Vec<i32>,
}

impl Frame {
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Appends one atom.
    pub fn push(&mut self, position: Vec3, element: Element, chain: &str, residue: i32) {
        // Atoms arrive chain by chain: the last chain is almost always it.
        let index = match self.chain_ids.iter().rposition(|c| c == chain) {
            Some(i) => i,
            None => {
                self.chain_ids.push(chain.to_string());
                self.chain_ids.len() - 1
            }
        };
        self.positions.push(position);
        self.elements.push(element);
        self.chains.push(index as u32);
        self.residues.push(residue);
    }

    /// The chain id of atom `atom`.
    pub fn chain_id(&self, atom: usize) -> &str {
        &self.chain_ids[self.chains[atom] as usize]
    }

    /// Approximate memory held (bytes), for cache budgets.
    pub fn bytes(&self) -> usize {
        let per_atom = std::mem::size_of::<Vec3>()
            + std::mem::size_of::<Element>()
            + std::mem::size_of::<u32>()
            + std::mem::size_of::<i32>();
        self.len() * per_atom + self.chain_ids.iter().map(|c| c.len() + 24).sum::<usize>()
    }
}
