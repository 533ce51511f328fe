//! The fuzz harnesses: one function per cargo-fuzz target, taking the
//! fuzzer's bytes. Only the `prot2prot` library API is used, so the same
//! file is compiled twice: as this crate's library for the libFuzzer
//! binaries (fuzz_targets/*.rs, nightly), and as a module of
//! tests/fuzz_replay.rs (stable `cargo test`), which replays every file of
//! fuzz/corpus/<target>/ and fuzz/regressions/<target>/ through it.
//!
//! A harness fails (panics) when the library panics, or when an answer
//! breaks what the service promises: every refusal of client input is a
//! 4xx problem with a detail, never a 5xx; a loaded structure holds only
//! finite, in-range atoms within the limits; a validated viewport prints
//! as JSON that parses back to itself; a sketch has the size asked for.

use arbitrary::{Result as ArbResult, Unstructured};
use glam::Vec3;
use prot2prot::geometry::{self, Projection};
use prot2prot::pipeline;
use prot2prot::scene::{Scene, SceneAtom};
use prot2prot::server::fetch::StructureId;
use prot2prot::server::jobs::AnimationRequest;
use prot2prot::server::options::{self, Job, Query, RenderOptions};
use prot2prot::server::problem::Problem;
use prot2prot::sketch::{self, Groups, Layers, Sketch, SketchMode};
use prot2prot::structure::{
    Element, ElementClass, Filters, Format, Frame, LoadLimits, LoadReport, MAX_ABS_COORDINATE,
    Structure, detect_format,
};
use prot2prot::viewport::{DIST_RANGE, Euler, Pan, Viewport, ViewportSpec};

/// A harness: the fuzzer's bytes in, a panic on failure.
pub type Harness = fn(&[u8]);

/// The targets and their harnesses, by the names of fuzz_targets/*.rs.
pub const TARGETS: [(&str, Harness); 5] = [
    ("structure", structure),
    ("pdb", pdb),
    ("mmcif", mmcif),
    ("options", options),
    ("sketch", sketch),
];

/// The service's default limits (`serve` flags `--max-structure-bytes`,
/// `--max-atoms`, `--max-frames`, `--max-size`), as uploads are loaded.
const UPLOAD_LIMITS: LoadLimits = LoadLimits {
    max_bytes: 512 << 20,
    max_atoms: 2_000_000,
    max_frames: 1000,
};
const MAX_SIZE: u32 = 2048;

/// A refusal of client input: 4xx with a detail.
fn assert_client_error(p: &Problem) {
    assert!(
        p.status.is_client_error(),
        "client input answered {}: {}",
        p.status,
        p.detail
    );
    assert!(
        !p.detail.is_empty(),
        "a {} problem without detail",
        p.status
    );
}

// ---------------------------------------------------------------- structures

/// Upload bytes exactly as `POST /v1/render` loads them: gzip, BinaryCIF,
/// PDB or mmCIF told apart by content, the default filters.
pub fn structure(data: &[u8]) {
    load(data, &Filters::default());
}

/// PDB text: the first byte picks the filters, the rest is the file, with
/// a HEADER record put in front when the content would not be read as PDB
/// (so mutations reach the PDB reader instead of format detection).
pub fn pdb(data: &[u8]) {
    focused(data, Format::Pdb, b"HEADER    FUZZ\n");
}

/// mmCIF text: as [`pdb`], with a `data_` line put in front when needed.
pub fn mmcif(data: &[u8]) {
    focused(data, Format::Mmcif, b"data_fuzz\n");
}

fn focused(data: &[u8], format: Format, header: &[u8]) {
    let Some((&selector, text)) = data.split_first() else {
        return;
    };
    let detected = detect_format(&String::from_utf8_lossy(text));
    let input = if detected == Some(format) {
        text.to_vec()
    } else {
        [header, text].concat()
    };
    load(&input, &filters(selector));
}

/// Filters as the options would set them, from one byte.
fn filters(b: u8) -> Filters {
    Filters {
        waters: b & 1 != 0,
        hydrogens: b & 2 != 0,
        hetero: b & 4 != 0,
        chains: match (b >> 3) & 3 {
            0 => None,
            1 => Some(vec!["A".into()]),
            2 => Some(vec!["A".into(), "B".into()]),
            _ => Some(vec![]),
        },
    }
}

fn load(data: &[u8], filters: &Filters) {
    match Structure::from_bytes(data, "upload", filters, &UPLOAD_LIMITS) {
        Ok(s) => check_structure(&s),
        Err(e) => assert_client_error(&Problem::from(e)),
    }
}

