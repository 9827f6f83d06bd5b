//! Each part carries its own check, so that it can be judged alone: the key `rpod.part` of its
//! footer (the part, its runs, the engine and the manifest's fingerprint) and an entry of the
//! dataset's index, `index/part-NNNNNN.toml` (the same, and the file's length and CRC-32), written
//! before the part is linked into place. [`verify`] judges every file of `runs/` against both;
//! [`heal`] moves what is damaged into `damaged/`, never deleting it, for a resume to fly again.
//! Readers take only parts that verify ([`Dataset::sound_chunks`]), each judged once a process.

use super::{Completeness, Dataset, Layout, completeness_with};
use crate::error::{Damaged, Error, Result};
use std::collections::{BTreeSet, HashMap};
use std::fs;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The footer key that holds a part's check.
pub const PART_KEY: &str = "rpod.part";

/// The first engine whose parts carry checks: an older dataset's parts are judged by their rows.
const CHECKS_SINCE: [u64; 3] = [0, 7, 0];

/// What a part says of itself.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartCheck {
    /// Its number.
    pub chunk: u64,
    /// Its global runs.
    pub runs: Range<u64>,
    /// The engine version that wrote it.
    pub engine: String,
    /// Its manifest's fingerprint.
    pub fingerprint: String,
}

impl PartCheck {
    /// As its footer holds it: `chunk=3 runs=24576..32768 engine=0.7.1 fingerprint=…`.
    pub fn footer(&self) -> String {
        format!(
            "chunk={} runs={}..{} engine={} fingerprint={}",
            self.chunk, self.runs.start, self.runs.end, self.engine, self.fingerprint
        )
    }

    fn parse(text: &str) -> Option<PartCheck> {
        let mut fields: HashMap<&str, &str> = HashMap::new();
        for w in text.split_whitespace() {
            let (k, v) = w.split_once('=')?;
            fields.insert(k, v.trim_matches('"'));
        }
        let (a, b) = fields.get("runs")?.split_once("..")?;
        Some(PartCheck {
            chunk: fields.get("chunk")?.parse().ok()?,
            runs: a.parse().ok()?..b.parse().ok()?,
            engine: fields.get("engine")?.to_string(),
            fingerprint: fields.get("fingerprint")?.to_string(),
        })
    }
}

/// A part's entry in the dataset's index: its check, and its file's length and CRC-32.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct Entry {
    pub(super) check: PartCheck,
    pub(super) bytes: u64,
    pub(super) crc32: u32,
}

impl Entry {
    pub(super) fn text(&self) -> String {
        format!(
            "{}\nbytes={}\ncrc32={:08x}\n",
            self.check.footer(),
            self.bytes,
            self.crc32
        )
    }

    fn parse(text: &str) -> Option<Entry> {
        let mut bytes = None;
        let mut crc32 = None;
        let mut rest = Vec::new();
        for w in text.split_whitespace() {
            match w.split_once('=') {
                Some(("bytes", v)) => bytes = v.parse().ok(),
                Some(("crc32", v)) => crc32 = u32::from_str_radix(v, 16).ok(),
                _ => rest.push(w),
            }
        }
        Some(Entry {
            check: PartCheck::parse(&rest.join(" "))?,
            bytes: bytes?,
            crc32: crc32?,
        })
    }
}

/// What is wrong with a file of `runs/`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Damage {
    /// Shorter than when it was written.
    Truncated {
        /// Its length now.
        bytes: u64,
        /// Its length when written.
        written: u64,
    },
    /// Its bytes are not those written (the checksum differs), or its footer disagrees with them.
    Corrupt(String),
    /// It does not read as Parquet, and the index does not say what it was.
    Unreadable(String),
    /// Written by another engine version than the dataset's.
    OtherEngine {
        /// That version.
        engine: String,
    },
    /// Written for another manifest.
    Foreign {
        /// That manifest's fingerprint.
        fingerprint: String,
    },
    /// A copy of another part under this part's name.
    Duplicate {
        /// The part whose runs it holds.
        of: u64,
    },
    /// It cannot be judged: no check in its footer, or no entry in the index.
    Unchecked(&'static str),
    /// A part the manifest does not have.
    Extra,
    /// Not a file rpod writes there.
    Stray,
    /// Listed, then gone before it was read (a sibling's resume moved it): not counted.
    Gone,
}

