//! The experiment manifest (TOML): its types, parsing with line numbers and validation
//! ([`parse`]), and the cells it defines ([`cells`]).
//!
//! Every scenario parameter takes one of three forms: a fixed value, a list (a grid axis; a scenario's
//! cells are the product of its axes), or a table drawn afresh for every run. Mistakes are refused
//! before anything runs, with the file, the line, the key and what is wrong.

mod cells;
mod checks;
mod design;
mod draws;
mod far;
mod param;
mod parse;
mod samples;

pub use cells::{RunLocation, ScenarioSpan, spec_values};
pub use design::{Design, Role, Source};
pub use param::{Kind, Names, Param, Section};

use crate::error::InputError;
use rpod_physics::Vec3;
use rpod_physics::maneuver::ManeuverKind;
use rpod_physics::models::{GuidanceModel, TruthModel};
use rpod_physics::nav::{FilterKind, SensorKind};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A named set of dispersions (`dispersion = "realistic"`, or `preset = "realistic"` in
/// `[scenario.dispersion]` beside keys that override it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// The errors of experiments/monte-carlo.toml: 10 m and 1 cm/s initial, Gates' 0.67 % and
    /// 1 mm/s in magnitude, 0.5° and 1 mm/s in pointing, 5 m and 5 mm/s navigation per burn.
    Realistic,
}

impl Preset {
    /// Every preset.
    pub const ALL: [Preset; 1] = [Preset::Realistic];

    /// Its name in a manifest.
    pub const fn name(self) -> &'static str {
        match self {
            Preset::Realistic => "realistic",
        }
    }

    /// The preset of a name.
    pub fn parse(name: &str) -> Option<Preset> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// Its values, in the manifest's units.
    pub const fn values(self) -> [(Param, f64); 8] {
        match self {
            Preset::Realistic => [
                (Param::InitialPositionM, 10.0),
                (Param::InitialVelocityMps, 0.01),
                (Param::BurnMagnitude, 0.0067),
                (Param::BurnMagnitudeFixedMps, 0.001),
                (Param::BurnPointingDeg, 0.5),
                (Param::BurnPointingFixedMps, 0.001),
                (Param::NavPositionM, 5.0),
                (Param::NavVelocityMps, 0.005),
            ],
        }
    }
}

/// A parameter's value, of the type its [`Kind`] says: the parser gives no other.
#[derive(Clone, Copy, PartialEq)]
pub enum Value {
    /// A real number.
    Real(f64),
    /// A whole number.
    Count(u64),
    /// A maneuver (`maneuver`).
    Maneuver(ManeuverKind),
    /// A guidance model (`guidance`).
    Guidance(GuidanceModel),
    /// A truth model (`truth`).
    Truth(TruthModel),
    /// A navigation filter (`filter`).
    Filter(FilterKind),
    /// A navigation sensor (`sensor`).
    Sensor(SensorKind),
    /// A vector [x, y, z].
    Vector(Vec3),
}

/// `fn name(&self) -> Option<T>` for each variant that holds a `T`.
macro_rules! accessors {
    ($($(#[$doc:meta])* $name:ident: $variant:ident($ty:ty),)*) => {
        $(
            $(#[$doc])*
            pub fn $name(&self) -> Option<$ty> {
                match self {
                    Value::$variant(x) => Some(*x),
                    _ => None,
                }
            }
        )*
    };
}

impl Value {
    /// The value as a real number (a whole number is one too).
    pub fn real(&self) -> Option<f64> {
        match self {
            Value::Real(x) => Some(*x),
            Value::Count(n) => Some(*n as f64),
            _ => None,
        }
    }
    accessors! {
        /// The value as a whole number.
        count: Count(u64),
        /// The value as a vector.
        vector: Vector(Vec3),
        /// The value as a maneuver.
        maneuver: Maneuver(ManeuverKind),
        /// The value as a guidance model.
        guidance: Guidance(GuidanceModel),
        /// The value as a truth model.
        truth: Truth(TruthModel),
        /// The value as a navigation filter.
        filter: Filter(FilterKind),
        /// The value as a navigation sensor.
        sensor: Sensor(SensorKind),
    }
    /// The manifest's name of a named value (a maneuver, a guidance or a truth model).
    pub fn name(&self) -> Option<&'static str> {
        match self {
            Value::Maneuver(m) => Some(m.name()),
            Value::Guidance(g) => Some(g.name()),
            Value::Truth(t) => Some(t.name()),
            Value::Filter(f) => Some(f.name()),
            Value::Sensor(s) => Some(s.name()),
            _ => None,
        }
    }
}

/// The manifest's canonical form, which [`Manifest::fingerprint`] hashes: a named value prints as
/// the text it was read from (`Text("cw")`), as it did before names were typed, so that a dataset's
/// fingerprint does not change with the engine's types.
impl std::fmt::Debug for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(x) => f.debug_tuple("Real").field(x).finish(),
            Value::Count(n) => f.debug_tuple("Count").field(n).finish(),
            Value::Vector(v) => f.debug_tuple("Vector").field(v).finish(),
            named => f
                .debug_tuple("Text")
                .field(&named.name().expect("a named value"))
                .finish(),
        }
    }
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Count(n) => write!(f, "{n}"),
            Value::Vector(v) => write!(f, "[{}, {}, {}]", v.x, v.y, v.z),
            named => f.write_str(named.name().expect("a named value")),
        }
    }
}

