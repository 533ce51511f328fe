//! BinaryCIF `_atom_site` columns → a `pdbtbx::PDB`, mapped as pdbtbx's
//! mmCIF reader maps the atom_site loop, so a BinaryCIF file and its mmCIF
//! form give the same Structure after `filter.rs`: the same required
//! columns; auth before label sequence number and chain; model numbers
//! (`pdbx_PDB_model_num`, default 1) as models in order of appearance;
//! group ATOM/HETATM; the residue's conformer without alternate location
//! shared into its alternate ones.
//!
//! Why the columns are not written out as mmCIF text for the mmCIF path:
//! pdbtbx's lexing and parsing is most of that path's time. Measured with
//! `prot2prot inspect` (best of 5, 2 shared cores) on 3KPR tiled 40 times
//! (537 360 atoms, `tests/data/make_bcif.py --tile 40`): its BinaryCIF
//! loads in 0.52 s (290 MB), its mmCIF in 2.0 s (834 MB); writing the
//! columns as mmCIF text would add 0.26 s to the mmCIF time.

use std::borrow::Cow;
use std::collections::HashMap;

use super::bcif::{Category, Column};
use crate::error::{BinaryCifProblem as P, StructureError};

/// The atom_site columns read, required as the mmCIF path requires them.
struct Site<'v> {
    id: Column<'v>,
    element: Column<'v>,
    atom_name: Column<'v>,
    comp: Column<'v>,
    label_asym: Column<'v>,
    label_seq: Column<'v>,
    xyz: [Column<'v>; 3],
    group: Option<Column<'v>>,
    model: Option<Column<'v>>,
    auth_asym: Option<Column<'v>>,
    auth_seq: Option<Column<'v>>,
    alt: Option<Column<'v>>,
    ins_code: Option<Column<'v>>,
    occupancy: Option<Column<'v>>,
    b_factor: Option<Column<'v>>,
    charge: Option<Column<'v>>,
}

/// One model being built: its chains, found by id.
struct ModelRows {
    serial: usize,
    chains: Vec<pdbtbx::Chain>,
    by_id: HashMap<String, usize>,
}

