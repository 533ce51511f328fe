//! Structure input against every real file in ../shared/structures and
//! against deliberately broken inputs: each either loads or fails with a
//! typed error that names the file and says what is wrong. Never a panic.

mod common;

use prot2prot::error::StructureError;
use prot2prot::structure::{Filters, LoadLimits, Structure};

fn load(rel: &str, filters: &Filters) -> Result<Structure, StructureError> {
    Structure::from_path(&common::structure(rel), filters, &LoadLimits::default())
}

fn bytes(data: &[u8], name: &str) -> Result<Structure, StructureError> {
    Structure::from_bytes(data, name, &Filters::default(), &LoadLimits::default())
}

#[test]
fn every_shared_structure_loads_or_fails_clearly() {
    let dir = common::structure("");
    let mut files: Vec<_> = ["examples", "train", "frames", "edge"]
        .iter()
        .flat_map(|d| std::fs::read_dir(dir.join(d)).unwrap())
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(
        files.len() > 80,
        "expected the shared structures, found {}",
        files.len()
    );
    let mut failures = Vec::new();
    for f in &files {
        let name = f.display().to_string();
        let all = Filters {
            waters: true,
            ..Filters::default()
        };
        match Structure::from_path(f, &all, &LoadLimits::default()) {
            Ok(s) => {
                assert!(!s.frames[0].is_empty(), "{name}: loaded with no atoms");
                assert!(
                    s.frames
                        .iter()
                        .flat_map(|fr| &fr.positions)
                        .all(|p| p.is_finite()),
                    "{name}: non-finite coordinates"
                );
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    msg.contains(&name),
                    "{name}: error does not name the file: {msg}"
                );
                failures.push((name, msg));
            }
        }
    }
    // Only the deliberately invalid mmCIF may fail (with all atoms kept).
    assert_eq!(failures.len(), 1, "{failures:#?}");
    assert!(failures[0].0.ends_with("1YJP_invalid.cif.gz"));
    assert!(
        failures[0].1.contains("row 46") || failures[0].1.contains("row: 46"),
        "{}",
        failures[0].1
    );
}

#[test]
fn example_and_formats() {
    let s = load("examples/5iy4.pdb", &Filters::default()).unwrap();
    assert_eq!(s.frames.len(), 1);
    assert_eq!(s.frames[0].len(), 6099);
    assert_eq!(s.report.elements_guessed, 0);
    // The same entry as PDB and mmCIF gives the same atoms.
    let pdb = load("train/1bd2.pdb.gz", &Filters::default()).unwrap();
    let cif = load("train/1bd2.cif.gz", &Filters::default()).unwrap();
    assert_eq!(pdb.frames[0].len(), cif.frames[0].len());
    let d = (pdb.frames[0].positions[100] - cif.frames[0].positions[100]).length();
    assert!(d < 1e-3, "{d}");
    // Format from content: a PDB file under a misleading name.
    let text = std::fs::read(common::structure("examples/5iy4.pdb")).unwrap();
    let s = bytes(&text, "upload.cif").unwrap();
    assert_eq!(s.format, prot2prot::structure::Format::Pdb);
}

#[test]
fn elements_are_inferred_when_the_column_is_missing() {
    let s = load("train/cobrotoxin_solvated.pdb.gz", &Filters::default()).unwrap();
    assert!(s.report.elements_guessed > 19_000, "{:?}", s.report);
    assert!(s.report.waters_dropped > 18_000);
    let f = &s.frames[0];
    let count = |sym: &str| f.elements.iter().filter(|e| e.as_str() == sym).count();
    // Cobrotoxin: 62 residues with hydrogens; no calcium from "CA" names.
    assert_eq!(count("CA"), 0);
    assert!(
        count("H") > 400 && count("C") > 250 && count("S") >= 8,
        "{}",
        count("S")
    );
    // The solvated RNA: CHARMM names, potassium ions, phosphorus.
    let rna = load("train/1k5i_rna_solvated.pdb.gz", &Filters::default()).unwrap();
    let fr = &rna.frames[0];
    assert!(fr.elements.iter().any(|e| e.as_str() == "P"));
    assert_eq!(fr.elements.iter().filter(|e| e.as_str() == "K").count(), 22);
}

