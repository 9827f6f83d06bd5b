//! The dataset folder: `manifest.toml` (the manifest as run, with the engine's notes), `runs/part-*.parquet`
//! (one file per chunk of runs, written whole and linked into place, each with its check in its footer
//! and in `index/`: [`check`]), `summary.parquet`, `trends.parquet`, and `COMPLETE` once every part
//! verifies.
//!
//! Runs are cut into chunks of [`CHUNK_RUNS`] consecutive global indices. A chunk's file depends only
//! on the manifest, so whole runs, shards and resumed runs write the same bytes.

use crate::error::{Error, InputError, Result};
use crate::manifest::{Compression, ENGINE_MARKER, Manifest, Zone};
use crate::record::{BurnLists, RunRecord};
use crate::schema::runs;
use crate::schema::{self, Groups, Values, runs_columns};
use polars::prelude::*;
use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

pub mod check;
mod completeness;
mod layout;
mod part;

pub use check::{Damage, Healed, PART_KEY, PartCheck, Problem, Verdict, heal, verify};
pub use completeness::{CellProgress, Completeness, completeness, completeness_with, progress};
pub use layout::{Block, Layout};

/// Runs per part file (and per row group).
pub const CHUNK_RUNS: u64 = 8192;

/// Parts a dataset of `runs` runs has.
pub fn chunk_count(runs: u64) -> u64 {
    runs.div_ceil(CHUNK_RUNS)
}

/// The runs of part `chunk` of a dataset of `runs` runs.
pub fn chunk_range(chunk: u64, runs: u64) -> std::ops::Range<u64> {
    chunk * CHUNK_RUNS..((chunk + 1) * CHUNK_RUNS).min(runs)
}

/// What the engine notes about a dataset in its copy of the manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineNotes {
    /// The engine version that wrote the dataset.
    pub version: String,
    /// The manifest's fingerprint ([`Manifest::fingerprint`]).
    pub fingerprint: String,
    /// Runs in the dataset.
    pub runs: u64,
    /// Cells in the dataset.
    pub cells: u64,
    /// Runs a part ([`CHUNK_RUNS`] when it was written).
    pub chunk_runs: u64,
}

/// A dataset folder.
#[derive(Clone, Debug)]
pub struct Dataset {
    /// The folder.
    pub root: PathBuf,
}