/// A value drawn afresh for every run. Real bounds hold one entry per component (3 for vectors).
#[derive(Clone, Debug, PartialEq)]
pub enum Draw {
    /// Normal, per component.
    Normal {
        /// Mean, per component.
        mean: Vec<f64>,
        /// Standard deviation, per component.
        std: Vec<f64>,
    },
    /// Uniform between the bounds, per component (whole numbers for counts).
    Uniform {
        /// Lower bound, per component.
        low: Vec<f64>,
        /// Upper bound, per component.
        high: Vec<f64>,
    },
    /// Log-uniform between positive bounds, per component.
    LogUniform {
        /// Lower bound, per component.
        low: Vec<f64>,
        /// Upper bound, per component.
        high: Vec<f64>,
    },
    /// One of the values, each equally likely.
    Choice(Vec<Value>),
}

impl std::fmt::Display for Draw {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = |x: &Vec<f64>| {
            if x.len() == 1 {
                format!("{}", x[0])
            } else {
                format!("{x:?}")
            }
        };
        match self {
            Draw::Normal { mean, std } => write!(f, "normal(mean {}, std {})", v(mean), v(std)),
            Draw::Uniform { low, high } => write!(f, "uniform({}, {})", v(low), v(high)),
            Draw::LogUniform { low, high } => write!(f, "loguniform({}, {})", v(low), v(high)),
            Draw::Choice(c) => {
                write!(f, "choice(")?;
                for (i, x) in c.iter().enumerate() {
                    write!(f, "{}{x}", if i > 0 { ", " } else { "" })?;
                }
                write!(f, ")")
            }
        }
    }
}

/// How a scenario sets a parameter.
#[derive(Clone, Debug, PartialEq)]
pub enum Spec {
    /// The same value in every cell.
    Fixed(Value),
    /// A grid axis: one cell a value.
    Grid(Vec<Value>),
    /// Drawn afresh for every run.
    Drawn(Draw),
}

/// `samples = { ci95_rel, batch, max }`: a cell runs `batch` samples at a time until, from its second
/// batch on, the Student-t 95 % half-width of its mean Δv over its `ok` runs is within `ci95_rel` of
/// that mean, or until it has `max` samples. `on = "p_abort_violation"` (or another zone's share)
/// stops on that share instead: on its Clopper–Pearson interval's half-width within `ci95_rel` of
/// it, or, with `below = x`, once the interval lies wholly below x (signed off) or above it.
#[derive(Clone, Copy, PartialEq)]
pub struct Stopping {
    /// What the rule watches.
    pub on: StopOn,
    /// The half-width asked for, as a fraction of the estimate (`NaN` with `below`).
    pub ci95_rel: f64,
    /// With a share: the threshold the interval is to be decided against.
    pub below: Option<f64>,
    /// Samples a batch (one part file each).
    pub batch: u64,
    /// Samples a cell at most.
    pub max: u64,
}

/// What a stopping rule watches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopOn {
    /// The mean Δv.
    MeanDv,
    /// The share of runs that broke a zone.
    Share(Zone),
}

/// A zone a run may break, as its violation column names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Zone {
    /// The keep-out sphere (`keep_out_violation`).
    KeepOut,
    /// The keep-out ellipsoid.
    Ellipsoid,
    /// The approach corridor.
    Corridor,
    /// The speed limit.
    Speed,
    /// Any zone, in an abort drift.
    Abort,
}

impl Zone {
    /// Every zone.
    pub const ALL: [Zone; 5] = [
        Zone::KeepOut,
        Zone::Ellipsoid,
        Zone::Corridor,
        Zone::Speed,
        Zone::Abort,
    ];