impl std::fmt::Display for Damage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Damage::Truncated { bytes, written } => {
                write!(f, "truncated: {bytes} of the {written} bytes written")
            }
            Damage::Corrupt(what) => write!(f, "corrupt: {what}"),
            Damage::Unreadable(e) => write!(f, "does not read as Parquet ({e})"),
            Damage::Foreign { fingerprint } => write!(
                f,
                "foreign: a part of another manifest (fingerprint {fingerprint})"
            ),
            Damage::OtherEngine { engine } => {
                write!(f, "foreign: written by engine {engine}, not the dataset's")
            }
            Damage::Duplicate { of } => write!(f, "duplicated: a copy of part-{of:06}"),
            Damage::Unchecked(why) => write!(f, "unchecked: {why}"),
            Damage::Extra => write!(f, "extra: the manifest has no such part"),
            Damage::Stray => write!(f, "stray: not a file rpod writes in runs/"),
            Damage::Gone => write!(f, "gone while it was read"),
        }
    }
}

/// A damaged file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Problem {
    /// The file.
    pub file: PathBuf,
    /// What is wrong with it.
    pub damage: Damage,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.file.display(), self.damage)
    }
}

/// What [`verify`] found.
#[derive(Clone, Debug, Default)]
pub struct Verdict {
    /// Every damaged file.
    pub problems: Vec<Problem>,
    /// The parts that verify.
    pub sound: BTreeSet<u64>,
    /// How far the dataset is, counting only the parts that verify.
    pub completeness: Completeness,
    /// The parts of fixed-count scenarios that are not there (the damaged ones aside).
    pub missing: Vec<PathBuf>,
}

impl Verdict {
    /// Whether the dataset is whole: nothing damaged, every part there.
    pub fn whole(&self) -> bool {
        self.problems.is_empty() && self.completeness.complete()
    }
}

/// What a dataset's parts must be: its manifest's fingerprint and layout.
pub(super) struct Expect {
    fingerprint: String,
    /// The engine version that wrote the dataset.
    engine: Option<String>,
    layout: Layout,
    /// Written before parts carried checks.
    legacy: bool,
}

impl Expect {
    pub(super) fn of(ds: &Dataset) -> Result<Expect> {
        let (m, notes) = ds.stored_manifest()?.ok_or_else(|| {
            crate::InputError::new(format!(
                "{} is not an rpod dataset (no manifest.toml)",
                ds.root.display()
            ))
        })?;
        let engine = notes.as_ref().map(|n| n.version.clone());
        let legacy = notes.is_some_and(|n| {
            let v: Vec<u64> = n
                .version
                .split('.')
                .filter_map(|x| x.parse().ok())
                .collect();
            v.as_slice() < CHECKS_SINCE.as_slice()
        });
        Ok(Expect {
            fingerprint: m.fingerprint(),
            engine,
            layout: Layout::of(&m),
            legacy,
        })
    }
}

/// Parts judged sound by this process, by file, with the length and time of change they had then.
static SOUND: Mutex<Option<HashMap<PathBuf, Stamp>>> = Mutex::new(None);

/// A file as it is now: length and time of change, and where the system says, its inode and the
/// time its inode changed (a copy with its time kept, `cp -p`, is another inode).
type Stamp = (u64, std::time::SystemTime, u64, i64);

fn stamp(path: &Path) -> Option<Stamp> {
    let m = fs::metadata(path).ok()?;
    #[cfg(unix)]
    let (ino, ctime) = {
        use std::os::unix::fs::MetadataExt;
        (m.ino(), m.ctime_nsec() + 1_000_000_000 * m.ctime())
    };
    #[cfg(not(unix))]
    let (ino, ctime) = (0, 0);
    Some((m.len(), m.modified().ok()?, ino, ctime))
}

/// Notes `path` as sound as it is now (a part this process just wrote).
pub(super) fn remember_sound(path: &Path) {
    if let Some(s) = stamp(path) {
        let mut g = SOUND.lock().unwrap_or_else(|e| e.into_inner());
        g.get_or_insert_with(HashMap::new)
            .insert(path.to_path_buf(), s);
    }
}

fn footer_in(meta: &polars_parquet::read::FileMetadata) -> Option<PartCheck> {
    meta.key_value_metadata()
        .iter()
        .flatten()
        .find(|kv| kv.key == PART_KEY)
        .and_then(|kv| kv.value.as_deref())
        .and_then(PartCheck::parse)
}

/// Whether `path` was judged sound by this process as it is now.
fn remembered(path: &Path) -> bool {
    let now = stamp(path);
    let g = SOUND.lock().unwrap_or_else(|e| e.into_inner());
    now.is_some() && g.as_ref().and_then(|m| m.get(path)) == now.as_ref()
}

/// What is wrong with part `chunk`'s file, if anything.
pub(super) fn judge(ds: &Dataset, chunk: u64, expect: &Expect) -> Result<Option<Damage>> {
    let path = ds.part_path(chunk);
    if remembered(&path) {
        return Ok(None);
    }
    let damage = judge_bytes(ds, chunk, expect)?;
    if damage.is_none() {
        remember_sound(&path);
    }
    Ok(damage)
}