impl Dataset {
    /// The dataset at `root` (nothing is read or written yet).
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Dataset { root: root.into() }
    }
    /// The folder of the part files.
    pub fn runs_dir(&self) -> PathBuf {
        self.root.join("runs")
    }
    /// Part `chunk`'s file.
    pub fn part_path(&self, chunk: u64) -> PathBuf {
        self.runs_dir().join(format!("part-{chunk:06}.parquet"))
    }
    /// The manifest as run.
    pub fn manifest_path(&self) -> PathBuf {
        self.root.join("manifest.toml")
    }
    /// The per-cell summary.
    pub fn summary_path(&self) -> PathBuf {
        self.root.join("summary.parquet")
    }
    /// Every cell's Δv budgets, a row a cell and budget (where a scenario sets budgets).
    pub fn budgets_path(&self) -> PathBuf {
        self.root.join("budgets.parquet")
    }
    /// The error budget (`rpod sensitivity`).
    pub fn sensitivity_path(&self) -> PathBuf {
        self.root.join("sensitivity.parquet")
    }
    /// The linear covariance of the cells (`rpod lincov`).
    pub fn lincov_path(&self) -> PathBuf {
        self.root.join("lincov.parquet")
    }
    /// The fitted trends.
    pub fn trends_path(&self) -> PathBuf {
        self.root.join("trends.parquet")
    }
    /// The marker written once every part is present.
    pub fn complete_path(&self) -> PathBuf {
        self.root.join("COMPLETE")
    }
    /// The figures' folder.
    pub fn plots_dir(&self) -> PathBuf {
        self.root.join("plots")
    }

    /// Whether the folder holds anything but rpod's files in flight (`.tmp-*`: a sibling shard may be
    /// writing the manifest this instant).
    pub fn exists_nonempty(&self) -> bool {
        fs::read_dir(&self.root)
            .map(|d| {
                d.flatten().any(|e| {
                    let name = e.file_name();
                    let name = name.to_string_lossy();
                    // LinCov of a manifest may be written before its run.
                    !name.starts_with(".tmp-") && name != "lincov.parquet"
                })
            })
            .unwrap_or(false)
    }

    /// Whether every part is present and the summary built.
    pub fn is_complete(&self) -> bool {
        self.complete_path().exists()
    }

    /// The chunks whose part files are present (complete by construction).
    pub fn present_chunks(&self) -> Result<BTreeSet<u64>> {
        let dir = self.runs_dir();
        let mut set = BTreeSet::new();
        let entries = match fs::read_dir(&dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(set),
            Err(e) => return Err(Error::io(&dir, e)),
        };
        for e in entries {
            let e = e.map_err(|e| Error::io(&dir, e))?;
            if let Some(c) = part_number(&e.file_name().to_string_lossy()) {
                set.insert(c);
            }
        }
        Ok(set)
    }

    /// Removes the leftovers of parts and index entries that were being written when a run was
    /// killed: only a writer's that is gone (a process of this host no longer running, or an hour
    /// old), and of parts only those of the chunks `owned` says are ours, so that a writer running
    /// beside us (a sibling shard, a twin of this one) keeps its own.
    pub fn remove_stale_temporaries(&self, owned: impl Fn(u64) -> bool) -> Result<()> {
        for (dir, parts) in [(self.runs_dir(), true), (self.index_dir(), false)] {
            let Ok(entries) = fs::read_dir(&dir) else {
                continue;
            };
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().to_string();
                let Some(tmp) = Temporary::parse(&name) else {
                    continue;
                };
                let ours = !parts || part_number(tmp.name).is_some_and(&owned);
                if ours && tmp.stale(&e.path()) {
                    match fs::remove_file(e.path()) {
                        Err(err) if err.kind() != std::io::ErrorKind::NotFound => {
                            return Err(Error::io(&e.path(), err));
                        }
                        _ => {}
                    }
                }
            }
        }
        Ok(())
    }

    /// Reads the manifest copy and the engine's notes, if the folder has them.
    pub fn stored_manifest(&self) -> Result<Option<(Manifest, Option<EngineNotes>)>> {
        let path = self.manifest_path();
        if !path.exists() {
            return Ok(None);
        }
        let text = fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        let m = Manifest::parse(&path, &text)?;
        let notes = text
            .find(ENGINE_MARKER)
            .and_then(|i| parse_notes(&text[i..]));
        Ok(Some((m, notes)))
    }

    /// The dataset at `root` and the manifest it was run from; bad input where the folder holds no
    /// dataset.
    pub fn open(root: impl Into<PathBuf>) -> Result<(Dataset, Manifest)> {
        let ds = Dataset::new(root);
        let (m, _) = ds.stored_manifest()?.ok_or_else(|| {
            InputError::new(format!(
                "{} is not an rpod dataset (no manifest.toml)",
                ds.root.display()
            ))
        })?;
        Ok((ds, m))
    }

    /// [`Dataset::open`], and every part present verified ([`Dataset::sound_chunks`]), every part
    /// there where it is marked complete: what the commands that read a dataset open it with, so
    /// that none reports on data it cannot read. A folder without `runs/` (a summary kept alone, as
    /// the committed baselines are) has nothing to verify.
    pub fn open_sound(root: impl Into<PathBuf>) -> Result<(Dataset, Manifest)> {
        let (ds, m) = Dataset::open(root)?;
        if !ds.runs_dir().exists() {
            // A summary kept without its runs (a committed baseline): nothing to verify.
            return Ok((ds, m));
        }
        if ds.is_complete() {
            // It says it is whole: a part gone since is as damaging as one broken.
            let v = check::verify(&ds)?;
            if !v.whole() {
                let mut problems: Vec<String> = v.problems.iter().map(|p| p.to_string()).collect();
                problems.extend(
                    v.missing
                        .iter()
                        .map(|p| format!("{}: missing", p.display())),
                );
                if problems.is_empty() {
                    problems.push(v.completeness.describe());
                }
                return Err(crate::error::Damaged {
                    dir: ds.root.clone(),
                    problems,
                }
                .into());
            }
        } else {
            ds.sound_chunks()?;
        }
        Ok((ds, m))
    }

    /// Writes the manifest as run, with the engine's notes, atomically.
    pub fn write_manifest(&self, m: &Manifest) -> Result<()> {
        let notes = EngineNotes {
            version: crate::VERSION.to_string(),
            fingerprint: m.fingerprint(),
            runs: m.run_count(),
            cells: m.cell_count(),
            chunk_runs: CHUNK_RUNS,
        };
        let mut text = format!(
            "{}\n{ENGINE_MARKER}\n[engine]\nversion = \"{}\"\nfingerprint = \"{}\"\nruns = {}\ncells = {}\nchunk_runs = {}\n",
            m.text.trim_end(),
            notes.version,
            notes.fingerprint,
            notes.runs,
            notes.cells,
            notes.chunk_runs
        );
        // Where a relative path in it names a file (an ephemeris), the copy in another folder
        // still finds it: the folder it is relative to.
        if m.scenarios.iter().any(|s| s.ephemeris.is_some()) {
            let origin = toml::Value::String(m.base_dir.to_string_lossy().into_owned());
            text.push_str(&format!("origin = {origin}\n"));
        }
        write_atomic(&self.manifest_path(), text.as_bytes())
    }

    /// Writes one chunk's rows as a part file, with its check (the footer's and the index's): to a
    /// temporary name, its index entry, then linked into place, so that a part on disk is whole and
    /// judged by its entry. The temporary name carries the chunk, so a resume can tell its own
    /// leftovers from a sibling shard's. `groups`: the optional columns the manifest's parts carry;
    /// `fingerprint`: the manifest's.
    pub fn write_part(
        &self,
        chunk: u64,
        records: &[RunRecord],
        groups: Groups,
        compression: Compression,
        fingerprint: &str,
    ) -> Result<()> {
        let runs = match (records.first(), records.last()) {
            (Some(a), Some(b)) => a.ids.run..b.ids.run + 1,
            _ => 0..0,
        };
        let check = check::PartCheck {
            chunk,
            runs,
            engine: crate::VERSION.to_string(),
            fingerprint: fingerprint.to_string(),
        };
        let tmp = temporary_beside(&self.part_path(chunk));
        let failed = |e: Error| {
            let reason = match e {
                Error::Io { source, .. } => source.to_string(),
                // The Parquet writer wraps the system's words in its own.
                Error::Polars(p) => {
                    let p = p.to_string();
                    p.rsplit_once("IO error: ")
                        .map_or(p.clone(), |(_, r)| r.to_string())
                }
                other => return other,
            };
            Error::WriteFailed {
                dir: self.runs_dir(),
                what: format!("part {chunk}"),
                reason,
            }
        };
        let written = (|| {
            let file = fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
            let mut out = Summing::new(std::io::BufWriter::with_capacity(1 << 20, file));
            part::write(
                &mut out,
                records,
                groups,
                parquet_compression(compression).into(),
                &check.footer(),
            )?;
            let (bytes, crc32) = out.finish().map_err(|e| Error::io(&tmp, e))?;
            let entry = check::Entry {
                check,
                bytes,
                crc32,
            };
            let index = self.index_dir();
            fs::create_dir_all(&index).map_err(|e| Error::io(&index, e))?;
            let before = fs::read(self.check_path(chunk)).ok();
            write_atomic(&self.check_path(chunk), entry.text().as_bytes())?;
            link_into_place(&tmp, &self.part_path(chunk), &entry).inspect_err(|_| {
                // The part there keeps the entry it had (none: none), never one made from it.
                let _ = match &before {
                    Some(b) => write_atomic(&self.check_path(chunk), b),
                    None => fs::remove_file(self.check_path(chunk)).map_err(|e| Error::io(&tmp, e)),
                };
            })
        })();
        // Linked or failed, the temporary name goes: no file that looks like a part is left over.
        let _ = fs::remove_file(&tmp);
        written.map_err(failed)?;
        check::remember_sound(&self.part_path(chunk));
        Ok(())
    }

    /// The sound parts, in run order, or an error where the dataset holds none.
    pub fn run_parts(&self) -> Result<Vec<PathBuf>> {
        let chunks = self.sound_chunks()?;
        if chunks.is_empty() {
            return Err(InputError::new(format!(
                "{} holds no runs (no runs/part-*.parquet)",
                self.root.display()
            ))
            .into());
        }
        Ok(chunks.iter().map(|c| self.part_path(*c)).collect())
    }

    /// Every run present, ordered by run: the parts read whole, one after another (for tests and
    /// small datasets; queries read the columns they need).
    pub fn read_runs(&self) -> Result<DataFrame> {
        let mut out: Option<DataFrame> = None;
        for p in self.run_parts()? {
            let part = read_parquet(&p, None)?;
            match out.as_mut() {
                None => out = Some(part),
                Some(o) => {
                    o.vstack_mut(&part)?;
                }
            }
        }
        let mut out = out.expect("a dataset with parts");
        out.rechunk_mut();
        Ok(out)
    }

    /// Run `run`'s row, every column (`None` where the run is not present): the part that holds it
    /// found by its `run` column alone.
    pub fn run_row(&self, run: u64) -> Result<Option<DataFrame>> {
        for p in self.run_parts()? {
            let ids = read_parquet(&p, Some(&[runs::RUN.name]))?;
            let ids = ids.column(runs::RUN.name)?.cast(&DataType::UInt64)?;
            if let Some(i) = ids.u64()?.iter().position(|r| r == Some(run)) {
                return Ok(Some(read_parquet(&p, None)?.slice(i as i64, 1)));
            }
        }
        Ok(None)
    }

    /// The `ok` runs' `dv_total_mps` of part `chunk`, in run order.
    pub fn read_ok_dv(&self, chunk: u64) -> Result<Vec<f64>> {
        let p = self.sound_part(chunk)?;
        let df = read_parquet(&p, Some(&[runs::STATUS.name, runs::DV_TOTAL_MPS.name]))?;
        let ok = crate::record::Status::Ok.as_str();
        let status = df.column(runs::STATUS.name)?.str()?;
        let dv = df.column(runs::DV_TOTAL_MPS.name)?.f64()?;
        Ok(status
            .iter()
            .zip(dv.iter())
            .filter(|(s, _)| *s == Some(ok))
            .map(|(_, x)| x.unwrap_or(f64::NAN))
            .collect())
    }

    /// The `ok` runs' `dv_total_mps` of part `chunk`, each with its violation of `zone` (`None`
    /// where the run does not have the zone), in run order.
    pub fn read_ok_judged(&self, chunk: u64, zone: Zone) -> Result<Vec<(f64, Option<bool>)>> {
        let p = self.sound_part(chunk)?;
        let df = read_parquet(
            &p,
            Some(&[
                runs::STATUS.name,
                runs::DV_TOTAL_MPS.name,
                zone.column_name(),
            ]),
        )?;
        let ok = crate::record::Status::Ok.as_str();
        let status = df.column(runs::STATUS.name)?.str()?;
        let dv = df.column(runs::DV_TOTAL_MPS.name)?.f64()?;
        let broke = df.column(zone.column_name())?.bool()?;
        Ok(status
            .iter()
            .zip(dv.iter())
            .zip(broke.iter())
            .filter(|((s, _), _)| *s == Some(ok))
            .map(|((_, x), b)| (x.unwrap_or(f64::NAN), b))
            .collect())
    }

    /// The value of float column `column` in run `run`'s row, where the run is present (an error
    /// where the dataset has no such column).
    pub fn run_value(&self, run: u64, column: &str) -> Result<Option<f64>> {
        let Some(row) = self.run_row(run)? else {
            return Ok(None);
        };
        Ok(row.column(column)?.f64().ok().and_then(|c| c.get(0)))
    }
}

