//! `prot2prot batch` end to end with the test model: shards partition the
//! list, a rerun skips complete outputs and redoes broken ones, a bad line
//! is reported with its line number while the rest render, IDs come
//! through the service's fetch code (here from its offline cache).

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const STRUCTURES: [&str; 5] = [
    "train/1a28.pdb.gz",
    "train/5pti.cif.gz",
    "train/2cviA.pdb.gz",
    "examples/5iy4.pdb",
    "train/3kpr.cif.gz",
];

fn manifest(dir: &Path, lines: &[String]) -> PathBuf {
    let p = dir.join("jobs.jsonl");
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    p
}

fn paths() -> Vec<String> {
    STRUCTURES
        .iter()
        .map(|s| common::structure(s).to_str().unwrap().to_string())
        .collect()
}

fn batch(manifest: &Path, out: &Path, extra: &[&str], env: &[(&str, &str)]) -> Output {
    let models = common::test_models();
    let mut c = Command::new(common::bin());
    c.args(["batch", manifest.to_str().unwrap(), "--out"])
        .arg(out)
        .args([
            "--models",
            models.to_str().unwrap(),
            "--style",
            "test",
            "--size",
            "128",
        ])
        .args(extra)
        .env_remove("JOB_COMPLETION_INDEX")
        .env_remove("PROT2PROT_SHARD_COUNT");
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The image files in `dir` (not reports, not temporary files).
fn images(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .map(|rd| {
            rd.map(|e| e.unwrap().file_name().into_string().unwrap())
                .filter(|n| n.ends_with(".png") && !n.starts_with('.'))
                .collect()
        })
        .unwrap_or_default()
}

fn assert_png(path: &Path, size: u32) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    assert_eq!(img.dimensions(), (size, size), "{}", path.display());
    // A render, not a blank canvas.
    let first = img.get_pixel(0, 0);
    assert!(
        img.pixels().any(|p| p != first),
        "{} is flat",
        path.display()
    );
}

#[test]
fn shards_partition_the_list() {
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), &paths());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    // Shard 0 by flags, shard 1 the way an Indexed Job says it.
    let o0 = batch(&m, &a, &["--shard-index", "0", "--shard-count", "2"], &[]);
    let o1 = batch(
        &m,
        &b,
        &[],
        &[
            ("JOB_COMPLETION_INDEX", "1"),
            ("PROT2PROT_SHARD_COUNT", "2"),
        ],
    );
    assert!(o0.status.success(), "{}", stderr(&o0));
    assert!(o1.status.success(), "{}", stderr(&o1));
    assert!(
        stderr(&o0).contains("shard 0/2: 3 jobs: 3 rendered"),
        "{}",
        stderr(&o0)
    );
    assert!(
        stderr(&o1).contains("shard 1/2: 2 jobs: 2 rendered"),
        "{}",
        stderr(&o1)
    );
    let (ia, ib) = (images(&a), images(&b));
    assert!(ia.is_disjoint(&ib), "{ia:?} {ib:?}");
    let all: BTreeSet<String> = ia.union(&ib).cloned().collect();
    let want: BTreeSet<String> = ["1a28.png", "5pti.png", "2cviA.png", "5iy4.png", "3kpr.png"]
        .into_iter()
        .map(String::from)
        .collect();
    assert_eq!(all, want);
    for n in &ia {
        assert_png(&a.join(n), 128);
    }
    // An index outside the count is refused before anything runs.
    let bad = batch(&m, &a, &["--shard-index", "2", "--shard-count", "2"], &[]);
    assert_eq!(bad.status.code(), Some(3), "{}", stderr(&bad));
    assert!(
        stderr(&bad).contains("PROT2PROT_SHARD_COUNT"),
        "{}",
        stderr(&bad)
    );
}

