//! Residue tables: which residue names are water, which are standard
//! protein or nucleic-acid residues (with force-field spellings), and when a
//! residue counts as part of a polymer chain.

/// Residue names whose atoms are water.
pub(super) fn is_water(res: &str) -> bool {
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
pub(super) fn is_standard_polymer(res: &str) -> bool {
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

/// Whether a residue belongs to a polymer chain: a standard residue, or a
/// modified one that still has an amino-acid backbone or a sugar-phosphate.
pub(super) fn is_polymer_residue(conformer: &pdbtbx::Conformer) -> bool {
    if is_standard_polymer(conformer.name()) || conformer.is_amino_acid() {
        return true;
    }
    let has = |n: &str| conformer.atoms().any(|a| a.name() == n);
    (has("N") && has("CA") && has("C")) || (has("P") && (has("C1'") || has("O5'")))
}