/// Builds the atoms of `_atom_site`; returns the PDB and the count of
/// pdbtbx's validation warnings.
pub(super) fn build(cat: &mut Category) -> Result<(pdbtbx::PDB, usize), StructureError> {
    let site = Site {
        id: cat.require("id")?,
        element: cat.require("type_symbol")?,
        atom_name: cat.require("label_atom_id")?,
        comp: cat.require("label_comp_id")?,
        label_asym: cat.require("label_asym_id")?,
        label_seq: cat.require("label_seq_id")?,
        xyz: [
            cat.require("Cartn_x")?,
            cat.require("Cartn_y")?,
            cat.require("Cartn_z")?,
        ],
        group: cat.column("group_PDB")?,
        model: cat.column("pdbx_PDB_model_num")?,
        auth_asym: cat.column("auth_asym_id")?,
        auth_seq: cat.column("auth_seq_id")?,
        alt: cat.column("label_alt_id")?,
        ins_code: cat.column("pdbx_PDB_ins_code")?,
        occupancy: cat.column("occupancy")?,
        b_factor: cat.column("B_iso_or_equiv")?,
        charge: cat.column("pdbx_formal_charge")?,
    };
    let mut models: Vec<ModelRows> = Vec::new();
    let mut model_at: HashMap<usize, usize> = HashMap::new();
    // Rows come sorted: the last chain and the last residue name checked
    // usually match the next row.
    let mut last_chain: Option<(usize, String, usize)> = None;
    let mut checked_comp = String::new();
    for row in 0..cat.rows {
        let atom = site.row(row, cat, &models)?;
        let m = match model_at.get(&atom.model) {
            Some(&m) => m,
            None => {
                models.push(ModelRows {
                    serial: atom.model,
                    chains: Vec::new(),
                    by_id: HashMap::new(),
                });
                model_at.insert(atom.model, models.len() - 1);
                models.len() - 1
            }
        };
        let chain_id = atom.chain.trim();
        let c = match &last_chain {
            Some((lm, id, c)) if *lm == m && id == chain_id => *c,
            _ => {
                let model = &mut models[m];
                let c = match model.by_id.get(chain_id) {
                    Some(&c) => c,
                    None => {
                        let chain = pdbtbx::Chain::new(chain_id).ok_or_else(|| {
                            let col = site
                                .auth_asym
                                .as_ref()
                                .filter(|c| c.text(row).is_some())
                                .unwrap_or(&site.label_asym);
                            unusable(cat, col, row, "chain id", chain_id)
                        })?;
                        model.chains.push(chain);
                        model
                            .by_id
                            .insert(chain_id.to_string(), model.chains.len() - 1);
                        model.chains.len() - 1
                    }
                };
                last_chain = Some((m, chain_id.to_string(), c));
                c
            }
        };
        // pdbtbx's constructors panic on identifiers they reject; check
        // them first.
        if *atom.comp != checked_comp {
            if pdbtbx::Conformer::new(&*atom.comp, None, None).is_none() {
                return Err(unusable(cat, &site.comp, row, "residue name", &atom.comp));
            }
            checked_comp = atom.comp.to_string();
        }
        if let Some(ins) = &atom.ins_code
            && pdbtbx::Residue::new(0, Some(ins), None).is_none()
        {
            let col = site.ins_code.as_ref().unwrap_or(&site.comp);
            return Err(unusable(cat, col, row, "insertion code", ins));
        }
        models[m].chains[c].add_atom(
            atom.atom,
            (atom.residue, atom.ins_code.as_deref()),
            (&*atom.comp, atom.alt.as_deref()),
        );
    }
    let mut pdb = pdbtbx::PDB::default();
    for m in models {
        pdb.add_model(pdbtbx::Model::from_iter(m.serial, m.chains.into_iter()));
    }
    share_blank_conformers(&mut pdb);
    // Reported as warnings, never refused: pdbtbx's check that models hold
    // corresponding atoms compares serial numbers, which RCSB files number
    // on across models (the mmCIF path refuses such ensembles).
    let warnings = pdbtbx::validate(&pdb).len();
    Ok((pdb, warnings))
}

/// One row, read as pdbtbx reads a row of the atom_site loop.
struct Row<'v> {
    atom: pdbtbx::Atom,
    model: usize,
    chain: Cow<'v, str>,
    residue: isize,
    ins_code: Option<Cow<'v, str>>,
    comp: Cow<'v, str>,
    alt: Option<Cow<'v, str>>,
}