#[test]
fn a_rerun_skips_complete_outputs_and_redoes_broken_ones() {
    let dir = tempfile::tempdir().unwrap();
    let m = manifest(dir.path(), &paths()[..3]);
    let out = dir.path().join("out");
    let first = batch(&m, &out, &[], &[]);
    assert!(first.status.success(), "{}", stderr(&first));
    let kept = out.join("1a28.png");
    let before = std::fs::metadata(&kept).unwrap().modified().unwrap();
    // One output truncated (as by a crash of something else), one deleted.
    let broken = out.join("5pti.png");
    let bytes = std::fs::read(&broken).unwrap();
    std::fs::write(&broken, &bytes[..bytes.len() / 2]).unwrap();
    std::fs::remove_file(out.join("2cviA.png")).unwrap();
    let second = batch(&m, &out, &[], &[]);
    assert!(second.status.success(), "{}", stderr(&second));
    assert!(
        stderr(&second).contains("3 jobs: 2 rendered, 1 already done, 0 failed"),
        "{}",
        stderr(&second)
    );
    assert_eq!(
        std::fs::metadata(&kept).unwrap().modified().unwrap(),
        before
    );
    assert_png(&broken, 128);
    assert_png(&out.join("2cviA.png"), 128);
    // Everything done: nothing renders, and no temporary files remain.
    let third = batch(&m, &out, &[], &[]);
    assert!(
        stderr(&third).contains("0 rendered, 3 already done"),
        "{}",
        stderr(&third)
    );
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

#[test]
fn a_bad_line_is_reported_with_its_number_and_the_rest_render() {
    let dir = tempfile::tempdir().unwrap();
    let p = paths();
    let lines = vec![
        "# figure series".to_string(),
        p[0].clone(),
        r#"{"structure": "x.pdb", "colour": "red"}"#.to_string(),
        format!(
            r#"{{"structure": "{}", "viewport": {{"fit": true, "euler": {{"y": 90}}}}, "out": "side/5iy4-y90.png", "size": 256}}"#,
            p[3]
        ),
        "missing/nothing-here.pdb".to_string(),
        format!(
            r#"{{"structure": "{}", "style": "no_such_style", "out": "x.png"}}"#,
            p[1]
        ),
        common::structure("edge/1YJP_invalid.cif.gz")
            .to_str()
            .unwrap()
            .to_string(),
        p[2].clone(),
    ];
    let m = manifest(dir.path(), &lines);
    let out = dir.path().join("out");
    // --check finds the malformed line without loading a model or writing.
    let c = batch(&m, &out, &["--check"], &[]);
    assert_eq!(c.status.code(), Some(1), "{}", stderr(&c));
    assert!(stderr(&c).contains("line 3 ("), "{}", stderr(&c));
    assert!(
        stderr(&c).contains("7 jobs: 6 to render, 0 already done, 1 unusable"),
        "{}",
        stderr(&c)
    );
    assert!(!out.exists());
    let o = batch(&m, &out, &[], &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("line 3 ("), "{err}");
    assert!(err.contains("unknown field `colour`"), "{err}");
    assert!(err.contains("line 5 ("), "{err}");
    assert!(err.contains("nothing-here.pdb"), "{err}");
    assert!(err.contains("line 6 ("), "{err}");
    assert!(err.contains("no_such_style"), "{err}");
    assert!(err.contains("line 7 ("), "{err}");
    assert!(
        err.contains("7 jobs: 3 rendered, 0 already done, 4 failed"),
        "{err}"
    );
    assert!(
        err.contains("4 of 7 jobs failed (the others are done)"),
        "{err}"
    );
    assert_png(&out.join("1a28.png"), 128);
    assert_png(&out.join("side/5iy4-y90.png"), 256);
    assert_png(&out.join("2cviA.png"), 128);
    let report = std::fs::read_to_string(out.join("failures-0-of-1.tsv")).unwrap();
    let lines: Vec<&str> = report
        .lines()
        .map(|l| l.split('\t').next().unwrap())
        .collect();
    assert_eq!(lines, ["line", "3", "5", "6", "7"], "{report}");
    // Once the list is fixed, the rerun renders only what failed and the
    // stale report goes.
    let fixed: Vec<String> = [lines_at(&m, &[2, 4, 8]), vec![p[4].clone()]].concat();
    let m = manifest(dir.path(), &fixed);
    let o = batch(&m, &out, &[], &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("4 jobs: 1 rendered, 3 already done"),
        "{}",
        stderr(&o)
    );
    assert!(!out.join("failures-0-of-1.tsv").exists());
}

/// Lines `numbers` (1-based) of a file.
fn lines_at(path: &Path, numbers: &[usize]) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let all: Vec<&str> = text.lines().collect();
    numbers.iter().map(|&n| all[n - 1].to_string()).collect()
}

#[cfg(feature = "server")]
#[test]
fn ids_are_fetched_through_the_service_cache() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    std::fs::create_dir_all(&cache).unwrap();
    // The fetch cache holds files as downloaded; the format is read from
    // the content, so a gzipped PDB file stands in for the mmCIF download.
    let pdb = std::fs::read(common::structure("examples/5iy4.pdb")).unwrap();
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    std::io::Write::write_all(&mut gz, &pdb).unwrap();
    std::fs::write(cache.join("5IY4.cif.gz"), gz.finish().unwrap()).unwrap();
    let m = manifest(dir.path(), &["5iy4".into(), "1ABC".into()]);
    let out = dir.path().join("out");
    let o = batch(
        &m,
        &out,
        &[],
        &[
            ("PROT2PROT_FETCH_CACHE", cache.to_str().unwrap()),
            ("PROT2PROT_OFFLINE", "true"),
        ],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_png(&out.join("5IY4.png"), 128);
    assert!(err.contains("line 2 (1ABC)"), "{err}");
    assert!(err.contains("not cached"), "{err}");
}