#[test]
fn filters() {
    let all = load(
        "train/19hc.pdb.gz",
        &Filters {
            waters: true,
            ..Filters::default()
        },
    )
    .unwrap();
    let dry = load("train/19hc.pdb.gz", &Filters::default()).unwrap();
    assert_eq!(
        all.frames[0].len() - dry.frames[0].len(),
        dry.report.waters_dropped
    );
    assert!(
        dry.report.altloc_dropped > 0,
        "19HC has alternate conformers"
    );
    let no_h = load(
        "train/cobrotoxin_solvated.pdb.gz",
        &Filters {
            hydrogens: false,
            ..Filters::default()
        },
    )
    .unwrap();
    assert!(no_h.frames[0].elements.iter().all(|e| !e.is_hydrogen()));
    let chain = load(
        "examples/5iy4.pdb",
        &Filters {
            chains: Some(vec!["A".into()]),
            ..Filters::default()
        },
    )
    .unwrap();
    assert!(chain.frames[0].len() < 6099 && chain.report.chain_filtered > 0);
    // Hetero groups: the DMS ligands and ions of elements.pdb go, the
    // protein stays.
    let het = load(
        "edge/elements.pdb",
        &Filters {
            hetero: false,
            ..Filters::default()
        },
    )
    .unwrap();
    let with = load("edge/elements.pdb", &Filters::default()).unwrap();
    assert!(het.report.hetero_dropped > 0);
    assert_eq!(
        het.frames[0].len() + het.report.hetero_dropped,
        with.frames[0].len()
    );
}

#[test]
fn modified_residues_stay_with_the_polymer() {
    let text = "\
ATOM      1  N   ALA A   1       0.000   0.000   0.000  1.00  0.00           N
ATOM      2  CA  ALA A   1       1.458   0.000   0.000  1.00  0.00           C
ATOM      3  C   ALA A   1       2.009   1.420   0.000  1.00  0.00           C
HETATM    4  N   MSE A   2       3.300   1.600   0.000  1.00  0.00           N
HETATM    5  CA  MSE A   2       3.900   2.900   0.000  1.00  0.00           C
HETATM    6  C   MSE A   2       5.400   2.800   0.000  1.00  0.00           C
HETATM    7 SE   MSE A   2       3.000   4.000   1.500  1.00  0.00          SE
HETATM    8 ZN    ZN A 101       9.000   9.000   9.000  1.00  0.00          ZN
END
";
    let s = Structure::from_bytes(
        text.as_bytes(),
        "mse.pdb",
        &Filters {
            hetero: false,
            ..Filters::default()
        },
        &LoadLimits::default(),
    )
    .unwrap();
    assert_eq!(s.frames[0].len(), 7);
    assert_eq!(s.report.hetero_dropped, 1);
    assert!(s.frames[0].elements.iter().any(|e| e.as_str() == "SE"));
}

#[test]
fn multi_model_files_become_frames() {
    let nmr = load("frames/2juy_nmr_24models.pdb", &Filters::default()).unwrap();
    assert_eq!(nmr.frames.len(), 24);
    let nm = load(
        "frames/1grm_normal_mode_11frames.pdb.gz",
        &Filters::default(),
    )
    .unwrap();
    assert_eq!(nm.frames.len(), 11);
    assert_ne!(nm.frames[0].positions, nm.frames[5].positions);
    let err = nm.frame(11).unwrap_err().to_string();
    assert!(
        err.contains("frame 11") && err.contains("11 frame"),
        "{err}"
    );
}