fn check_structure(s: &Structure) {
    assert!(!s.frames.is_empty(), "a structure without frames");
    assert!(s.frames.len() <= UPLOAD_LIMITS.max_frames);
    assert!(!s.frames[0].is_empty(), "frame 0 without atoms");
    assert_eq!(s.report.atoms_kept, s.frames[0].len());
    for f in &s.frames {
        let n = f.len();
        assert!(n <= UPLOAD_LIMITS.max_atoms);
        assert_eq!(f.elements.len(), n, "elements column");
        assert_eq!(f.chains.len(), n, "chains column");
        assert_eq!(f.residues.len(), n, "residues column");
        for p in &f.positions {
            assert!(
                p.is_finite() && p.abs().max_element() <= MAX_ABS_COORDINATE,
                "atom at {p} kept"
            );
        }
        for &c in &f.chains {
            assert!((c as usize) < f.chain_ids.len(), "chain index {c}");
        }
    }
}

// ------------------------------------------------------------------- options

/// Render options in the carriers the service reads them from, picked by
/// the first byte: 0 a JSON body (`POST /v1/render`), 1 a multipart
/// `options` part, 2 a GET query string, 3 an animation JSON body
/// (`POST /v1/animations`); then validated as the handlers do.
pub fn options(data: &[u8]) {
    let Some((&carrier, body)) = data.split_first() else {
        return;
    };
    let result = match carrier % 4 {
        0 => options::parse_json_request(body).and_then(|(pdb_id, structure, opts)| {
            if let Some(id) = pdb_id {
                structure_id(&id);
            }
            if let Some(text) = structure {
                assert!(text.len() <= body.len());
            }
            opts.validate(MAX_SIZE)
        }),
        1 => options::parse_json::<RenderOptions>(body, "options part", Problem::invalid_options)
            .and_then(|opts| opts.validate(MAX_SIZE)),
        2 => {
            let query = String::from_utf8_lossy(body);
            options::parse_query::<Query>(Some(&query)).and_then(|q| {
                let (id, opts) = q.into_parts();
                structure_id(&id);
                opts.validate(MAX_SIZE)
            })
        }
        _ => options::parse_json::<AnimationRequest>(body, "JSON body", Problem::invalid_options)
            .and_then(|r| {
                if let Some(id) = &r.pdb_id {
                    structure_id(id);
                }
                if let Err(e) = r.animation.validate() {
                    assert_client_error(&Problem::from(e));
                }
                r.options.validate(MAX_SIZE)
            }),
    };
    match result {
        Ok(job) => check_job(&job),
        Err(p) => assert_client_error(&p),
    }
}

fn structure_id(raw: &str) {
    match StructureId::parse(raw) {
        Ok(id) => {
            let s = id.as_str();
            assert!(
                !s.is_empty()
                    && s.bytes()
                        .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-'),
                "structure ID {s:?} from {raw:?}"
            );
        }
        Err(p) => assert_client_error(&p),
    }
}

fn check_job(job: &Job) {
    assert!((16..=MAX_SIZE).contains(&job.size), "size {}", job.size);
    let v = job.viewport;
    assert!(DIST_RANGE.contains(&v.dist), "dist {}", v.dist);
    assert!(v.rotation.is_finite() && v.pan.is_finite());
    // The effective viewport is printed for users to paste back.
    let json = v.to_json();
    assert_eq!(Viewport::parse(&json).ok(), Some(v), "viewport {json}");
    for accept in [
        None,
        Some("image/jpeg"),
        Some("image/webp;q=0.5, */*;q=0.1"),
    ] {
        if let Err(p) = job.encoding(accept) {
            assert_client_error(&p);
        }
    }
    assert!(!job.canonical().is_empty());
}

// -------------------------------------------------------------------- sketch

/// A sketch of an arbitrary small scene (up to 64 atoms, coordinates and
/// radii including NaN, ±∞ and extremes, any element), 16–128 px, either
/// mode, with or without the simple variant, coverage and selection
/// masks. Either through `pipeline::sketch` from a frame (the camera
/// placement of every caller), or straight through `sketch::draw` of a
/// scene built by hand (what the rasterizer gets when a caller skips
/// `Scene::build`).
pub fn sketch(data: &[u8]) {
    let _ = sketch_arbitrary(&mut Unstructured::new(data));
}

