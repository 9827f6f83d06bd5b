//! What rpod says when something fails: the library's errors in the terms of the options of the
//! command line (`--force`, `--resume`, `--out`, `--shard`) or of the Python package (`force=True`).

use crate::Error as AnalysisError;
use rpod_engine::error::{Conflict, Damaged, Error, InputError};

/// What the user was doing, for the advice an error gets.
#[derive(Clone, Copy, Debug, Default)]
pub struct Doing {
    /// `--resume` was given.
    pub resume: bool,
    /// `--shard I/N` with N > 1 was given.
    pub sharded: bool,
    /// `rpod lincov` (its `--out` is where lincov.parquet goes).
    pub lincov: bool,
    /// Called from Python: options are named as the package's arguments.
    pub python: bool,
}

impl Doing {
    /// Option `name` as the caller writes it: `--force`, or `force=True` from Python.
    fn opt(self, name: &str) -> String {
        match (self.python, name) {
            (false, _) => format!("--{name}"),
            (true, "force" | "resume") => format!("{name}=True"),
            (true, _) => name.to_string(),
        }
    }

    /// The call that completes (and heals) the dataset at `dir`.
    fn resume_call(self, dir: &std::path::Path) -> String {
        if self.python {
            format!(
                "rpod.run(None, {:?}, resume=True)",
                dir.display().to_string()
            )
        } else {
            format!("rpod run --resume --out {}", dir.display())
        }
    }
}

/// The error in the command line's words.
pub fn render(e: &Error, doing: Doing) -> String {
    match e {
        Error::Conflict(c) => conflict(c, doing).to_string(),
        Error::Interrupted(i) => format!(
            "interrupted: {i}; `{}` completes it",
            doing.resume_call(&i.dir)
        ),
        Error::Damaged(d) => damaged(d, doing),
        Error::WriteFailed { dir, .. } => format!(
            "{e}; no part of it is left behind: free the space (or lift the limit) and `{}` \
             completes the dataset",
            doing.resume_call(dir.parent().unwrap_or(dir))
        ),
        other => other.to_string(),
    }
}

/// A damaged dataset: each file on a line, and the repair.
pub fn damaged(d: &Damaged, doing: Doing) -> String {
    let mut s = format!("{} is damaged:\n", d.dir.display());
    for p in &d.problems {
        s.push_str(&format!("  {p}\n"));
    }
    s + &repair(&d.dir, doing)
}

/// How a damaged dataset is repaired.
pub fn repair(dir: &std::path::Path, doing: Doing) -> String {
    let verify = if doing.python {
        format!("rpod.open({:?})", dir.display().to_string())
    } else {
        format!("rpod verify {}", dir.display())
    };
    format!(
        "repair: `{}` moves what is damaged into {}/damaged (nothing is deleted) and flies those \
         runs again; `{verify}` then says whether it is whole",
        doing.resume_call(dir),
        dir.display()
    )
}

/// [`render`] for the analysis's errors.
pub fn render_analysis(e: &AnalysisError, doing: Doing) -> String {
    match e {
        AnalysisError::Engine(e) => render(e, doing),
        other => other.to_string(),
    }
}

/// A folder conflict with the options that resolve it, as an input error on the option at fault.
fn conflict(c: &Conflict, doing: Doing) -> InputError {
    let o = |name| doing.opt(name);
    let (key, advice) = match c {
        Conflict::NotADataset { .. } => (
            o("out"),
            format!(
                "choose another {} (or {} to write into it)",
                o("out"),
                o("force")
            ),
        ),
        Conflict::BadManifest { .. } => (
            o("out"),
            format!("choose another {} or remove it", o("out")),
        ),
        Conflict::Exists { .. } => (
            o("out"),
            format!("{} overwrites it, {} completes it", o("force"), o("resume")),
        ),
        Conflict::OtherExperiment { .. } if doing.lincov => (
            o("out"),
            format!(
                "LinCov's cells would not be its cells: choose another {}",
                o("out")
            ),
        ),
        Conflict::OtherExperiment { .. } => (
            o("out"),
            format!(
                "{} needs the same manifest",
                o(if doing.resume { "resume" } else { "shard" })
            ),
        ),
        Conflict::OtherEngine { .. } => (o("resume"), format!("use {} to start over", o("force"))),
        Conflict::ShardPartPresent { .. } => (
            o("shard"),
            format!(
                "{} skips finished parts, {} rewrites them",
                o("resume"),
                o("force")
            ),
        ),
        Conflict::NothingToResume { .. } => (o("out"), format!("run it without {}", o("resume"))),
    };
    let _ = doing.sharded;
    InputError::new(format!("{c}; {advice}")).for_key(key)
}