#[test]
fn broken_inputs_are_typed_errors() {
    use StructureError as E;
    assert!(matches!(
        bytes(b"", "empty.pdb"),
        Err(E::NotAStructure { .. })
    ));
    assert!(matches!(
        bytes(b"hello\nworld\n", "x.pdb"),
        Err(E::NotAStructure { .. })
    ));
    assert!(matches!(
        bytes(&[0u8, 1, 2, 3, 255], "bin"),
        Err(E::NotAStructure { .. })
    ));
    // Truncated gzip.
    let gz = std::fs::read(common::structure("train/1ahsA.pdb.gz")).unwrap();
    let e = bytes(&gz[..gz.len() / 2], "cut.pdb.gz").unwrap_err();
    assert!(matches!(e, E::Compression { .. }), "{e}");
    // A file cut in the middle of a coordinate line.
    let text = std::fs::read_to_string(common::structure("examples/5iy4.pdb")).unwrap();
    let cut = &text[..text.find("ATOM    100").unwrap() + 40];
    let e = bytes(cut.as_bytes(), "cut.pdb").unwrap_err().to_string();
    assert!(e.contains("cut.pdb") && e.contains("truncated"), "{e}");
    assert!(e.contains(&format!("line {}", cut.lines().count())), "{e}");
    // Records but no atoms.
    let e = bytes(b"HEADER    NOTHING\nEND\n", "none.pdb").unwrap_err();
    assert!(matches!(e, E::NoAtoms { .. }), "{e}");
    let far = "\
data_x
loop_
_atom_site.group_PDB
_atom_site.id
_atom_site.type_symbol
_atom_site.label_atom_id
_atom_site.label_comp_id
_atom_site.label_asym_id
_atom_site.label_seq_id
_atom_site.Cartn_x
_atom_site.Cartn_y
_atom_site.Cartn_z
_atom_site.occupancy
_atom_site.B_iso_or_equiv
_atom_site.pdbx_PDB_model_num
ATOM 1 C CA ALA A 1 1e9 0.0 0.0 1.0 0.0 1
";
    let e = bytes(far.as_bytes(), "far.cif").unwrap_err();
    assert!(matches!(e, E::BadCoordinate { .. }), "{e}");
    assert!(e.to_string().contains("atom 1"), "{e}");
    // NaN coordinates.
    let nan = "ATOM      1  CA  ALA A   1         nan   0.000   0.000  1.00  0.00           C\n";
    let e = bytes(nan.as_bytes(), "nan.pdb").unwrap_err().to_string();
    assert!(
        e.contains("nan.pdb: line 1") && e.contains("not a finite number"),
        "{e}"
    );
    let nan_cif = far.replace("1e9", "nan");
    let e = bytes(nan_cif.as_bytes(), "nan.cif").unwrap_err();
    assert!(e.to_string().contains("nan.cif"), "{e}");
    // Limits.
    let tiny = LoadLimits {
        max_atoms: 10,
        ..LoadLimits::default()
    };
    let e =
        Structure::from_bytes(text.as_bytes(), "big.pdb", &Filters::default(), &tiny).unwrap_err();
    assert!(matches!(e, E::TooManyAtoms { limit: 10, .. }), "{e}");
    let small = LoadLimits {
        max_bytes: 1000,
        ..LoadLimits::default()
    };
    let e = Structure::from_bytes(&gz, "big.pdb.gz", &Filters::default(), &small).unwrap_err();
    assert!(matches!(e, E::TooLarge { .. }), "{e}");
    // Missing file.
    let e = load("does/not/exist.pdb", &Filters::default()).unwrap_err();
    assert!(
        matches!(e, E::Io { .. }) && e.to_string().contains("exist.pdb"),
        "{e}"
    );
}

/// Truncations and corrupted bytes anywhere in real PDB and mmCIF files give
/// a structure or a typed error, never a panic.
#[test]
fn damaged_files_never_panic() {
    use std::io::Read;
    let mut cif = Vec::new();
    flate2::read::GzDecoder::new(
        &std::fs::read(common::structure("train/1bd2.cif.gz")).unwrap()[..],
    )
    .read_to_end(&mut cif)
    .unwrap();
    let pdb = std::fs::read(common::structure("train/1a28.pdb.gz")).unwrap();
    let mut plain = Vec::new();
    flate2::read::GzDecoder::new(&pdb[..])
        .read_to_end(&mut plain)
        .unwrap();
    for (name, data) in [("1bd2.cif", &cif), ("1a28.pdb", &plain)] {
        let n = data.len();
        for k in 1..120 {
            let cut = n * k / 120;
            let _ = bytes(&data[..cut], name);
            let mut bad = data.clone();
            // Deterministic byte damage spread over the file.
            for j in 0..8 {
                let at = (cut + j * 7919) % n;
                bad[at] = [b'*', b'\n', b' ', b'-', b'9', 0xff, b'.', b'#'][j];
            }
            let _ = bytes(&bad, name);
        }
    }
}