/// A Parquet file's columns `columns` (all where `None`), read eagerly.
pub fn read_parquet(path: &Path, columns: Option<&[&str]>) -> Result<DataFrame> {
    let file = fs::File::open(path).map_err(|e| Error::io(path, e))?;
    Ok(ParquetReader::new(file)
        .with_columns(columns.map(|c| c.iter().map(|c| c.to_string()).collect()))
        .finish()?)
}

/// The number of the part named `name` (`part-000003.parquet`), if it is a part's name.
fn part_number(name: &str) -> Option<u64> {
    let num = name.strip_prefix("part-")?.strip_suffix(".parquet")?;
    // Exactly the name rpod gives it: `part-0000003.parquet` is no alias of part 3.
    let c: u64 = num.parse().ok()?;
    (format!("{c:06}") == num).then_some(c)
}

fn parse_notes(s: &str) -> Option<EngineNotes> {
    let body = &s[s.find("[engine]")?..];
    let t: toml::Table = toml::from_str(body).ok()?;
    let e = t.get("engine")?.as_table()?;
    Some(EngineNotes {
        version: e.get("version")?.as_str()?.to_string(),
        fingerprint: e.get("fingerprint")?.as_str()?.to_string(),
        runs: e.get("runs")?.as_integer()? as u64,
        cells: e.get("cells")?.as_integer()? as u64,
        chunk_runs: e.get("chunk_runs")?.as_integer()? as u64,
    })
}