    /// The summary's name of its share (`on = ...`).
    pub fn share_name(self) -> &'static str {
        match self {
            Zone::KeepOut => "p_keep_out_violation",
            Zone::Ellipsoid => "p_ellipsoid_violation",
            Zone::Corridor => "p_corridor_violation",
            Zone::Speed => "p_speed_violation",
            Zone::Abort => "p_abort_violation",
        }
    }

    /// The runs' column of its violation.
    pub fn column_name(self) -> &'static str {
        &self.share_name()[2..]
    }

    /// The parameter a scenario must set for runs to have the zone.
    pub fn needs(self) -> Param {
        match self {
            Zone::KeepOut => Param::KeepOutM,
            Zone::Ellipsoid => Param::KeepOutEllipsoidM,
            Zone::Corridor => Param::CorridorRangeM,
            Zone::Speed => Param::SpeedLimitMps,
            Zone::Abort => Param::AbortRevs,
        }
    }
}

/// The rule on the mean Δv prints as it always did (a dataset's fingerprint hashes it).
impl std::fmt::Debug for Stopping {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("Stopping");
        if self.on != StopOn::MeanDv {
            d.field("on", &self.on);
        }
        if let Some(x) = self.below {
            d.field("below", &x);
        } else {
            d.field("ci95_rel", &self.ci95_rel);
        }
        d.field("batch", &self.batch)
            .field("max", &self.max)
            .finish()
    }
}

impl Stopping {
    /// The rule on the mean Δv: batches of `batch` until its 95 % half-width is within `ci95_rel`
    /// of it, or `max` runs.
    pub fn on_mean(ci95_rel: f64, batch: u64, max: u64) -> Self {
        Stopping {
            on: StopOn::MeanDv,
            ci95_rel,
            below: None,
            batch,
            max,
        }
    }

    /// Batches a cell has at most.
    pub fn max_batches(&self) -> u64 {
        self.max.div_ceil(self.batch)
    }

    /// The rule in words, for `rpod check`.
    pub fn describe(&self) -> String {
        let until = match (self.on, self.below) {
            (StopOn::MeanDv, _) => format!(
                "the mean Δv's 95 % interval is within {} % of it",
                self.ci95_rel * 100.0
            ),
            (StopOn::Share(z), Some(x)) => format!(
                "{}'s Clopper–Pearson 95 % interval lies below {x} (signed off) or above it",
                z.share_name()
            ),
            (StopOn::Share(z), None) => format!(
                "{}'s Clopper–Pearson 95 % interval is within {} % of it",
                z.share_name(),
                self.ci95_rel * 100.0
            ),
        };
        format!(
            "batches of {} until {until} (tested from the second batch on) or {} runs",
            self.batch, self.max
        )
    }
}

/// The instant of a flight's t = 0 (`epoch`), for the Sun and the Moon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Epoch {
    /// As the manifest gives it (UTC).
    pub text: &'static str,
    /// TT seconds past J2000 (2000-01-01 12:00:00 TT).
    pub tt_s: f64,
}

impl Epoch {
    /// The epoch a scenario of the far world flies at where it gives none: the March equinox of 2026.
    pub const DEFAULT_TEXT: &'static str = "2026-03-20T12:00:00";

    /// The epoch of ISO 8601 text `s` (UTC unless it says otherwise), or why it is none.
    pub fn parse(s: &str) -> Result<Epoch, String> {
        let e = hifitime::Epoch::from_gregorian_str(s.trim()).map_err(|e| {
            format!(
                "not a date and time (expected ISO 8601 UTC, e.g. {:?}): {e}",
                Self::DEFAULT_TEXT
            )
        })?;
        // One leaked copy per distinct text a process reads, so that a run's values stay `Copy`.
        static TEXTS: std::sync::Mutex<Vec<&'static str>> = std::sync::Mutex::new(Vec::new());
        let mut texts = TEXTS.lock().unwrap_or_else(|e| e.into_inner());
        let text = match texts.iter().find(|t| **t == s) {
            Some(t) => *t,
            None => {
                let t: &'static str = Box::leak(s.to_string().into_boxed_str());
                texts.push(t);
                t
            }
        };
        Ok(Epoch {
            text,
            tt_s: e.to_tt_since_j2k().to_seconds(),
        })
    }
}

/// One `[[scenario]]`: its parameters and its cells' layout.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// The scenario's position in the manifest.
    pub index: usize,
    /// Runs a cell: with a stopping rule, the most it may have (the run numbers it reserves).
    pub samples: u64,
    /// The stopping rule, where `samples` is one.
    pub stopping: Option<Stopping>,
    /// The error budget's design (`sensitivity = true`), where the scenario draws anything; then
    /// `samples` is N (k + 2).
    pub design: Option<Design>,
    /// Whether it has a `[scenario.safety]` table: its flights are watched between burns.
    pub safety: bool,
    /// Whether it has a `[scenario.navigation]` table: its chasers navigate by a filter.
    pub navigation: bool,
    /// Its flights' t = 0, where it sets one or flies the far world's terms.
    pub epoch: Option<Epoch>,
    /// The JPL ephemeris file its Sun and Moon come from (the analytic series where `None`).
    pub ephemeris: Option<&'static crate::ephemeris::SpkFile>,
    /// Indexed by [`Param::index`]; `None` where the parameter does not apply to any of its maneuvers.
    pub specs: Vec<Option<Spec>>,
    /// The line of the scenario's header, for messages.
    pub line: usize,
    /// For each grid axis, how many cells one step along it spans (the last axis varies fastest).
    pub strides: Vec<u64>,
}