#[test]
fn ensembles_whose_models_differ_in_atoms_load_model_by_model() {
    // NMR ensembles can list other atoms in each model (e.g. PDB 1AS5), or
    // as many in all but some as HETATM waters in one model and ATOM
    // records in another (PDB 1ADZ); every frame keeps its own.
    let model_2 = "\
MODEL        2
ATOM      1  N   ALA A   1       0.100   0.000   0.000  1.00  0.00           N
ATOM      2  CA  ALA A   1       1.558   0.000   0.000  1.00  0.00           C
ATOM      3  C   ALA A   1       2.009   1.420   0.000  1.00  0.00           C
ENDMDL
END
";
    let water = "HETATM    3  O   HOH A 101       5.000   0.000   0.000  1.00  0.00           O\n";
    for (extra, frame_0) in [("", 2), (water, 3)] {
        let text = format!(
            "MODEL        1
ATOM      1  N   ALA A   1       0.000   0.000   0.000  1.00  0.00           N
ATOM      2  CA  ALA A   1       1.458   0.000   0.000  1.00  0.00           C
{extra}ENDMDL
{model_2}"
        );
        let filters = Filters {
            waters: true,
            ..Filters::default()
        };
        let s = Structure::from_bytes(text.as_bytes(), "ens.pdb", &filters, &LoadLimits::default())
            .unwrap_or_else(|e| panic!("{e} in\n{text}"));
        assert_eq!(s.frames.len(), 2);
        assert_eq!((s.frames[0].len(), s.frames[1].len()), (frame_0, 3));
        assert!((s.frames[1].positions[0].x - 0.1).abs() < 1e-6);
    }
}

#[test]
fn text_in_the_charge_columns_is_ignored() {
    // Some tools write segment or serial text into columns 79-80.
    let text = "\
ATOM      1  N   ILE A  16      13.465  -9.787  -1.656  1.00 19.07      0057 N98
ATOM      2  CA  ILE A  16      12.100  -9.500  -1.200  1.00 19.07      0057 C98
ATOM      3  O   HOH A 100       1.000   1.000   1.000  1.00 19.07           O2-
END
";
    let s = Structure::from_bytes(
        text.as_bytes(),
        "t.pdb",
        &Filters {
            waters: true,
            ..Filters::default()
        },
        &LoadLimits::default(),
    )
    .unwrap();
    assert_eq!(s.frames[0].len(), 3);
    assert_eq!(s.frames[0].elements[0].as_str(), "N");
}

/// BinaryCIF files made by tests/data/make_bcif.py (biotite's encoders)
/// from the mmCIF in ../shared/structures named beside them.
const BINARY_CIF: [(&str, &str); 4] = [
    ("1bd2.bcif", "train/1bd2.cif.gz"),
    ("3kpr.bcif.gz", "train/3kpr.cif.gz"),
    ("5pti.bcif", "train/5pti.cif.gz"),
    (
        "multimodel_warning.bcif.gz",
        "edge/multimodel_warning.cif.gz",
    ),
];

fn bcif_path(name: &str) -> std::path::PathBuf {
    common::root().join("tests/data").join(name)
}

/// Asserts that two loads of one entry hold the same atoms.
fn assert_same_structure(b: &Structure, c: &Structure, what: &str) {
    assert_eq!(b.frames.len(), c.frames.len(), "{what}: frames");
    for (k, (fb, fc)) in b.frames.iter().zip(&c.frames).enumerate() {
        assert_eq!(fb.len(), fc.len(), "{what}: frame {k} atoms");
        assert_eq!(fb.elements, fc.elements, "{what}: frame {k} elements");
        assert_eq!(fb.residues, fc.residues, "{what}: frame {k} residues");
        let chains = |f: &prot2prot::structure::Frame| {
            (0..f.len())
                .map(|i| f.chain_id(i).to_string())
                .collect::<Vec<_>>()
        };
        assert_eq!(chains(fb), chains(fc), "{what}: frame {k} chains");
        // The writer's FixedPoint factor for coordinates is 1000, the
        // precision of the mmCIF text.
        let worst = fb
            .positions
            .iter()
            .zip(&fc.positions)
            .map(|(p, q)| (*p - *q).abs().max_element())
            .fold(0.0f32, f32::max);
        assert!(
            worst <= 0.5e-3,
            "{what}: frame {k} positions differ by {worst} Å"
        );
    }
    let counts = |s: &Structure| {
        let r = &s.report;
        [
            r.atoms_read,
            r.atoms_kept,
            r.waters_dropped,
            r.hydrogens_dropped,
            r.hetero_dropped,
            r.chain_filtered,
            r.altloc_dropped,
            r.warnings,
        ]
    };
    assert_eq!(counts(b), counts(c), "{what}: load reports");
}

