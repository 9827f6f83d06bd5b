//! Datasets that check themselves (docs/durability.md): damage named by `rpod verify`, refused by
//! every reading command, healed by `rpod run --resume` to the undamaged bytes; a write that fails
//! leaves no part; two writers of one part cannot leave a mixed file.

use crate::sweep::{manifest, tmpdir};
use rpod_engine::dataset::{Damage, Dataset, verify};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Five parts of cheap runs (33 200: four of 8192 and a short one), `seed` set.
fn text(seed: u64) -> String {
    format!(
        r#"
name = "durability"
seed = {seed}
samples = 8300
[[scenario]]
maneuver = "nmc"
size_km = [1.0, 10.0, 100.0, 1000.0]
impulses = 4
altitude_km = 2000
[scenario.dispersion]
initial_position_m = 10.0
"#
    )
}

fn rpod(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rpod"))
        .args(args)
        .output()
        .unwrap()
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A dataset of `text(seed)` at `dir`, run by the command line.
fn dataset(dir: &Path, seed: u64) {
    let manifest = dir.with_extension("toml");
    std::fs::write(&manifest, text(seed)).unwrap();
    let o = rpod(&["run", path(&manifest), "--out", path(dir), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Every file of the dataset's parts, index and summary, by name, with its bytes.
fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    for sub in ["runs", "index"] {
        let mut names: Vec<PathBuf> = std::fs::read_dir(dir.join(sub))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        names.sort();
        out.extend(names.into_iter().map(|p| {
            let b = std::fs::read(&p).unwrap();
            (p.strip_prefix(dir).unwrap().to_path_buf(), b)
        }));
    }
    for f in ["summary.parquet", "trends.parquet", "COMPLETE"] {
        out.push((f.into(), std::fs::read(dir.join(f)).unwrap()));
    }
    out
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn damage_is_named_refused_by_every_reader_and_healed_by_resume() {
    let (whole, other, hurt) = (tmpdir("dur-whole"), tmpdir("dur-other"), tmpdir("dur-hurt"));
    dataset(&whole, 11);
    dataset(&other, 12);
    copy_dir(&whole, &hurt);
    let part = |d: &Path, k: u64| Dataset::new(d).part_path(k);
    // Truncated as a full disk leaves it, a flipped bit mid-file (inside a column chunk: the
    // footer is the file's last few kilobytes), another manifest's part, a part the manifest lacks.
    std::fs::OpenOptions::new()
        .write(true)
        .open(part(&hurt, 1))
        .unwrap()
        .set_len(1000)
        .unwrap();
    let mut b = std::fs::read(part(&hurt, 2)).unwrap();
    let mid = b.len() / 2;
    b[mid] ^= 0x10;
    std::fs::write(part(&hurt, 2), b).unwrap();
    std::fs::copy(part(&other, 3), part(&hurt, 3)).unwrap();
    std::fs::copy(part(&whole, 0), part(&hurt, 99)).unwrap();
    // A name that only looks like part 4's.
    std::fs::copy(part(&whole, 4), hurt.join("runs/part-0000004.parquet")).unwrap();

    let v = verify(&Dataset::new(&hurt)).unwrap();
    let named: Vec<(String, Damage)> = v
        .problems
        .iter()
        .map(|p| {
            let n = p.file.file_name().unwrap().to_string_lossy().to_string();
            (n, p.damage.clone())
        })
        .collect();
    assert_eq!(named.len(), 5, "{named:?}");
    assert!(
        matches!(&named[0], (n, Damage::Truncated { bytes: 1000, .. }) if n == "part-000001.parquet")
    );
    assert!(matches!(&named[1], (n, Damage::Corrupt(_)) if n == "part-000002.parquet"));
    assert!(matches!(&named[2], (n, Damage::Foreign { .. }) if n == "part-000003.parquet"));
    assert!(matches!(&named[3], (n, Damage::Extra) if n == "part-000099.parquet"));
    assert!(matches!(&named[4], (n, Damage::Stray) if n == "part-0000004.parquet"));
    let o = rpod(&["verify", path(&hurt)]);
    assert_eq!(o.status.code(), Some(1));
    let said = String::from_utf8_lossy(&o.stdout);
    for word in [
        "truncated",
        "corrupt",
        "foreign",
        "extra",
        "stray",
        "--resume",
    ] {
        assert!(said.contains(word), "verify says {word}: {said}");
    }

    // The summary written before the damage vouches for nothing: every reader refuses, exit 2,
    // the files named and the repair said, no library's words.
    let h = path(&hurt);
    for args in [
        vec!["summarize", h],
        vec!["plot", h],
        vec!["replay", h, "5"],
        vec!["regress", path(&whole), h],
    ] {
        let o = rpod(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("part-000001.parquet: truncated") && err.contains("rpod run --resume"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("polars"), "{args:?}: {err}");
    }

    let o = rpod(&["run", "--resume", "--out", h, "--quiet"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert_eq!(err.matches("rpod: healed").count(), 5, "{err}");
    assert_eq!(rpod(&["verify", h]).status.code(), Some(0));
    assert_eq!(files(&hurt), files(&whole), "healed to the undamaged bytes");
    let kept = std::fs::read_dir(hurt.join("damaged")).unwrap().count();
    assert_eq!(kept, 5, "the damaged files kept aside");
    // A part gone from a dataset that says it is complete: its summary vouches for nothing.
    std::fs::remove_file(part(&hurt, 4)).unwrap();
    let o = rpod(&["regress", path(&whole), h]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("part-000004.parquet: missing"), "{err}");
    // A summary kept without its runs (as the committed baselines are) has nothing to verify.
    std::fs::remove_dir_all(hurt.join("runs")).unwrap();
    let o = rpod(&["regress", path(&whole), h]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for d in [whole, other, hurt] {
        let _ = std::fs::remove_dir_all(&d);
        let _ = std::fs::remove_file(d.with_extension("toml"));
    }
}

#[test]
fn a_write_that_fails_leaves_no_part_and_resume_completes_the_dataset() {
    // A file-size limit below a part's size (a full disk fails the same way, with its own words).
    let (whole, cut) = (tmpdir("dur-whole-2"), tmpdir("dur-cut"));
    dataset(&whole, 11);
    let manifest = cut.with_extension("toml");
    std::fs::write(&manifest, text(11)).unwrap();
    let o = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "ulimit -f 300; exec {} run {} --out {} --quiet",
            env!("CARGO_BIN_EXE_rpod"),
            path(&manifest),
            path(&cut)
        ))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("could not write part 0 into") && err.contains("File too large"),
        "{err}"
    );
    let left: Vec<_> = std::fs::read_dir(cut.join("runs")).unwrap().collect();
    assert!(left.is_empty(), "nothing that looks like a part: {left:?}");
    let o = rpod(&["run", "--resume", "--out", path(&cut), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(files(&cut), files(&whole));
    for d in [whole, cut] {
        let _ = std::fs::remove_dir_all(&d);
        let _ = std::fs::remove_file(d.with_extension("toml"));
    }
}

#[test]
fn two_writers_of_one_part_leave_one_whole_file() {
    let m = manifest(&text(5).replace("samples = 8300", "samples = 50"));
    let other = manifest(&text(6).replace("samples = 8300", "samples = 50"));
    let dir = tmpdir("dur-writers");
    let ds = Dataset::new(&dir);
    std::fs::create_dir_all(ds.runs_dir()).unwrap();
    ds.write_manifest(&m).unwrap();
    let runs = |m: &rpod_engine::manifest::Manifest| {
        rpod_engine::sweep::compute_runs(
            m,
            &m.spans(),
            0..m.run_count(),
            &rpod_engine::sweep::Silent,
        )
    };
    let (mine, theirs) = (runs(&m), runs(&other));
    let groups = rpod_engine::schema::groups_of(&m);
    let write = |records: &[rpod_engine::record::RunRecord]| {
        ds.write_part(0, records, groups, m.compression, &m.fingerprint())
    };
    // Two at once, the same bytes (a requeued task beside the first): one file, whole.
    std::thread::scope(|s| {
        let a = s.spawn(|| write(&mine));
        let b = s.spawn(|| write(&mine));
        a.join().unwrap().unwrap();
        b.join().unwrap().unwrap();
    });
    assert!(verify(&ds).unwrap().whole());
    // Other bytes for a part already there: that writer fails, and the part stays whole.
    let e = write(&theirs).unwrap_err().to_string();
    assert!(
        e.contains("part-000000.parquet") && e.contains("with other bytes"),
        "{e}"
    );
    let v = verify(&ds).unwrap();
    assert!(v.whole(), "{:?}", v.problems);
    let left = std::fs::read_dir(ds.runs_dir()).unwrap().count();
    assert_eq!(left, 1, "no temporary left");
    let _ = std::fs::remove_dir_all(dir);
}
