//! The command line as users meet it: datasets never overwritten without --force, Ctrl-C and hard
//! kills leaving resumable datasets, every exit status the documented one.

use crate::sweep::{DETERMINISM, part_bytes, tmpdir};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn rpod(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rpod"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

pub const GOOD: &str = r#"name = "good"
seed = 1
[[scenario]]
maneuver = "nmc"
size_km = [1, 10]
impulses = 8
altitude_km = 2000
"#;

#[test]
fn datasets_are_not_overwritten_without_force() {
    let dir = tmpdir("overwrite");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("m.toml"), GOOD).unwrap();
    assert!(
        rpod(&["run", "m.toml", "--out", "out", "--quiet"], &dir)
            .status
            .success()
    );
    let before = part_bytes(&dir.join("out"));
    let manifest_before = std::fs::read(dir.join("out/manifest.toml")).unwrap();
    let o = rpod(&["run", "m.toml", "--out", "out", "--quiet"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(dir.join("out/manifest.toml")).unwrap(),
        manifest_before
    );
    // A different experiment cannot be resumed into it either.
    std::fs::write(dir.join("other.toml"), GOOD.replace("seed = 1", "seed = 2")).unwrap();
    let o = rpod(
        &["run", "other.toml", "--out", "out", "--resume", "--quiet"],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("different experiment"));
    // --force rewrites it.
    assert!(
        rpod(
            &["run", "m.toml", "--out", "out", "--quiet", "--force"],
            &dir
        )
        .status
        .success()
    );
    assert!(before == part_bytes(&dir.join("out")));
    let _ = std::fs::remove_dir_all(dir);
}

fn big_manifest(dir: &Path) -> PathBuf {
    // About twelve parts of work, long enough to be interrupted part-way.
    let text = DETERMINISM
        .replace("samples = 4000", "samples = 20000")
        .replace("samples = 1000", "samples = 2000");
    let p = dir.join("big.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn interrupt_and_resume(signal: &str) {
    let dir = tmpdir(&format!("signal-{signal}"));
    std::fs::create_dir_all(&dir).unwrap();
    big_manifest(&dir);
    assert!(
        rpod(&["run", "big.toml", "--out", "whole", "--quiet"], &dir)
            .status
            .success()
    );
    let child = Command::new(env!("CARGO_BIN_EXE_rpod"))
        .args(["run", "big.toml", "--out", "cut", "--quiet"])
        .current_dir(&dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the first part, then signal.
    let first = dir.join("cut/runs/part-000000.parquet");
    let t0 = std::time::Instant::now();
    while !first.exists() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    let out = child.wait_with_output().unwrap();
    let parts = part_bytes(&dir.join("cut")).len();
    let whole = part_bytes(&dir.join("whole"));
    assert!(parts >= 1, "finished parts are kept");
    if parts < whole.len() {
        assert!(
            !dir.join("cut/COMPLETE").exists(),
            "an interrupted dataset is not marked complete"
        );
        if signal == "INT" {
            assert_eq!(
                out.status.code(),
                Some(130),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert!(String::from_utf8_lossy(&out.stderr).contains("--resume"));
        }
        // Every part present is whole and equals the uninterrupted run's.
        for (name, bytes) in part_bytes(&dir.join("cut")) {
            assert!(
                whole.iter().any(|(n, b)| *n == name && *b == bytes),
                "part {name} differs"
            );
        }
    }
    let o = rpod(&["run", "--resume", "--out", "cut", "--quiet"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("cut/COMPLETE").exists());
    assert!(
        whole == part_bytes(&dir.join("cut")),
        "resumed equals whole"
    );
    let leftovers = std::fs::read_dir(dir.join("cut/runs"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with(".tmp")
        })
        .count();
    assert_eq!(leftovers, 0);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn ctrl_c_leaves_a_resumable_dataset() {
    interrupt_and_resume("INT");
}

#[test]
fn a_hard_kill_leaves_a_resumable_dataset() {
    interrupt_and_resume("KILL");
}

/// Every exit status is the one docs/conventions.md's table gives it, and the engine's constants.
#[test]
fn every_exit_status_is_the_documented_one() {
    use rpod_engine::error::exit;
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/conventions.md"))
            .unwrap();
    let table = doc.split("## Command line and exit status").nth(1).unwrap();
    let documented: Vec<u8> = table
        .lines()
        .filter_map(|l| l.strip_prefix("| ")?.split(' ').next()?.parse().ok())
        .collect();
    assert_eq!(
        documented,
        vec![
            exit::OK,
            exit::FINDING,
            exit::INPUT,
            exit::SYSTEM,
            exit::INTERRUPTED
        ]
    );
    let dir = tmpdir("exit-statuses");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("good.toml"), GOOD).unwrap();
    let code = |args: &[&str]| rpod(args, &dir).status.code();
    assert_eq!(code(&["check", "good.toml"]), Some(exit::OK as i32));
    assert_eq!(code(&["check", "missing.toml"]), Some(exit::INPUT as i32));
    // A dataset folder that cannot be made (a file stands where its parent would be): the system.
    std::fs::write(dir.join("a-file"), "x").unwrap();
    let o = rpod(&["run", "good.toml", "--out", "a-file/ds", "--quiet"], &dir);
    assert_eq!(o.status.code(), Some(exit::SYSTEM as i32), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("a-file"),
        "names the folder: {}",
        stderr(&o)
    );
    // A finding (1) and an interruption (130): analysis::regress_exit_status_through_the_command_line
    // and ctrl_c_leaves_a_resumable_dataset.
}

#[test]
fn replay_shows_the_run_s_drawn_values_as_its_row_has_them() {
    let dir = tmpdir("replay-drawn");
    std::fs::create_dir_all(&dir).unwrap();
    let m = dir.join("drawn.toml");
    std::fs::write(
        &m,
        "name = \"drawn\"\nseed = 4\nsamples = 3\n[[scenario]]\nmaneuver = \"nmc\"\nsize_km = 1\nimpulses = 4\naltitude_km = { dist = \"uniform\", low = 1900.0, high = 2100.0 }\narg_latitude_deg = { dist = \"uniform\", low = 0.0, high = 360.0 }\n",
    )
    .unwrap();
    let out = dir.join("ds");
    let ok = rpod(
        &[
            "run",
            m.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
        &dir,
    );
    assert!(ok.status.success(), "{}", stderr(&ok));
    let runs = rpod_engine::dataset::Dataset::new(&out)
        .read_runs()
        .unwrap();
    let alt = crate::sweep::column_f64(&runs, "altitude_km")[2];
    let r = rpod(&["replay", out.to_str().unwrap(), "2"], &dir);
    let text = String::from_utf8_lossy(&r.stdout).to_string();
    assert!(r.status.success(), "{}", stderr(&r));
    let shown = rpod_analysis::summary::fmt_num(alt);
    assert!(
        text.contains(&format!("drawn: altitude_km {shown}, arg_latitude_deg ")),
        "{text}"
    );
    // The heading rounds the drawn altitude as the tables do, not to 17 digits.
    assert!(
        text.lines()
            .next()
            .unwrap()
            .contains(&format!("at {shown} km")),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_portable_flights_write_the_bytes_the_avx2_flights_write() {
    // Every kind of flight, compiled twice (physics::simd): the two-body lanes, a numerical truth
    // beside its shared target track, as pairs under radiation pressure and as pairs in lanes, a Kalman filter in the
    // loop, a watched flight with its abort drifts. RPOD_PORTABLE makes the process take the
    // portable copies; no fused multiply-add is written, so the bytes are the same.
    let text = r#"name = "portable"
seed = 9
samples = 6
[[scenario]]
maneuver = ["nmc", "forced-circle"]
size_km = [1, 100]
impulses = [4, 16]
altitude_km = 2000
[scenario.dispersion]
initial_position_m = 10.0
burn_magnitude = 0.0067
nav_position_m = 5.0
[[scenario]]
maneuver = "nmc"
size_km = 10
impulses = 8
truth = ["j2+drag", "zonal+drag+sun+moon+srp"]
altitude_km = 500
[scenario.dispersion]
initial_position_m = 10.0
burn_pointing_deg = 0.5
[[scenario]]
maneuver = "nmc"
size_km = 10
impulses = 16
altitude_km = 2000
[scenario.navigation]
sensor = "range-angles"
rate_s = 60.0
[[scenario]]
maneuver = "nmc"
size_km = [1, 50]
impulses = 8
truth = ["j2", "j2+drag"]
altitude_km = { dist = "uniform", low = 400.0, high = 900.0 }
[scenario.dispersion]
nav_position_m = 5.0
burn_magnitude = 0.0067
[[scenario]]
maneuver = "forced-circle"
size_km = 1
impulses = 16
truth = "j2"
altitude_km = 2000
[scenario.safety]
keep_out_m = 200.0
abort_revs = 1.0
"#;
    if !rpod_physics::simd::uses_avx2() {
        eprintln!("this core has no AVX2 (or RPOD_PORTABLE is set): both runs would be portable");
        return;
    }
    let dir = tmpdir("portable");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("m.toml"), text).unwrap();
    let fly = |out: &str, portable: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_rpod"));
        c.args(["run", "m.toml", "--out", out, "--quiet"])
            .current_dir(&dir);
        if portable {
            c.env("RPOD_PORTABLE", "1");
        } else {
            c.env_remove("RPOD_PORTABLE");
        }
        let o = c.output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    };
    fly("avx2", false);
    fly("portable", true);
    let (a, p) = (
        part_bytes(&dir.join("avx2")),
        part_bytes(&dir.join("portable")),
    );
    assert!(!a.is_empty());
    assert!(a == p, "the portable flights wrote other bytes");
}