fn sketch_arbitrary(u: &mut Unstructured) -> ArbResult<()> {
    let size = u.int_in_range(16u32..=128)?;
    let mode = *u.choose(&SketchMode::ALL)?;
    let by_hand: bool = u.arbitrary()?;
    let (simple, coverage) = (u.arbitrary()?, u.arbitrary()?);
    let group_count = u.int_in_range(0usize..=4)?;
    let n = u.int_in_range(0usize..=64)?;
    let mut atoms = Vec::with_capacity(n);
    let mut of_atom = Vec::with_capacity(n);
    for _ in 0..n {
        let pos = Vec3::new(float(u)?, float(u)?, float(u)?);
        let radius = float(u)?;
        atoms.push((pos, radius, element(u)?));
        of_atom.push(u.int_in_range(0..=group_count as u8)?);
    }
    let layers = Layers {
        simple,
        coverage,
        groups: (group_count > 0).then_some(Groups {
            of_atom: &of_atom,
            count: group_count,
        }),
    };
    let out = if by_hand {
        let d_max = if u.arbitrary()? {
            float(u)?
        } else {
            atoms
                .iter()
                .map(|a| geometry::depth(a.0))
                .fold(0.0, f32::max)
        };
        let scene = Scene {
            projection: Projection::new(size),
            atoms: atoms
                .iter()
                .enumerate()
                .map(|(i, &(pos, radius, element))| SceneAtom {
                    pos,
                    radius,
                    element,
                    class: ElementClass::of(element.as_str()),
                    index: i as u32,
                })
                .collect(),
            d_max,
            atoms_total: n,
            atoms_off_canvas: 0,
            viewport: Viewport::default(),
        };
        sketch::draw(&scene, mode, &layers)
    } else {
        let spec = ViewportSpec {
            dist: u.arbitrary::<bool>()?.then(|| float(u)).transpose()?,
            rotation: None,
            euler: u
                .arbitrary::<bool>()?
                .then(|| {
                    Ok(Euler {
                        x: float(u)?,
                        y: float(u)?,
                        z: float(u)?,
                    })
                })
                .transpose()?,
            pan: u
                .arbitrary::<bool>()?
                .then(|| {
                    Ok(Pan {
                        x: float(u)?,
                        y: float(u)?,
                    })
                })
                .transpose()?,
            fit: u.arbitrary()?,
        };
        let viewport = Viewport::from_spec(&spec).unwrap_or_default();
        let mut frame = Frame::default();
        for (i, &(pos, _, element)) in atoms.iter().enumerate() {
            frame.push(pos, element, ["A", "B"][i % 2], i as i32);
        }
        let frame_index = usize::from(u.arbitrary::<bool>()? && u.arbitrary::<bool>()?);
        let s = Structure {
            source: "fuzz".into(),
            format: Format::Pdb,
            frames: vec![frame],
            report: LoadReport::default(),
        };
        match pipeline::sketch(&s, frame_index, &viewport, size, mode, &layers) {
            Ok(out) => {
                assert_eq!(frame_index, 0);
                assert_eq!(out.scene.atoms_total, n);
                assert!(out.scene.atoms.len() <= n);
                out.sketch
            }
            Err(e) => {
                assert_eq!(frame_index, 1, "{e}");
                return Ok(());
            }
        }
    };
    check_sketch(&out, size, &layers);
    Ok(())
}

fn check_sketch(s: &Sketch, size: u32, layers: &Layers) {
    let groups = layers.groups.map_or(0, |g| g.count);
    assert_eq!(s.full.dimensions(), (size, size));
    assert_eq!(
        s.simple.as_ref().map(|i| i.dimensions()),
        (layers.simple || groups > 0).then_some((size, size))
    );
    assert_eq!(
        s.coverage.as_ref().map(|i| i.dimensions()),
        layers.coverage.then_some((size, size))
    );
    assert_eq!(s.masks.len(), groups);
    for m in &s.masks {
        assert_eq!(m.dimensions(), (size, size));
    }
}

/// A float as scenes have them (Å-sized, signed), an extreme or
/// non-finite value, or any bit pattern.
fn float(u: &mut Unstructured) -> ArbResult<f32> {
    Ok(match u.int_in_range(0u8..=3)? {
        0 => f32::from(u.arbitrary::<i16>()?) / 64.0,
        1 => *u.choose(&[
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            0.0,
            -0.0,
            f32::MAX,
            f32::MIN,
            f32::MIN_POSITIVE,
            f32::EPSILON,
            1.0e5,
            -1.0e5,
            1.0e30,
            15.0,
            -15.0,
        ])?,
        2 => f32::from(u.arbitrary::<i16>()?),
        _ => u.arbitrary()?,
    })
}

/// A common element, or any one or two letters.
fn element(u: &mut Unstructured) -> ArbResult<Element> {
    const COMMON: [&str; 10] = ["C", "N", "O", "S", "P", "H", "FE", "ZN", "SE", "X"];
    let symbol = if u.arbitrary()? {
        (*u.choose(&COMMON)?).to_string()
    } else {
        let len = u.int_in_range(1usize..=2)?;
        (0..len)
            .map(|_| Ok(char::from(b'A' + u.int_in_range(0u8..=25)?)))
            .collect::<ArbResult<String>>()?
    };
    Ok(Element::new(&symbol).unwrap_or_else(|| Element::new("C").expect("carbon")))
}
