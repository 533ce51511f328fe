//! Every per-element fact in one place: the inline [`Element`] symbol,
//! element inference from PDB atom names, the sketch's [`ElementClass`]es
//! and the van der Waals radii used for drawing. `crate::geometry`
//! re-exports the class and radius so camera code keeps its paths.

use serde::Serialize;

use super::residues::{is_standard_polymer, is_water};

/// An upper-case element symbol of one or two letters, stored inline so a
/// million-atom frame needs no per-atom allocation.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Element {
    bytes: [u8; 2],
    len: u8,
}

impl Element {
    /// Carbon, what an atom whose element cannot be read or inferred is
    /// drawn as (equal to `Element::new("C")`).
    pub(super) const CARBON: Element = Element {
        bytes: [b'C', b' '],
        len: 1,
    };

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

/// Element classes of the sketch. Several rare elements share one class
/// (and one mean radius), as in the original encoding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum ElementClass {
    C,
    N,
    O,
    H,
    P,
    S,
    Se,
    /// I, Br, K, Na
    HeavyHalideAlkali,
    /// Cl, F
    LightHalide,
    /// Fe, Mg, Zn, Ni, Mn, Au, Cu, Co, Ag
    Metal,
    /// Any other element: drawn with carbon's code, but with its own radius
    /// where the table has one (see `vdw_radius`).
    Other,
}

impl ElementClass {
    /// Classify an upper-case element symbol ("C", "FE", ...).
    pub fn of(symbol: &str) -> ElementClass {
        match symbol {
            "C" => Self::C,
            "N" => Self::N,
            "O" => Self::O,
            "H" | "D" => Self::H,
            "P" => Self::P,
            "S" => Self::S,
            "SE" => Self::Se,
            "I" | "BR" | "K" | "NA" => Self::HeavyHalideAlkali,
            "CL" | "F" => Self::LightHalide,
            "FE" | "MG" | "ZN" | "NI" | "MN" | "AU" | "CU" | "CO" | "AG" => Self::Metal,
            _ => Self::Other,
        }
    }
}

/// Van der Waals radius in Å used for drawing an atom of `symbol`
/// (upper case). Merged classes use their group mean so that every atom of
/// a class looks alike to the network; unlisted elements use carbon's 1.7.
pub fn vdw_radius(symbol: &str) -> f32 {
    match ElementClass::of(symbol) {
        ElementClass::C => 1.7,
        ElementClass::N => 1.55,
        ElementClass::O => 1.52,
        ElementClass::H => 1.2,
        ElementClass::P => 1.8,
        ElementClass::S => 1.8,
        ElementClass::Se => 1.9,
        ElementClass::HeavyHalideAlkali => 2.2125,
        ElementClass::LightHalide => 1.61,
        ElementClass::Metal => 1.7256,
        ElementClass::Other => match symbol {
            "B" | "AL" | "CA" | "MO" | "RH" | "BI" => 2.0,
            "LI" => 1.82,
            "AS" => 1.85,
            "PB" => 2.02,
            _ => 1.7,
        },
    }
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
    fn carbon_constant_is_the_parsed_symbol() {
        assert_eq!(Element::CARBON, Element::new("C").unwrap());
        assert_eq!(Element::CARBON.as_str(), "C");
    }

    #[test]
    fn merged_groups_use_group_means() {
        let mean = |s: &[f32]| s.iter().sum::<f32>() / s.len() as f32;
        assert!((vdw_radius("BR") - mean(&[1.98, 1.85, 2.75, 2.27])).abs() < 1e-4);
        assert!((vdw_radius("F") - mean(&[1.75, 1.47])).abs() < 1e-4);
        let metals = [2.0, 1.73, 1.39, 1.63, 2.0, 1.66, 1.4, 2.0, 1.72];
        assert!((vdw_radius("ZN") - mean(&metals)).abs() < 1e-3);
        assert_eq!(vdw_radius("CA"), 2.0);
        assert_eq!(vdw_radius("XX"), 1.7);
        assert_eq!(ElementClass::of("CA"), ElementClass::Other);
    }
}