/// A validated experiment.
#[derive(Clone, Debug, PartialEq)]
pub struct Manifest {
    /// The file it was read from, for messages.
    pub path: PathBuf,
    /// The dataset's name.
    pub name: String,
    /// What the experiment is for, in words.
    pub description: Option<String>,
    /// The master seed.
    pub seed: u64,
    /// The default runs a cell (with a stopping rule, its `max`).
    pub samples: u64,
    /// The default stopping rule.
    pub stopping: Option<Stopping>,
    /// Whether the cells run the error budget's Saltelli design (`sensitivity`).
    pub sensitivity: bool,
    /// Write every burn's draws (navigation and execution errors) and Δv as list columns.
    pub record_burns: bool,
    /// The part files' compression.
    pub compression: Compression,
    /// The scenarios, in order.
    pub scenarios: Vec<Scenario>,
    /// The manifest's own text, without any `[engine]` table a dataset copy carries.
    pub text: String,
    /// The folder its relative paths (an `ephemeris`) name files in: its own, or for a dataset's
    /// copy the folder of the manifest that was run (absolute).
    pub base_dir: PathBuf,
}

/// How the part files are compressed (`compression`). Snappy by default: on these columns zstd
/// level 1 is 8 % smaller and costs a sweep about 4 % of its speed on one core.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[allow(missing_docs)] // each variant is the codec `name()` gives
pub enum Compression {
    #[default]
    Snappy,
    Zstd,
    Lz4,
    None,
}

impl Compression {
    /// Every codec, in the order messages list them.
    pub const ALL: [Compression; 4] = [
        Compression::Snappy,
        Compression::Zstd,
        Compression::Lz4,
        Compression::None,
    ];
    /// The manifest's name of the codec.
    pub fn name(self) -> &'static str {
        match self {
            Compression::Snappy => "snappy",
            Compression::Zstd => "zstd",
            Compression::Lz4 => "lz4",
            Compression::None => "none",
        }
    }
}

/// A parameter's value in a cell: known for the whole cell, or drawn per run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CellValue<'a> {
    /// The same for every run of the cell.
    Known(&'a Value),
    /// Drawn afresh for every run.
    Drawn(&'a Draw),
}

/// The marker that starts the engine's own section in a dataset's copy of a manifest.
pub const ENGINE_MARKER: &str =
    "# --- added by rpod when the run started; not part of the experiment ---";

impl Manifest {
    /// Reads and validates a manifest file.
    pub fn load(path: &Path) -> Result<Manifest, InputError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| InputError::new(format!("cannot read the manifest: {e}")).in_file(path))?;
        Manifest::parse(path, &text)
    }

    /// Validates manifest `text`; `path` names it in messages.
    pub fn parse(path: &Path, text: &str) -> Result<Manifest, InputError> {
        let m = parse::manifest(path, text)?;
        m.cells_checked()?;
        Ok(m)
    }

    /// A canonical description of everything that decides the dataset: equal for equal experiments.
    pub fn canonical(&self) -> String {
        let mut s = format!("name={}\nseed={}\n", self.name, self.seed);
        if self.record_burns {
            s.push_str("record_burns=true\n");
        }
        if self.compression != Compression::default() {
            let _ = writeln!(s, "compression={}", self.compression.name());
        }
        for sc in &self.scenarios {
            let _ = write!(s, "scenario {} samples={}", sc.index, sc.samples);
            if let Some(st) = &sc.stopping {
                let _ = write!(s, " stopping={st:?}");
            }
            if sc.navigation {
                s.push_str(" navigation");
            }
            if sc.safety {
                s.push_str(" safety");
            }
            if let Some(e) = &sc.epoch {
                let _ = write!(s, " epoch={} ({} TT s)", e.text, e.tt_s);
            }
            if let Some(f) = sc.ephemeris {
                let _ = write!(s, " ephemeris={}", f.path);
            }
            s.push('\n');
            for p in Param::ALL {
                if let Some(spec) = &sc.specs[p.index()] {
                    let _ = writeln!(s, "  {}={spec:?}", p.name());
                }
            }
        }
        s
    }

    /// A 64-bit FNV-1a hash of [`Manifest::canonical`], in hex.
    pub fn fingerprint(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in self.canonical().bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}