fn judge_bytes(ds: &Dataset, chunk: u64, expect: &Expect) -> Result<Option<Damage>> {
    if chunk >= expect.layout.chunk_count() {
        return Ok(Some(Damage::Extra));
    }
    let path = ds.part_path(chunk);
    let bytes = match fs::read(&path) {
        Ok(b) => b,
        // Moved aside by a sibling's resume since it was listed: nothing to judge.
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Some(Damage::Gone)),
        Err(e) => return Err(Error::io(&path, e)),
    };
    let len = bytes.len() as u64;
    let entry = fs::read_to_string(ds.check_path(chunk))
        .ok()
        .and_then(|t| Entry::parse(&t));
    let meta = match polars_parquet::read::_read_metadata(&mut std::io::Cursor::new(&bytes)) {
        Ok(m) => m,
        Err(e) => {
            return Ok(Some(match &entry {
                Some(en) if len < en.bytes => Damage::Truncated {
                    bytes: len,
                    written: en.bytes,
                },
                Some(_) => Damage::Corrupt(format!("its footer does not read ({e})")),
                None => Damage::Unreadable(e.to_string()),
            }));
        }
    };
    let range = expect.layout.chunk_range(chunk);
    let rows_right = meta.num_rows as u64 == range.end - range.start;
    let Some(check) = footer_in(&meta) else {
        return Ok(match (expect.legacy, rows_right) {
            (true, true) => None,
            (true, false) => Some(Damage::Corrupt(format!(
                "{} rows where the part has {}",
                meta.num_rows,
                range.end - range.start
            ))),
            (false, _) => Some(Damage::Unchecked("its footer carries no rpod check")),
        });
    };
    if check.fingerprint != expect.fingerprint {
        return Ok(Some(Damage::Foreign {
            fingerprint: check.fingerprint,
        }));
    }
    if expect.engine.as_ref().is_some_and(|e| *e != check.engine) {
        return Ok(Some(Damage::OtherEngine {
            engine: check.engine,
        }));
    }
    if check.chunk != chunk {
        return Ok(Some(Damage::Duplicate { of: check.chunk }));
    }
    if check.runs != range || !rows_right {
        return Ok(Some(Damage::Corrupt(format!(
            "it holds {} rows of runs {:?}, where the part is runs {range:?}",
            meta.num_rows, check.runs
        ))));
    }
    let Some(entry) = entry else {
        return Ok(Some(Damage::Unchecked(
            "the dataset's index has no entry for it",
        )));
    };
    if len < entry.bytes {
        return Ok(Some(Damage::Truncated {
            bytes: len,
            written: entry.bytes,
        }));
    }
    if len != entry.bytes || crc32fast::hash(&bytes) != entry.crc32 {
        return Ok(Some(Damage::Corrupt(
            "its bytes are not those written (their checksum differs)".into(),
        )));
    }
    Ok(None)
}

/// The files of `runs/` but rpod's own files in flight: each part by its number, and the others.
fn listing(ds: &Dataset) -> Result<(BTreeSet<u64>, Vec<PathBuf>)> {
    let dir = ds.runs_dir();
    let (mut parts, mut others) = (BTreeSet::new(), Vec::new());
    let entries = match fs::read_dir(&dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((parts, others)),
        Err(e) => return Err(Error::io(&dir, e)),
    };
    for e in entries {
        let e = e.map_err(|e| Error::io(&dir, e))?;
        let name = e.file_name().to_string_lossy().to_string();
        if name.starts_with(".tmp-") {
            continue;
        }
        match super::part_number(&name) {
            Some(c) => {
                parts.insert(c);
            }
            None => others.push(e.path()),
        }
    }
    others.sort();
    Ok((parts, others))
}

/// Judges every file of the dataset's `runs/`, and how far the parts that verify take it.
pub fn verify(ds: &Dataset) -> Result<Verdict> {
    let expect = Expect::of(ds)?;
    let (parts, others) = listing(ds)?;
    let mut v = Verdict::default();
    for c in parts {
        match judge(ds, c, &expect)? {
            None => {
                v.sound.insert(c);
            }
            Some(Damage::Gone) => {}
            Some(damage) => v.problems.push(Problem {
                file: ds.part_path(c),
                damage,
            }),
        }
    }
    v.problems.extend(others.into_iter().map(|file| Problem {
        file,
        damage: Damage::Stray,
    }));
    v.completeness = completeness_with(ds, &expect.layout, &v.sound)?;
    let damaged: BTreeSet<&Path> = v.problems.iter().map(|p| p.file.as_path()).collect();
    v.missing = expect
        .layout
        .fixed_chunks()
        .filter(|c| !v.sound.contains(c))
        .map(|c| ds.part_path(c))
        .filter(|p| !damaged.contains(p.as_path()))
        .collect();
    Ok(v)
}