impl<'v> Site<'v> {
    fn row(
        &self,
        row: usize,
        cat: &Category,
        models: &[ModelRows],
    ) -> Result<Row<'v>, StructureError> {
        let fail = |col: &Column, p: P| cat.error(format!("column {}", col.name), p);
        let no_value = |col: &Column| {
            let p = P::Invalid(format!("row {} has no value; one is required", row + 1));
            fail(col, p)
        };
        let required = |col: &Column<'v>| col.text(row).ok_or_else(|| no_value(col));
        let integer = |col: &Option<Column>| match col {
            None => Ok(None),
            Some(c) => c.integer(row).map_err(|p| fail(c, p)),
        };
        let number = |col: &Column| col.number(row).map_err(|p| fail(col, p));
        let unsigned = |col: &Column, v: i64| {
            usize::try_from(v).map_err(|_| {
                fail(
                    col,
                    P::Invalid(format!("row {}: {v} is not an unsigned integer", row + 1)),
                )
            })
        };
        let element = required(&self.element)?;
        let model = match (&self.model, integer(&self.model)?) {
            (Some(col), Some(v)) => unsigned(col, v)?,
            _ => 1,
        };
        let hetero = match self.group.as_ref().and_then(|g| g.text(row)).as_deref() {
            None | Some("ATOM") => false,
            Some("HETATM") => true,
            Some(other) => {
                let p = P::Invalid(format!(
                    "row {}: {other:?}, expected ATOM or HETATM",
                    row + 1
                ));
                return Err(fail(self.group.as_ref().unwrap_or(&self.id), p));
            }
        };
        let name = required(&self.atom_name)?;
        let serial = match self.id.integer(row).map_err(|p| fail(&self.id, p))? {
            Some(v) => unsigned(&self.id, v)?,
            None => return Err(no_value(&self.id)),
        };
        let comp = required(&self.comp)?;
        let residue = match integer(&self.auth_seq)? {
            Some(n) => n,
            None => match self
                .label_seq
                .integer(row)
                .map_err(|p| fail(&self.label_seq, p))?
            {
                Some(n) => n,
                // pdbtbx numbers such a residue by the residues so far.
                None => models
                    .iter()
                    .flat_map(|m| &m.chains)
                    .map(pdbtbx::Chain::residue_count)
                    .sum::<usize>() as i64,
            },
        };
        let chain = match self.auth_asym.as_ref().and_then(|c| c.text(row)) {
            Some(c) => c,
            None => required(&self.label_asym)?,
        };
        let mut xyz = [0.0; 3];
        for (v, col) in xyz.iter_mut().zip(&self.xyz) {
            *v = number(col)?.ok_or_else(|| no_value(col))?;
        }
        if !xyz.iter().all(|v| v.is_finite()) {
            return Err(StructureError::BadCoordinate {
                source_name: cat.source.to_string(),
                atom: format!("atom {serial} (_atom_site row {})", row + 1),
                value: format!("({}, {}, {})", xyz[0], xyz[1], xyz[2]),
            });
        }
        let optional = |col: &Option<Column>, default: f64| match col {
            None => Ok(default),
            Some(c) => Ok(c.number(row).map_err(|p| fail(c, p))?.unwrap_or(default)),
        };
        let occupancy = optional(&self.occupancy, 1.0)?;
        let b_factor = optional(&self.b_factor, 1.0)?;
        let charge = integer(&self.charge)?.unwrap_or(0) as isize;
        let atom = pdbtbx::Atom::new(
            hetero, serial, &*name, xyz[0], xyz[1], xyz[2], occupancy, b_factor, &*element, charge,
        )
        .ok_or_else(|| {
            let p = P::Invalid(format!(
                "row {}: atom name {name:?} or element {element:?} has characters outside printable ASCII, or occupancy {occupancy} or B-factor {b_factor} is not finite",
                row + 1
            ));
            fail(&self.atom_name, p)
        })?;
        Ok(Row {
            atom,
            model,
            chain,
            residue: residue as isize,
            ins_code: self.ins_code.as_ref().and_then(|c| c.text(row)),
            comp,
            alt: self.alt.as_ref().and_then(|c| c.text(row)),
        })
    }
}

/// The error for an identifier pdbtbx's constructors would not accept.
fn unusable(cat: &Category, col: &Column, row: usize, what: &str, value: &str) -> StructureError {
    cat.error(
        format!("column {}", col.name),
        P::Invalid(format!(
            "row {}: {what} {value:?} is blank or has characters outside printable ASCII",
            row + 1
        )),
    )
}

/// pdbtbx's mmCIF reader moves the atoms of a residue's conformer without
/// alternate location (the last such) into each of its other conformers
/// (`reshuffle_conformers`, not public); done alike here so both paths give
/// the same conformers. The occupancies it rescales on the way are not read.
fn share_blank_conformers(pdb: &mut pdbtbx::PDB) {
    for residue in pdb.residues_mut() {
        if residue.conformer_count() < 2 {
            continue;
        }
        let blank = residue
            .conformers()
            .enumerate()
            .filter(|(_, c)| c.alternative_location().is_none())
            .last()
            .map(|(k, _)| k);
        let Some(shared) = blank.and_then(|k| residue.conformer(k).cloned().map(|c| (k, c))) else {
            continue;
        };
        residue.remove_conformer(shared.0);
        for conformer in residue.conformers_mut() {
            conformer.join(shared.1.clone());
        }
    }
}

