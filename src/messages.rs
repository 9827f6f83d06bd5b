//! What the command line says when something fails: the library's errors in the terms of its
//! options (`--force`, `--resume`, `--out`, `--shard`), and the exit status each takes.

use rpod_engine::error::{Conflict, Damaged, Error, InputError, Interrupted};

/// What the user was doing, for the advice an error gets.
#[derive(Clone, Copy, Debug, Default)]
pub struct Doing {
    /// `--resume` was given.
    pub resume: bool,
    /// `--shard I/N` with N > 1 was given.
    pub sharded: bool,
    /// `rpod lincov` (its `--out` is where lincov.parquet goes).
    pub lincov: bool,
}

/// The error in the command line's words.
pub fn render(e: &Error, doing: Doing) -> String {
    match e {
        Error::Conflict(c) => conflict(c, doing).to_string(),
        Error::Interrupted(i) => interrupted(i),
        Error::Damaged(d) => damaged(d),
        Error::WriteFailed { dir, .. } => format!(
            "{e}; no part of it is left behind: free the space (or lift the limit) and `rpod run \
             --resume --out {}` completes the dataset",
            dir.parent().unwrap_or(dir).display()
        ),
        other => other.to_string(),
    }
}

/// A damaged dataset: each file on a line, and the repair.
pub fn damaged(d: &Damaged) -> String {
    let mut s = format!("{} is damaged:\n", d.dir.display());
    for p in &d.problems {
        s.push_str(&format!("  {p}\n"));
    }
    s + &repair(&d.dir)
}

/// How a damaged dataset is repaired.
pub fn repair(dir: &std::path::Path) -> String {
    format!(
        "repair: `rpod run --resume --out {0}` moves what is damaged into {0}/damaged (nothing is \
         deleted) and flies those runs again; `rpod verify {0}` then says whether it is whole",
        dir.display()
    )
}

/// [`render`] for the analysis's errors.
pub fn render_analysis(e: &rpod_analysis::Error, doing: Doing) -> String {
    match e {
        rpod_analysis::Error::Engine(e) => render(e, doing),
        other => other.to_string(),
    }
}

fn interrupted(i: &Interrupted) -> String {
    format!(
        "interrupted: {i}; `rpod run --resume --out {}` completes it",
        i.dir.display()
    )
}

/// A folder conflict with the options that resolve it, as an input error on the option at fault.
fn conflict(c: &Conflict, doing: Doing) -> InputError {
    let (key, advice) = match c {
        Conflict::NotADataset { .. } => (
            "--out",
            "choose another --out (or --force to write into it)".to_string(),
        ),
        Conflict::BadManifest { .. } => ("--out", "choose another --out or remove it".into()),
        Conflict::Exists { .. } => (
            "--out",
            "--force overwrites it, --resume completes it".into(),
        ),
        Conflict::OtherExperiment { .. } if doing.lincov => (
            "--out",
            "LinCov's cells would not be its cells: choose another --out".into(),
        ),
        Conflict::OtherExperiment { .. } => (
            "--out",
            format!(
                "{} needs the same manifest",
                if doing.resume { "--resume" } else { "--shard" }
            ),
        ),
        Conflict::OtherEngine { .. } => ("--resume", "use --force to start over".into()),
        Conflict::ShardPartPresent { .. } => (
            "--shard",
            "--resume skips finished parts, --force rewrites them".into(),
        ),
        Conflict::NothingToResume { .. } => ("--out", "run it without --resume".into()),
    };
    let _ = doing.sharded;
    InputError::new(format!("{c}; {advice}")).for_key(key)
}