#[test]
fn binary_cif_gives_the_structure_of_its_mmcif() {
    use prot2prot::structure::Format;
    for (bcif, cif) in BINARY_CIF {
        let all = Filters {
            waters: true,
            ..Filters::default()
        };
        let c = load(cif, &all).unwrap();
        // Filters act alike too: one chain, no hetero groups, no waters.
        let one_chain = Filters {
            chains: Some(vec![c.frames[0].chain_id(0).to_string()]),
            hetero: false,
            ..Filters::default()
        };
        for filters in [all, Filters::default(), one_chain] {
            let b = Structure::from_path(&bcif_path(bcif), &filters, &LoadLimits::default())
                .unwrap_or_else(|e| panic!("{e}"));
            let c = load(cif, &filters).unwrap();
            assert_eq!((b.format, c.format), (Format::Bcif, Format::Mmcif));
            assert_same_structure(&b, &c, &format!("{bcif} with {filters:?}"));
        }
    }
    let ensemble = Structure::from_path(
        &bcif_path("multimodel_warning.bcif.gz"),
        &Filters::default(),
        &LoadLimits::default(),
    )
    .unwrap();
    assert_eq!(ensemble.frames.len(), 2);
    assert_ne!(ensemble.frames[0].len(), ensemble.frames[1].len());
    // 5PTI has alternate locations: one conformer is kept, as for mmCIF.
    let pti = Structure::from_path(
        &bcif_path("5pti.bcif"),
        &Filters::default(),
        &LoadLimits::default(),
    )
    .unwrap();
    assert!(pti.report.altloc_dropped > 0);
}

#[test]
fn binary_cif_is_recognized_by_content_not_name() {
    let data = std::fs::read(bcif_path("1bd2.bcif")).unwrap();
    let s = bytes(&data, "upload.pdb").unwrap();
    assert_eq!(s.format, prot2prot::structure::Format::Bcif);
    assert!(prot2prot::structure::is_binary_cif(&data));
    // gzip around BinaryCIF, under any name.
    let gz = std::fs::read(bcif_path("3kpr.bcif.gz")).unwrap();
    assert_eq!(
        bytes(&gz, "x").unwrap().format,
        prot2prot::structure::Format::Bcif
    );
    let e = bytes(&gz[..gz.len() / 2], "cut.bcif.gz").unwrap_err();
    assert!(matches!(e, StructureError::Compression { .. }), "{e}");
}

/// Truncations and damaged bytes anywhere in a BinaryCIF file give a
/// structure or a typed error, never a panic; a truncated file is always
/// an error, named as corrupt MessagePack once it is recognizable.
#[test]
fn damaged_binary_cif_never_panics() {
    use prot2prot::error::BinaryCifProblem;
    let data = std::fs::read(bcif_path("5pti.bcif")).unwrap();
    let n = data.len();
    let header = b"\x83\xaadataBlocks".len();
    for k in 0..400 {
        let cut = if k < 40 { k } else { n * k / 400 };
        let e = bytes(&data[..cut], "cut.bcif").unwrap_err();
        if cut >= header {
            assert!(
                matches!(
                    &e,
                    StructureError::BinaryCif {
                        problem: BinaryCifProblem::MessagePack(_),
                        ..
                    }
                ),
                "cut at {cut}: {e}"
            );
        } else {
            assert!(
                matches!(e, StructureError::NotAStructure { .. }),
                "cut at {cut}: {e}"
            );
        }
        assert!(e.to_string().starts_with("cut.bcif: "), "{e}");
        let mut bad = data.clone();
        for j in 0..8 {
            let at = (cut + j * 7919) % n;
            bad[at] = [0x00, 0xff, 0x7f, 0x80, 0xc1, 0xdb, 0x01, b'?'][j];
        }
        let _ = bytes(&bad, "bad.bcif");
    }
}

/// An NMR ensemble as RCSB writes mmCIF (atom ids count on across models,
/// which pdbtbx takes for models that differ) loads model by model, with
/// the same frames as the PDB file it was made from
/// (tests/data/make_nmr_cif.py).
#[test]
fn an_mmcif_ensemble_numbered_across_models_loads_every_model() {
    let cif = Structure::from_path(
        &common::root().join("tests/data/2juy_3models.cif.gz"),
        &Filters::default(),
        &LoadLimits::default(),
    )
    .unwrap();
    let pdb = load("frames/2juy_nmr_24models.pdb", &Filters::default()).unwrap();
    assert_eq!(cif.frames.len(), 3);
    for k in 0..3 {
        let (a, b) = (&cif.frames[k], &pdb.frames[k]);
        assert_eq!(a.len(), b.len(), "model {}", k + 1);
        assert_eq!(a.elements, b.elements, "model {}", k + 1);
        let worst = a
            .positions
            .iter()
            .zip(&b.positions)
            .map(|(p, q)| (*p - *q).abs().max_element())
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-3, "model {}: {worst} Å", k + 1);
    }
    assert_ne!(cif.frames[0].positions, cif.frames[1].positions);
}
