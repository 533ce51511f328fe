//! [`inspect`]: a summary of a loaded structure for people and scripts
//! (what was read, what the filters dropped, which elements frame 0 holds),
//! independent of any CLI or HTTP front end.

use std::collections::BTreeMap;

use serde::Serialize;

use super::{Format, Frame, LoadReport, Structure};

/// What [`inspect`] reports; serializes to one flat JSON object with the
/// [`LoadReport`] counts beside `source`, `format` and `frames`.
#[derive(Clone, Debug, Serialize)]
pub struct Inspection {
    pub source: String,
    pub format: Format,
    /// Number of frames (models).
    pub frames: usize,
    /// `atoms_read`, `atoms_kept` and the dropped/guessed/warning counts.
    #[serde(flatten)]
    pub report: LoadReport,
    /// Frame 0; `None` only for a structure built by hand without frames.
    pub frame0: Option<FrameSummary>,
}

/// Atom and element counts of one frame.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct FrameSummary {
    pub atoms: usize,
    /// Hydrogen and deuterium atoms.
    pub hydrogens: usize,
    /// Atoms per element symbol, sorted by symbol.
    pub elements: BTreeMap<String, usize>,
}

impl FrameSummary {
    pub fn of(frame: &Frame) -> FrameSummary {
        let mut elements = BTreeMap::new();
        for e in &frame.elements {
            *elements.entry(e.as_str().to_string()).or_insert(0) += 1;
        }
        FrameSummary {
            atoms: frame.len(),
            hydrogens: frame.elements.iter().filter(|e| e.is_hydrogen()).count(),
            elements,
        }
    }
}

/// Summarizes a loaded structure: source, format, frame count, the load
/// report, and frame 0's atom, hydrogen and per-element counts.
pub fn inspect(structure: &Structure) -> Inspection {
    Inspection {
        source: structure.source.clone(),
        format: structure.format,
        frames: structure.frames.len(),
        report: structure.report.clone(),
        frame0: structure.frames.first().map(FrameSummary::of),
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Filters, LoadLimits};
    use super::*;

    #[test]
    fn inspect_counts_frame_zero_and_the_report() {
        // Two identical models: counts are of frame 0, frames counts both.
        let model = "\
ATOM      1  N   ALA A   1       1.000   2.000   3.000  1.00  0.00           N
ATOM      2  CA  ALA A   1       2.000   2.000   3.000  1.00  0.00           C
ATOM      3  C   ALA A   1       3.000   2.000   3.000  1.00  0.00           C
ATOM      4  H   ALA A   1       1.000   3.000   3.000  1.00  0.00           H
ATOM      5  D2  ALA A   1       1.000   4.000   3.000  1.00  0.00           D
HETATM    6 FE   HEM A   2       5.000   2.000   3.000  1.00  0.00          FE
HETATM    7  O   HOH A   3       8.000   2.000   3.000
";
        let pdb = format!("MODEL        1\n{model}ENDMDL\nMODEL        2\n{model}ENDMDL\nEND\n");
        let s = Structure::from_bytes(
            pdb.as_bytes(),
            "mini.pdb",
            &Filters::default(),
            &LoadLimits::default(),
        )
        .unwrap();
        let i = inspect(&s);
        assert_eq!(i.source, "mini.pdb");
        assert_eq!(i.format, Format::Pdb);
        assert_eq!(i.frames, 2);
        assert_eq!(i.report.atoms_read, 7);
        assert_eq!(i.report.atoms_kept, 6);
        assert_eq!(i.report.waters_dropped, 1);
        // Guessed elements are counted over the whole file (both models).
        assert_eq!(i.report.elements_guessed, 2);
        let f0 = i.frame0.as_ref().unwrap();
        assert_eq!(f0.atoms, 6);
        assert_eq!(f0.hydrogens, 2);
        let symbols: Vec<_> = f0.elements.iter().map(|(k, v)| (k.as_str(), *v)).collect();
        assert_eq!(symbols, [("C", 2), ("D", 1), ("FE", 1), ("H", 1), ("N", 1)]);

        let json = serde_json::to_value(&i).unwrap();
        assert_eq!(json["source"], "mini.pdb");
        assert_eq!(json["format"], "pdb");
        assert_eq!(json["frames"], 2);
        assert_eq!(json["atoms_read"], 7);
        assert_eq!(json["waters_dropped"], 1);
        assert_eq!(json["frame0"]["atoms"], 6);
        assert_eq!(json["frame0"]["hydrogens"], 2);
        assert_eq!(json["frame0"]["elements"]["FE"], 1);
        let text = serde_json::to_string(&i).unwrap();
        let at = |k: &str| text.find(&format!("\"{k}\":")).unwrap();
        assert!(at("C") < at("D") && at("D") < at("FE") && at("FE") < at("H"));
    }

    #[test]
    fn inspect_without_frames_has_no_frame_summary() {
        let s = Structure {
            source: "empty".into(),
            format: Format::Mmcif,
            frames: Vec::new(),
            report: LoadReport::default(),
        };
        let json = serde_json::to_value(inspect(&s)).unwrap();
        assert_eq!(json["frames"], 0);
        assert!(json["frame0"].is_null());
    }
}