impl Dataset {
    /// The dataset's index of part checks.
    pub fn index_dir(&self) -> PathBuf {
        self.root.join("index")
    }
    /// Part `chunk`'s entry in the index.
    pub fn check_path(&self, chunk: u64) -> PathBuf {
        self.index_dir().join(format!("part-{chunk:06}.toml"))
    }
    /// Where a resume moves damaged files: kept, never deleted.
    pub fn damaged_dir(&self) -> PathBuf {
        self.root.join("damaged")
    }

    /// The parts present, each verified: a [`Damaged`] error naming every part that does not
    /// verify (files that are not parts are not read, and not judged here).
    pub fn sound_chunks(&self) -> Result<BTreeSet<u64>> {
        let expect = Expect::of(self)?;
        let (parts, _) = listing(self)?;
        let mut problems = Vec::new();
        for &c in &parts {
            if let Some(damage) = judge(self, c, &expect)?.filter(|d| *d != Damage::Gone) {
                problems.push(
                    Problem {
                        file: self.part_path(c),
                        damage,
                    }
                    .to_string(),
                );
            }
        }
        if !problems.is_empty() {
            return Err(Damaged {
                dir: self.root.clone(),
                problems,
            }
            .into());
        }
        Ok(parts)
    }

    /// Part `chunk`'s file, verified.
    pub(super) fn sound_part(&self, chunk: u64) -> Result<PathBuf> {
        // Read batch by batch: the manifest is read only for a part not judged yet.
        if remembered(&self.part_path(chunk)) {
            return Ok(self.part_path(chunk));
        }
        let expect = Expect::of(self)?;
        match judge(self, chunk, &expect)? {
            None => Ok(self.part_path(chunk)),
            Some(damage) => Err(Damaged {
                dir: self.root.clone(),
                problems: vec![
                    Problem {
                        file: self.part_path(chunk),
                        damage,
                    }
                    .to_string(),
                ],
            }
            .into()),
        }
    }
}

/// A damaged file a resume moved aside.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Healed {
    /// What was wrong with it, and where it was.
    pub problem: Problem,
    /// Where it is now.
    pub to: PathBuf,
}

impl Healed {
    /// Whether its runs are the manifest's, to be flown again (not an extra or stray file).
    pub fn reflown(&self) -> bool {
        !matches!(self.problem.damage, Damage::Extra | Damage::Stray)
    }
}

impl std::fmt::Display for Healed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "healed: {}; moved to {}",
            self.problem,
            self.to.display()
        )?;
        if self.reflown() {
            write!(f, ", its runs flown again")?;
        }
        Ok(())
    }
}

/// Moves every damaged file of `runs/` whose part `owned` accepts (files that are no part of the
/// manifest, whoever finds them) into `damaged/`, with its index entry; returns what moved where.
pub fn heal(ds: &Dataset, owned: impl Fn(u64) -> bool) -> Result<Vec<Healed>> {
    let expect = Expect::of(ds)?;
    let (parts, others) = listing(ds)?;
    let mut damaged: Vec<Problem> = Vec::new();
    for c in parts {
        // A sibling's parts are the sibling's to judge (and may be in the middle of being written).
        let extra = c >= expect.layout.chunk_count();
        if !extra && !owned(c) {
            continue;
        }
        if let Some(damage) = judge(ds, c, &expect)?.filter(|d| *d != Damage::Gone) {
            damaged.push(Problem {
                file: ds.part_path(c),
                damage,
            });
        }
    }
    damaged.extend(others.into_iter().map(|file| Problem {
        file,
        damage: Damage::Stray,
    }));
    let dir = ds.damaged_dir();
    let mut moved = Vec::new();
    for p in damaged {
        fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        let name = p
            .file
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let Some(to) = move_aside(&p.file, &dir, &name)? else {
            continue;
        };
        if let Some(c) = super::part_number(&name) {
            let _ = fs::remove_file(ds.check_path(c));
        }
        moved.push(Healed { problem: p, to });
    }
    Ok(moved)
}

/// Moves `file` into `dir` under `name`, or the first of `name.1`, `name.2`, … that is free (a
/// link never replaces a file, so an earlier move is never lost); `None` where the file is gone
/// already (a sibling moved it first).
fn move_aside(file: &Path, dir: &Path, name: &str) -> Result<Option<PathBuf>> {
    for k in 0.. {
        let to = dir.join(if k == 0 {
            name.to_string()
        } else {
            format!("{name}.{k}")
        });
        match fs::hard_link(file, &to) {
            Ok(()) => {
                return match fs::remove_file(file) {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::io(file, e)),
                    _ => Ok(Some(to)),
                };
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            // No hard links here: a rename to a name that is free now.
            Err(_) if to.exists() => continue,
            Err(_) => {
                return match fs::rename(file, &to) {
                    Ok(()) => Ok(Some(to)),
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
                    Err(e) => Err(Error::io(file, e)),
                };
            }
        }
    }
    unreachable!("a free name")
}
