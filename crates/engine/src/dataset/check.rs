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
    /// As its footer holds it: `chunk=3 runs=24576..32768 engine=0.7.0 fingerprint=…`.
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
            Damage::Duplicate { of } => write!(f, "duplicated: a copy of part-{of:06}"),
            Damage::Unchecked(why) => write!(f, "unchecked: {why}"),
            Damage::Extra => write!(f, "extra: the manifest has no such part"),
            Damage::Stray => write!(f, "stray: not a file rpod writes in runs/"),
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
            layout: Layout::of(&m),
            legacy,
        })
    }
}

/// Parts judged sound by this process, by file, with the length and time of change they had then.
static SOUND: Mutex<Option<HashMap<PathBuf, (u64, std::time::SystemTime)>>> = Mutex::new(None);

fn stamp(path: &Path) -> Option<(u64, std::time::SystemTime)> {
    let m = fs::metadata(path).ok()?;
    Some((m.len(), m.modified().ok()?))
}

/// Notes `path` as sound as it is now (a part this process just wrote).
pub(super) fn remember_sound(path: &Path) {
    if let Some(s) = stamp(path) {
        let mut g = SOUND.lock().unwrap_or_else(|e| e.into_inner());
        g.get_or_insert_with(HashMap::new)
            .insert(path.to_path_buf(), s);
    }
}

/// The check in the footer of a part's bytes, where it reads.
pub(super) fn footer_of(bytes: &[u8]) -> Option<PartCheck> {
    let meta = polars_parquet::read::_read_metadata(&mut std::io::Cursor::new(bytes)).ok()?;
    footer_in(&meta)
}

fn footer_in(meta: &polars_parquet::read::FileMetadata) -> Option<PartCheck> {
    meta.key_value_metadata()
        .iter()
        .flatten()
        .find(|kv| kv.key == PART_KEY)
        .and_then(|kv| kv.value.as_deref())
        .and_then(PartCheck::parse)
}

/// What is wrong with part `chunk`'s file, if anything.
pub(super) fn judge(ds: &Dataset, chunk: u64, expect: &Expect) -> Result<Option<Damage>> {
    let path = ds.part_path(chunk);
    let now = stamp(&path);
    {
        let g = SOUND.lock().unwrap_or_else(|e| e.into_inner());
        if now.is_some() && g.as_ref().and_then(|m| m.get(&path)) == now.as_ref() {
            return Ok(None);
        }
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
    let bytes = fs::read(&path).map_err(|e| Error::io(&path, e))?;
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
            if let Some(damage) = judge(self, c, &expect)? {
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

/// Moves every damaged file of `runs/` whose part `owned` accepts (files that are no part of the
/// manifest, whoever finds them) into `damaged/`, with its index entry; returns what moved where.
pub fn heal(ds: &Dataset, owned: impl Fn(u64) -> bool) -> Result<Vec<Healed>> {
    let v = verify(ds)?;
    let mut moved = Vec::new();
    for p in &v.problems {
        let name = p
            .file
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let chunk = super::part_number(&name);
        let theirs = match chunk {
            Some(c) => p.damage != Damage::Extra && !owned(c),
            None => false,
        };
        if theirs {
            continue;
        }
        let dir = ds.damaged_dir();
        fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        // Never over an earlier move: the first free name.
        let to = (0..)
            .map(|k| {
                dir.join(if k == 0 {
                    name.clone()
                } else {
                    format!("{name}.{k}")
                })
            })
            .find(|t| !t.exists())
            .expect("a free name");
        match fs::rename(&p.file, &to) {
            Ok(()) => moved.push(Healed {
                problem: p.clone(),
                to,
            }),
            // A sibling shard moved it first.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(Error::io(&p.file, e)),
        }
        if let Some(c) = chunk {
            let _ = fs::remove_file(ds.check_path(c));
        }
    }
    Ok(moved)
}