/// A temporary name beside `path`, for writing it whole and renaming (or linking) it into place:
/// `.tmp-<name>-<host>-<process>-<count>`, so that a resume can tell a writer that is gone from one
/// that still runs ([`Temporary`]).
fn temporary_beside(path: &Path) -> PathBuf {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    // Process and a per-process count: threads of one process (a library caller) may write the same
    // file at once, as sibling shards' processes may.
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    dir.join(format!(".tmp-{name}-{}-{}-{k}", host(), std::process::id()))
}

/// This host's name, without dashes (they separate a temporary name's fields).
fn host() -> &'static str {
    static HOST: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HOST.get_or_init(|| {
        fs::read_to_string("/proc/sys/kernel/hostname")
            .ok()
            .or_else(|| std::env::var("HOSTNAME").ok())
            .map(|h| h.trim().replace('-', "_"))
            .filter(|h| !h.is_empty())
            .unwrap_or_else(|| "host".into())
    })
}

/// A temporary file's name taken apart.
struct Temporary<'a> {
    /// The file it is to become.
    name: &'a str,
    host: &'a str,
    pid: &'a str,
}

impl<'a> Temporary<'a> {
    fn parse(file: &'a str) -> Option<Temporary<'a>> {
        let mut f = file.strip_prefix(".tmp-")?.rsplitn(4, '-');
        let (_count, pid, host, name) = (f.next()?, f.next()?, f.next()?, f.next()?);
        Some(Temporary { name, host, pid })
    }

    /// Whether its writer is gone: a process of this host that no longer runs (where /proc says), or
    /// a file an hour old.
    fn stale(&self, path: &Path) -> bool {
        let here = Path::new("/proc/self").exists() && self.host == host();
        if here && !Path::new("/proc").join(self.pid).exists() {
            return true;
        }
        fs::metadata(path)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age > std::time::Duration::from_secs(3600))
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename; a failed
/// write leaves no temporary behind.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temporary_beside(path);
    let done = fs::write(&tmp, bytes)
        .map_err(|e| Error::io(&tmp, e))
        .and_then(|()| fs::rename(&tmp, path).map_err(|e| Error::io(path, e)));
    if done.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    done
}

/// Writes a frame as one Parquet file, atomically.
pub fn write_frame(path: &Path, df: &mut DataFrame) -> Result<()> {
    write_through(&temporary_beside(path), path, |out| {
        ParquetWriter::new(out)
            .with_compression(parquet_compression(Compression::default()))
            .finish(df)?;
        Ok(())
    })
}

/// A writer that sums what passes through it: its length and CRC-32.
struct Summing<W: std::io::Write> {
    inner: W,
    hasher: crc32fast::Hasher,
    bytes: u64,
}

impl<W: std::io::Write> Summing<W> {
    fn new(inner: W) -> Self {
        Summing {
            inner,
            hasher: crc32fast::Hasher::new(),
            bytes: 0,
        }
    }
    /// Flushes; the length and CRC-32 of what was written.
    fn finish(mut self) -> std::io::Result<(u64, u32)> {
        self.inner.flush()?;
        Ok((self.bytes, self.hasher.finalize()))
    }
}

impl<W: std::io::Write> std::io::Write for Summing<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hasher.update(&buf[..n]);
        self.bytes += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Gives `tmp` the name `path` where no file has it (a hard link: of two writers of one part, one
/// links and the other finds it there). A part found there with the same bytes (a twin writer of the
/// same manifest) is kept; with other bytes, this writer fails. Where the file system has no hard
/// links, a rename.
fn link_into_place(tmp: &Path, path: &Path, entry: &check::Entry) -> Result<()> {
    match fs::hard_link(tmp, path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            let theirs = fs::read(path).map_err(|e| Error::io(path, e))?;
            if theirs.len() as u64 == entry.bytes && crc32fast::hash(&theirs) == entry.crc32 {
                return Ok(());
            }
            Err(Error::Data(format!(
                "{} was there already, with other bytes (another sweep writing this shard, or a \
                 part left from before); `rpod verify {}` judges what is there",
                path.display(),
                path.parent()
                    .and_then(Path::parent)
                    .unwrap_or(Path::new("."))
                    .display()
            )))
        }
        Err(_) => fs::rename(tmp, path).map_err(|e| Error::io(path, e)),
    }
}

/// Writes a file through `write`, buffered, to `tmp`, then renames it to `path`.
fn write_through(
    tmp: &Path,
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<fs::File>) -> Result<()>,
) -> Result<()> {
    let file = fs::File::create(tmp).map_err(|e| Error::io(tmp, e))?;
    let mut buffered = std::io::BufWriter::with_capacity(1 << 20, file);
    write(&mut buffered)?;
    std::io::Write::flush(&mut buffered).map_err(|e| Error::io(tmp, e))?;
    drop(buffered);
    fs::rename(tmp, path).map_err(|e| Error::io(path, e))
}