#[cfg(test)]
mod tests {
    use rmpv::Value;

    use super::super::bcif::testing::*;
    use super::super::{Filters, Format, LoadLimits, Structure};
    use crate::error::{BinaryCifProblem as P, StructureError as E};

    const HEADER: [&str; 14] = [
        "group_PDB",
        "id",
        "type_symbol",
        "label_atom_id",
        "label_alt_id",
        "label_comp_id",
        "label_asym_id",
        "label_seq_id",
        "Cartn_x",
        "Cartn_y",
        "Cartn_z",
        "auth_asym_id",
        "pdbx_PDB_model_num",
        "auth_seq_id",
    ];

    /// Two models of an alanine with an alternate CB and a water, each
    /// model numbering its atoms from 1.
    const ROWS: [[&str; 14]; 10] = [
        [
            "ATOM", "1", "N", "N", ".", "ALA", "A", "1", "1.0", "2.0", "3.0", "B", "1", "10",
        ],
        [
            "ATOM", "2", "C", "CA", ".", "ALA", "A", "1", "2.0", "2.0", "3.0", "B", "1", "10",
        ],
        [
            "ATOM", "3", "C", "CB", "A", "ALA", "A", "1", "2.5", "3.0", "3.0", "B", "1", "10",
        ],
        [
            "ATOM", "4", "C", "CB", "B", "ALA", "A", "1", "2.5", "1.0", "3.0", "B", "1", "10",
        ],
        [
            "HETATM", "5", "O", "O", ".", "HOH", "C", ".", "5.0", "5.0", "5.0", "B", "1", "100",
        ],
        [
            "ATOM", "1", "N", "N", ".", "ALA", "A", "1", "1.5", "2.0", "3.0", "B", "2", "10",
        ],
        [
            "ATOM", "2", "C", "CA", ".", "ALA", "A", "1", "2.5", "2.0", "3.0", "B", "2", "10",
        ],
        [
            "ATOM", "3", "C", "CB", "A", "ALA", "A", "1", "3.0", "3.0", "3.0", "B", "2", "10",
        ],
        [
            "ATOM", "4", "C", "CB", "B", "ALA", "A", "1", "3.0", "1.0", "3.0", "B", "2", "10",
        ],
        [
            "HETATM", "5", "O", "O", ".", "HOH", "C", ".", "5.5", "5.0", "5.0", "B", "2", "100",
        ],
    ];

    /// The rows as an mmCIF atom_site loop.
    fn mmcif(header: &[&str], rows: &[Vec<&str>]) -> String {
        let mut s = String::from("data_TEST\nloop_\n");
        for h in header {
            s += &format!("_atom_site.{h}\n");
        }
        for r in rows {
            s += &r.join(" ");
            s.push('\n');
        }
        s
    }

