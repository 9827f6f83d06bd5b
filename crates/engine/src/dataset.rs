//! The dataset folder: `manifest.toml` (the manifest as run, with the engine's notes), `runs/part-*.parquet`
//! (one file per chunk of runs, written whole and renamed into place, so a part on disk is always
//! complete), `summary.parquet`, `trends.parquet`, and `COMPLETE` once every part is there.
//!
//! Runs are cut into chunks of [`CHUNK_RUNS`] consecutive global indices. A chunk's file depends only
//! on the manifest, so whole runs, shards and resumed runs write the same bytes.

use crate::error::{Error, InputError, Result};
use crate::manifest::{Compression, ENGINE_MARKER, Manifest};
use crate::record::{BurnLists, RunRecord, RunSpec};
use polars::prelude::*;
use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

mod layout;
mod part;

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
            let name = e.file_name();
            let name = name.to_string_lossy();
            if let Some(num) = name
                .strip_prefix("part-")
                .and_then(|s| s.strip_suffix(".parquet"))
            {
                if let Ok(c) = num.parse() {
                    set.insert(c);
                }
            }
        }
        Ok(set)
    }

    /// Removes the leftovers of parts that were being written when a run was killed; only those of
    /// the chunks `owned` says are ours, so that shards running beside us keep theirs.
    pub fn remove_stale_temporaries(&self, owned: impl Fn(u64) -> bool) -> Result<()> {
        let dir = self.runs_dir();
        if let Ok(entries) = fs::read_dir(&dir) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().to_string();
                let chunk = name
                    .strip_prefix(".tmp-")
                    .and_then(|r| r.split('-').next())
                    .and_then(|c| c.parse().ok());
                if chunk.is_some_and(&owned) {
                    fs::remove_file(e.path()).map_err(|err| Error::io(&e.path(), err))?;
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

    /// Writes the manifest as run, with the engine's notes, atomically.
    pub fn write_manifest(&self, m: &Manifest) -> Result<()> {
        let notes = EngineNotes {
            version: crate::VERSION.to_string(),
            fingerprint: m.fingerprint(),
            runs: m.run_count(),
            cells: m.cell_count(),
            chunk_runs: CHUNK_RUNS,
        };
        let text = format!(
            "{}\n{ENGINE_MARKER}\n[engine]\nversion = \"{}\"\nfingerprint = \"{}\"\nruns = {}\ncells = {}\nchunk_runs = {}\n",
            m.text.trim_end(),
            notes.version,
            notes.fingerprint,
            notes.runs,
            notes.cells,
            notes.chunk_runs
        );
        write_atomic(&self.manifest_path(), text.as_bytes())
    }

    /// Writes one chunk's rows as a part file: to a temporary name, then renamed into place. The
    /// temporary name carries the chunk, so a resume can tell its own leftovers from a sibling shard's.
    /// `lists`: the manifest records every burn (`record_burns`), and the part has the list columns.
    pub fn write_part(
        &self,
        chunk: u64,
        records: &[RunRecord],
        lists: bool,
        compression: Compression,
    ) -> Result<()> {
        let tmp = self
            .runs_dir()
            .join(format!(".tmp-{chunk:06}-{}", std::process::id()));
        write_through(&tmp, &self.part_path(chunk), |out| {
            part::write(out, records, lists, parquet_compression(compression).into())
        })
    }

    /// All runs present, as a lazy frame (ordered by run).
    pub fn scan_runs(&self) -> Result<LazyFrame> {
        let chunks = self.present_chunks()?;
        if chunks.is_empty() {
            return Err(InputError::new(format!(
                "{} holds no runs (no runs/part-*.parquet)",
                self.root.display()
            ))
            .into());
        }
        let frames = chunks
            .iter()
            .map(|c| {
                let p = self.part_path(*c);
                LazyFrame::scan_parquet(PlRefPath::try_from_path(&p)?, ScanArgsParquet::default())
            })
            .collect::<PolarsResult<Vec<_>>>()?;
        Ok(concat(frames, UnionArgs::default())?)
    }

    /// The `ok` runs' `dv_total_mps` of part `chunk`, in run order.
    pub fn read_ok_dv(&self, chunk: u64) -> Result<Vec<f64>> {
        let p = self.part_path(chunk);
        let file = fs::File::open(&p).map_err(|e| Error::io(&p, e))?;
        // Read eagerly: a lazy scan's planning costs more than a small part's two columns.
        let df = ParquetReader::new(file)
            .with_columns(Some(vec!["status".into(), "dv_total_mps".into()]))
            .finish()?;
        let ok = crate::record::Status::Ok.as_str();
        let status = df.column("status")?.str()?;
        let dv = df.column("dv_total_mps")?.f64()?;
        Ok(status
            .iter()
            .zip(dv.iter())
            .filter(|(s, _)| *s == Some(ok))
            .map(|(_, x)| x.unwrap_or(f64::NAN))
            .collect())
    }

    /// The value of float column `column` in run `run`'s row, where the run is present.
    pub fn run_value(&self, run: u64, column: &str) -> Result<Option<f64>> {
        let row = self
            .scan_runs()?
            .filter(col("run").eq(lit(run)))
            .select([col(column)])
            .collect()?;
        Ok(row.column(column).ok().and_then(|c| c.f64().ok()?.get(0)))
    }

    /// Every run, read whole (for tests and small datasets; queries should scan).
    pub fn read_runs(&self) -> Result<DataFrame> {
        Ok(self.scan_runs()?.collect()?)
    }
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

/// A temporary name beside `path`, for writing it whole and renaming it into place.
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
    dir.join(format!(".tmp-{name}-{}-{k}", std::process::id()))
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temporary_beside(path);
    fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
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

/// One column of `runs` as gathered from a batch of records, before it is a polars or Arrow column.
pub enum Values<'a> {
    /// A u64 column.
    U64(Vec<u64>),
    /// A u32 column with nulls.
    U32(Vec<Option<u32>>),
    /// An f64 column with nulls.
    F64(Vec<Option<f64>>),
    /// A text column with nulls.
    Text(Vec<Option<&'a str>>),
}

/// How one column of `runs` is read off a record.
#[derive(Clone, Copy)]
enum Getter {
    U64(fn(&RunRecord) -> u64),
    U32(fn(&RunRecord) -> Option<u32>),
    F64(fn(&RunRecord) -> Option<f64>),
    Text(for<'r> fn(&'r RunRecord) -> Option<&'r str>),
}

fn spec(r: &RunRecord) -> Option<&RunSpec> {
    r.spec.as_ref()
}
fn orbit(r: &RunRecord) -> Option<crate::record::TargetOrbit> {
    spec(r).map(|s| s.orbit)
}
fn start(r: &RunRecord) -> Option<rpod_physics::Vec3> {
    spec(r).and_then(|s| s.shape.start_km())
}
fn goal(r: &RunRecord) -> Option<rpod_physics::Vec3> {
    spec(r).and_then(|s| s.shape.goal_km())
}
fn sigmas(r: &RunRecord) -> Option<rpod_physics::maneuver::Sigmas> {
    spec(r).map(|s| s.sigmas)
}
/// The drawn initial error, km and km/s (its columns are in m and m/s).
fn error(r: &RunRecord) -> Option<rpod_physics::HillState> {
    r.initial_error
}

/// The `runs` columns without the per-burn lists, in order.
const RUN_COLUMNS: [(&str, Getter); 53] = {
    use Getter::*;
    [
        ("run", U64(|r| r.ids.run)),
        ("cell", U32(|r| Some(r.ids.cell))),
        ("scenario", U32(|r| Some(r.ids.scenario))),
        ("sample", U64(|r| r.ids.sample)),
        ("seed", U64(|r| r.seed)),
        ("maneuver", Text(|r| spec(r).map(|s| s.maneuver.name()))),
        ("guidance", Text(|r| spec(r).map(|s| s.guidance.name()))),
        ("truth", Text(|r| spec(r).map(|s| s.truth.name()))),
        ("altitude_km", F64(|r| orbit(r).map(|o| o.altitude_km))),
        ("eccentricity", F64(|r| orbit(r).map(|o| o.eccentricity))),
        (
            "inclination_deg",
            F64(|r| orbit(r).map(|o| o.inclination_deg)),
        ),
        ("raan_deg", F64(|r| orbit(r).map(|o| o.raan_deg))),
        (
            "arg_periapsis_deg",
            F64(|r| orbit(r).map(|o| o.arg_periapsis_deg)),
        ),
        (
            "arg_latitude_deg",
            F64(|r| orbit(r).map(|o| o.arg_latitude_deg)),
        ),
        (
            "ballistic_chaser_m2_kg",
            F64(|r| spec(r).map(|s| s.ballistic_chaser_m2_kg)),
        ),
        (
            "ballistic_target_m2_kg",
            F64(|r| spec(r).map(|s| s.ballistic_target_m2_kg)),
        ),
        ("size_km", F64(|r| spec(r).and_then(|s| s.shape.size_km()))),
        (
            "revolutions",
            U32(|r| spec(r).and_then(|s| s.shape.revolutions())),
        ),
        ("start_x_km", F64(|r| start(r).map(|v| v.x))),
        ("start_y_km", F64(|r| start(r).map(|v| v.y))),
        ("start_z_km", F64(|r| start(r).map(|v| v.z))),
        ("goal_x_km", F64(|r| goal(r).map(|v| v.x))),
        ("goal_y_km", F64(|r| goal(r).map(|v| v.y))),
        ("goal_z_km", F64(|r| goal(r).map(|v| v.z))),
        ("span_s", F64(|r| spec(r).and_then(|s| s.shape.span_s()))),
        ("impulses", U32(|r| spec(r).map(|s| s.impulses))),
        (
            "initial_position_m",
            F64(|r| sigmas(r).map(|s| s.initial_position_m)),
        ),
        (
            "initial_velocity_mps",
            F64(|r| sigmas(r).map(|s| s.initial_velocity_mps)),
        ),
        (
            "burn_magnitude",
            F64(|r| sigmas(r).map(|s| s.burn_magnitude)),
        ),
        (
            "burn_magnitude_fixed_mps",
            F64(|r| sigmas(r).map(|s| s.burn_magnitude_fixed_mps)),
        ),
        (
            "burn_pointing_deg",
            F64(|r| sigmas(r).map(|s| s.burn_pointing_deg)),
        ),
        (
            "burn_pointing_fixed_mps",
            F64(|r| sigmas(r).map(|s| s.burn_pointing_fixed_mps)),
        ),
        (
            "nav_position_m",
            F64(|r| sigmas(r).map(|s| s.nav_position_m)),
        ),
        (
            "nav_velocity_mps",
            F64(|r| sigmas(r).map(|s| s.nav_velocity_mps)),
        ),
        (
            "initial_error_x_m",
            F64(|r| error(r).map(|e| e.rho_km.x * 1e3)),
        ),
        (
            "initial_error_y_m",
            F64(|r| error(r).map(|e| e.rho_km.y * 1e3)),
        ),
        (
            "initial_error_z_m",
            F64(|r| error(r).map(|e| e.rho_km.z * 1e3)),
        ),
        (
            "initial_error_vx_mps",
            F64(|r| error(r).map(|e| e.rhodot_kmps.x * 1e3)),
        ),
        (
            "initial_error_vy_mps",
            F64(|r| error(r).map(|e| e.rhodot_kmps.y * 1e3)),
        ),
        (
            "initial_error_vz_mps",
            F64(|r| error(r).map(|e| e.rhodot_kmps.z * 1e3)),
        ),
        ("burns", U32(|r| r.burns)),
        ("dv_total_mps", F64(|r| r.dv_total_mps)),
        ("dv_max_mps", F64(|r| r.dv_max_mps)),
        ("dv_ideal_mps", F64(|r| r.dv_ideal_mps)),
        ("dv_mismatch_mps", F64(|r| r.dv_mismatch_mps())),
        ("miss_m", F64(|r| r.miss_m)),
        ("burn_error_mps", F64(|r| r.burn_error_mps)),
        ("nav_error_position_rms_m", F64(|r| r.nav_position_rms_m)),
        (
            "nav_error_velocity_rms_mps",
            F64(|r| r.nav_velocity_rms_mps),
        ),
        ("status", Text(|r| Some(r.status.as_str()))),
        ("status_detail", Text(|r| r.status_detail.as_deref())),
        ("sobol_sample", U32(|r| r.design.map(|d| d.0 as u32))),
        ("sobol_matrix", Text(|r| r.design.map(|d| d.1.name()))),
    ]
};

/// Records gathered at a time: a block stays in the core's cache while every column reads it (a
/// part's records are a few MB; read column by column whole, they came from memory 44 times).
const GATHER_BLOCK: usize = 256;

/// The `runs` columns without the per-burn lists, in order, for a batch of records.
pub fn runs_columns(records: &[RunRecord]) -> Vec<(&'static str, Values<'_>)> {
    let n = records.len();
    let mut columns: Vec<(&'static str, Values<'_>)> = RUN_COLUMNS
        .iter()
        .map(|(name, get)| {
            let values = match get {
                Getter::U64(_) => Values::U64(Vec::with_capacity(n)),
                Getter::U32(_) => Values::U32(Vec::with_capacity(n)),
                Getter::F64(_) => Values::F64(Vec::with_capacity(n)),
                Getter::Text(_) => Values::Text(Vec::with_capacity(n)),
            };
            (*name, values)
        })
        .collect();
    // Column by column with the column's index a constant, so that its getter is inlined (through
    // the table's function pointer, a call a value).
    macro_rules! each_column {
        ($block:ident: $($i:literal)*) => { $( gather::<$i>($block, &mut columns[$i].1); )* };
    }
    for block in records.chunks(GATHER_BLOCK) {
        each_column!(block: 0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28
            29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52);
    }
    columns
}

/// Column `I`'s values of `block`, appended.
#[inline(always)]
fn gather<'a, const I: usize>(block: &'a [RunRecord], values: &mut Values<'a>) {
    match (values, RUN_COLUMNS[I].1) {
        (Values::U64(v), Getter::U64(g)) => v.extend(block.iter().map(g)),
        (Values::U32(v), Getter::U32(g)) => v.extend(block.iter().map(g)),
        (Values::F64(v), Getter::F64(g)) => v.extend(block.iter().map(g)),
        (Values::Text(v), Getter::Text(g)) => v.extend(block.iter().map(g)),
        _ => unreachable!("a column's values are of its getter's type"),
    }
}

/// The per-burn list columns (`record_burns`), after the others.
fn list_columns(records: &[RunRecord]) -> Result<Vec<Column>> {
    Ok(vec![
        list_col(records, "burn_dv_mps", |l| &l.dv_mps)?,
        list_col(records, "nav_error_position_m", |l| &l.nav_position_m)?,
        list_col(records, "nav_error_velocity_mps", |l| &l.nav_velocity_mps)?,
        list_col(records, "burn_execution_error_mps", |l| {
            &l.execution_error_mps
        })?,
    ])
}

/// The `runs` columns, in order, for a batch of records.
pub fn runs_frame(records: &[RunRecord], lists: bool) -> Result<DataFrame> {
    let mut cols: Vec<Column> = runs_columns(records)
        .into_iter()
        .map(|(name, values)| match values {
            Values::U64(v) => Column::new(name.into(), v),
            Values::U32(v) => Column::new(name.into(), v),
            Values::F64(v) => Column::new(name.into(), v),
            Values::Text(v) => Column::new(name.into(), v),
        })
        .collect();
    if lists {
        cols.extend(list_columns(records)?);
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