fn parquet_compression(compression: Compression) -> ParquetCompression {
    // zstd at level 1: as small as the default level 3 on these columns, and faster.
    let level = polars_parquet::write::ZstdLevel::try_new(1).expect("a valid zstd level");
    match compression {
        Compression::Snappy => ParquetCompression::Snappy,
        Compression::Zstd => ParquetCompression::Zstd(Some(level)),
        Compression::Lz4 => ParquetCompression::Lz4Raw,
        Compression::None => ParquetCompression::Uncompressed,
    }
}

/// The per-burn list columns (`record_burns`), after the others.
fn list_columns(records: &[RunRecord], groups: Groups) -> Result<Vec<Column>> {
    use schema::burn_lists as b;
    let mut out = vec![
        list_col(records, b::BURN_DV_MPS.name, |l| &l.dv_mps)?,
        list_col(records, b::NAV_ERROR_POSITION_M.name, |l| &l.nav_position_m)?,
        list_col(records, b::NAV_ERROR_VELOCITY_MPS.name, |l| {
            &l.nav_velocity_mps
        })?,
        list_col(records, b::BURN_EXECUTION_ERROR_MPS.name, |l| {
            &l.execution_error_mps
        })?,
    ];
    if groups.safety {
        let name = schema::safety_lists::ABORT_RANGE_MIN_BY_BURN_M.name;
        out.push(list_col(records, name, |l| &l.abort_range_min_m)?);
    }
    if groups.navigation {
        use schema::navigation_lists as n;
        out.push(list_col(records, n::NAV_SIGMA3_POSITION_M.name, |l| {
            &l.nav_sigma3_position_m
        })?);
        out.push(list_col(records, n::NAV_SIGMA3_VELOCITY_MPS.name, |l| {
            &l.nav_sigma3_velocity_mps
        })?);
    }
    Ok(out)
}