    /// The same rows as BinaryCIF: integer, float or string columns by
    /// content, `.` and `?` as the mask.
    fn bcif(header: &[&str], rows: &[Vec<&str>]) -> Vec<u8> {
        let columns = header
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let cells: Vec<&str> = rows.iter().map(|r| r[k]).collect();
                let mask: Vec<u8> = cells
                    .iter()
                    .map(|c| match *c {
                        "." => 1,
                        "?" => 2,
                        _ => 0,
                    })
                    .collect();
                let present = |c: &str| !matches!(c, "." | "?");
                let all = |ok: fn(&str) -> bool| cells.iter().all(|c| !present(c) || ok(c));
                let values = if all(|c| c.parse::<i32>().is_ok()) {
                    int_data(
                        &cells
                            .iter()
                            .map(|c| c.parse().unwrap_or(0))
                            .collect::<Vec<_>>(),
                    )
                } else if all(|c| c.parse::<f64>().is_ok()) {
                    float_data(
                        &cells
                            .iter()
                            .map(|c| c.parse().unwrap_or(0.0))
                            .collect::<Vec<_>>(),
                    )
                } else {
                    string_data(
                        &cells
                            .iter()
                            .map(|c| if present(c) { *c } else { "" })
                            .collect::<Vec<_>>(),
                    )
                };
                let mask = mask
                    .iter()
                    .any(|&m| m != 0)
                    .then(|| data(mask, vec![typed(4)]));
                column(name, values, mask)
            })
            .collect();
        file("_atom_site", rows.len(), columns)
    }

    fn rows() -> Vec<Vec<&'static str>> {
        ROWS.iter().map(|r| r.to_vec()).collect()
    }

    fn load(data: &[u8]) -> Result<Structure, E> {
        let all = Filters {
            waters: true,
            ..Filters::default()
        };
        Structure::from_bytes(data, "t.bcif", &all, &LoadLimits::default())
    }

    #[test]
    fn atoms_models_and_conformers_are_those_of_the_mmcif_path() {
        let rows = rows();
        let b = load(&bcif(&HEADER, &rows)).unwrap();
        let c = load(mmcif(&HEADER, &rows).as_bytes()).unwrap();
        assert_eq!((b.format, c.format), (Format::Bcif, Format::Mmcif));
        assert_eq!(b.frames.len(), 2);
        for (fb, fc) in b.frames.iter().zip(&c.frames) {
            assert_eq!(fb.positions, fc.positions);
            assert_eq!(fb.elements, fc.elements);
            assert_eq!(fb.chain_ids, fc.chain_ids);
            assert_eq!(fb.residues, fc.residues);
        }
        // auth_asym_id names the chain; the first alternate CB is kept, with
        // the residue's shared atoms after it (pdbtbx's order).
        assert_eq!(b.frames[0].chain_ids, ["B"]);
        let x: Vec<f32> = b.frames[0].positions.iter().map(|p| p.x).collect();
        assert_eq!(x, [2.5, 1.0, 2.0, 5.0]);
        assert_eq!(b.frames[0].residues, [10, 10, 10, 100]);
        assert_eq!(b.frames[1].positions[1].x, 1.5);
        assert_eq!(b.report.altloc_dropped, c.report.altloc_dropped);
        assert_eq!(b.report.atoms_read, c.report.atoms_read);
        assert_eq!(b.report.warnings, c.report.warnings);
    }

    #[test]
    fn an_ensemble_numbering_atoms_on_across_models_loads() {
        // As RCSB files number them (pdbtbx's model check compares serial
        // numbers, so the mmCIF path refuses this).
        let mut rows = rows();
        let ids = ["6", "7", "8", "9", "10"];
        for (r, id) in rows[5..].iter_mut().zip(ids) {
            r[1] = id;
        }
        let s = load(&bcif(&HEADER, &rows)).unwrap();
        assert_eq!(s.frames.len(), 2);
        assert_eq!(s.frames[1].len(), 4);
        assert!(s.report.warnings > 0);
    }

    #[test]
    fn label_ids_stand_in_for_missing_auth_ids_and_model_one_for_no_model() {
        let header = &HEADER[..11];
        let rows: Vec<Vec<&str>> = rows()
            .into_iter()
            .take(5)
            .map(|r| r[..11].to_vec())
            .collect();
        let b = load(&bcif(header, &rows)).unwrap();
        let c = load(mmcif(header, &rows).as_bytes()).unwrap();
        assert_eq!(b.frames.len(), 1);
        assert_eq!(b.frames[0].chain_ids, ["A", "C"]);
        assert_eq!(b.frames[0].chain_ids, c.frames[0].chain_ids);
        // The water has no sequence number: pdbtbx numbers it by the
        // residues before it, in both paths.
        assert_eq!(b.frames[0].residues, c.frames[0].residues);
    }

    /// The error of loading the fixture with `edit` applied to its columns.
    fn error_with(edit: impl FnOnce(&mut Vec<&str>, &mut Vec<Vec<&str>>)) -> E {
        let mut header = HEADER.to_vec();
        let mut rows = rows();
        edit(&mut header, &mut rows);
        load(&bcif(&header, &rows)).unwrap_err()
    }

    fn at_problem(e: &E) -> (&str, &P) {
        match e {
            E::BinaryCif { at, problem, .. } => (at.as_str(), problem),
            other => panic!("expected a BinaryCIF error, got {other}"),
        }
    }

    #[test]
    fn missing_categories_columns_and_values_are_named() {
        let e = error_with(|h, rows| {
            let k = h.iter().position(|c| *c == "Cartn_y").unwrap();
            h.remove(k);
            for r in rows.iter_mut() {
                r.remove(k);
            }
        });
        let (at, p) = at_problem(&e);
        assert_eq!(at, "category _atom_site");
        assert!(p.to_string().contains("column `Cartn_y`"), "{p}");
        assert!(
            e.to_string()
                .starts_with("t.bcif: BinaryCIF category _atom_site: missing")
        );

        let e = error_with(|_, rows| rows[1][2] = "?");
        let (at, p) = at_problem(&e);
        assert_eq!(at, "column _atom_site.type_symbol");
        assert!(p.to_string().contains("row 2 has no value"), "{p}");

        let e = error_with(|_, rows| rows[3][0] = "ATM");
        let (at, p) = at_problem(&e);
        assert_eq!(at, "column _atom_site.group_PDB");
        assert!(
            p.to_string().contains("row 4") && p.to_string().contains("\"ATM\""),
            "{p}"
        );

        let e = error_with(|_, rows| rows[0][11] = "Å");
        let (at, p) = at_problem(&e);
        assert_eq!(at, "column _atom_site.auth_asym_id");
        assert!(p.to_string().contains("chain id"), "{p}");

        let e = error_with(|_, rows| rows[0][12] = "-1");
        assert!(
            at_problem(&e)
                .1
                .to_string()
                .contains("not an unsigned integer"),
            "{e}"
        );

        let e = error_with(|_, rows| rows[2][8] = "nan");
        assert!(matches!(e, E::BadCoordinate { .. }), "{e}");
        assert!(e.to_string().contains("atom 3 (_atom_site row 3)"), "{e}");

        let e = load(&file("entity", 1, vec![])).unwrap_err();
        assert!(
            matches!(e, E::NoAtoms { .. }) && e.to_string().contains("_atom_site"),
            "{e}"
        );
        let e = load(&file("atom_site", 0, vec![])).unwrap_err();
        assert!(
            matches!(e, E::NoAtoms { .. }) && e.to_string().contains("no rows"),
            "{e}"
        );
    }

    #[test]
    fn a_column_of_the_wrong_length_is_named() {
        let mut doc = bcif(&HEADER, &rows());
        // rowCount 10 → 11: every column is one value short.
        let at = doc.windows(9).position(|w| w == b"\xa8rowCount").unwrap() + 9;
        assert_eq!(doc[at], 10);
        doc[at] = 11;
        let e = load(&doc).unwrap_err();
        let (at, p) = at_problem(&e);
        assert_eq!(at, "column _atom_site.id");
        assert_eq!(
            *p,
            P::Length {
                expected: 11,
                found: 10
            }
        );
    }

    #[test]
    fn a_run_length_bomb_is_refused_by_the_size_limit() {
        // Three bytes that claim 10^9 rows.
        let rows = 1_000_000_000;
        let bomb = data(
            int32s(&[1, rows as i32]),
            vec![
                step("RunLength", vec![("srcSize", Value::from(rows as u64))]),
                typed(3),
            ],
        );
        let columns = HEADER
            .iter()
            .map(|h| column(h, bomb.clone(), None))
            .collect();
        let limits = LoadLimits {
            max_bytes: 64 << 20,
            ..LoadLimits::default()
        };
        let e = Structure::from_bytes(
            &file("atom_site", rows, columns),
            "bomb.bcif",
            &Filters::default(),
            &limits,
        )
        .unwrap_err();
        assert!(
            matches!(e, E::TooLarge { limit_bytes, .. } if limit_bytes == 64 << 20),
            "{e}"
        );
    }
}