/// The `runs` columns, in order, for a batch of records.
pub fn runs_frame(records: &[RunRecord], groups: Groups) -> Result<DataFrame> {
    let mut cols: Vec<Column> = runs_columns(records, groups)
        .into_iter()
        .map(|(name, values)| match values {
            Values::U64(v) => Column::new(name.into(), v),
            Values::U32(v) => Column::new(name.into(), v),
            Values::F64(v) => Column::new(name.into(), v),
            Values::Text(v) => Column::new(name.into(), v),
            Values::Bool(v) => Column::new(name.into(), v),
        })
        .collect();
    if groups.lists {
        cols.extend(list_columns(records, groups)?);
    }
    Ok(DataFrame::new(records.len(), cols)?)
}

/// A list column of per-burn values (null for runs that ended before their flight).
fn list_col(records: &[RunRecord], name: &str, f: fn(&BurnLists) -> &Vec<f64>) -> Result<Column> {
    let lists: ListChunked = records
        .iter()
        .map(|r| {
            r.burn_lists
                .as_ref()
                .map(|l| Series::new(PlSmallStr::EMPTY, f(l).as_slice()))
        })
        .collect();
    let s = lists
        .into_series()
        .cast(&DataType::List(Box::new(DataType::Float64)))?;
    Ok(s.with_name(name.into()).into_column())
}
