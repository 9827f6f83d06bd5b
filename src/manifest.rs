//! The experiment manifest (TOML): parsing with line numbers, validation, and the cells it defines.
//!
//! Every scenario parameter takes one of three forms: a fixed value, a list (a grid axis; a scenario's
//! cells are the product of its axes), or a table drawn afresh for every run. Mistakes are refused
//! before anything runs, with the file, the line, the key and what is wrong.

use crate::error::InputError;
use crate::maneuver::ManeuverKind;
use crate::physics::Vec3;
use std::fmt::Write as _;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// The parameters a scenario can set, in the canonical order of grid axes (last varies fastest).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Param {
    Maneuver,
    Guidance,
    Truth,
    AltitudeKm,
    SizeKm,
    Revolutions,
    StartKm,
    GoalKm,
    SpanS,
    Impulses,
    InitialPositionM,
    InitialVelocityMps,
    BurnMagnitude,
    BurnMagnitudeFixedMps,
    BurnPointingDeg,
    BurnPointingFixedMps,
    NavPositionM,
    NavVelocityMps,
}

/// What values a parameter takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    Text(&'static [&'static str]),
    /// A whole number at least this large.
    Count(u64),
    /// A real number; `strict` means > 0, else >= 0.
    Real {
        strict: bool,
    },
    /// A real number of any sign.
    AnyReal,
    Vector,
}

pub const MANEUVERS: &[&str] = &["nmc", "forced-circle", "intercept-cw", "intercept-line"];
pub const GUIDANCES: &[&str] = &["cw"];
pub const TRUTHS: &[&str] = &["two-body", "cw"];

impl Param {
    pub const COUNT: usize = 18;
    pub const ALL: [Param; Param::COUNT] = [
        Param::Maneuver,
        Param::Guidance,
        Param::Truth,
        Param::AltitudeKm,
        Param::SizeKm,
        Param::Revolutions,
        Param::StartKm,
        Param::GoalKm,
        Param::SpanS,
        Param::Impulses,
        Param::InitialPositionM,
        Param::InitialVelocityMps,
        Param::BurnMagnitude,
        Param::BurnMagnitudeFixedMps,
        Param::BurnPointingDeg,
        Param::BurnPointingFixedMps,
        Param::NavPositionM,
        Param::NavVelocityMps,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Param::Maneuver => "maneuver",
            Param::Guidance => "guidance",
            Param::Truth => "truth",
            Param::AltitudeKm => "altitude_km",
            Param::SizeKm => "size_km",
            Param::Revolutions => "revolutions",
            Param::StartKm => "start_km",
            Param::GoalKm => "goal_km",
            Param::SpanS => "span_s",
            Param::Impulses => "impulses",
            Param::InitialPositionM => "initial_position_m",
            Param::InitialVelocityMps => "initial_velocity_mps",
            Param::BurnMagnitude => "burn_magnitude",
            Param::BurnMagnitudeFixedMps => "burn_magnitude_fixed_mps",
            Param::BurnPointingDeg => "burn_pointing_deg",
            Param::BurnPointingFixedMps => "burn_pointing_fixed_mps",
            Param::NavPositionM => "nav_position_m",
            Param::NavVelocityMps => "nav_velocity_mps",
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }

    pub fn kind(self) -> Kind {
        match self {
            Param::Maneuver => Kind::Text(MANEUVERS),
            Param::Guidance => Kind::Text(GUIDANCES),
            Param::Truth => Kind::Text(TRUTHS),
            Param::AltitudeKm | Param::SizeKm | Param::SpanS => Kind::Real { strict: true },
            Param::Revolutions => Kind::Count(1),
            Param::Impulses => Kind::Count(1),
            Param::StartKm | Param::GoalKm => Kind::Vector,
            _ => Kind::Real { strict: false },
        }
    }

    pub fn is_dispersion(self) -> bool {
        self >= Param::InitialPositionM
    }

    /// Whether the parameter means something for a maneuver.
    pub fn applies_to(self, m: ManeuverKind) -> bool {
        match self {
            Param::SizeKm | Param::Revolutions => m.is_circumnavigation(),
            Param::StartKm | Param::GoalKm | Param::SpanS => !m.is_circumnavigation(),
            _ => true,
        }
    }

    /// The dispersion parameters, in order.
    pub fn dispersions() -> impl Iterator<Item = Param> {
        Param::ALL.into_iter().filter(|p| p.is_dispersion())
    }

    pub fn from_name(s: &str, dispersion: bool) -> Option<Param> {
        Param::ALL
            .into_iter()
            .find(|p| p.name() == s && p.is_dispersion() == dispersion)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Count(u64),
    Text(String),
    Vector(Vec3),
}

impl Value {
    pub fn as_real(&self) -> f64 {
        match self {
            Value::Real(x) => *x,
            Value::Count(n) => *n as f64,
            _ => f64::NAN,
        }
    }
    pub fn as_count(&self) -> u64 {
        match self {
            Value::Count(n) => *n,
            _ => 0,
        }
    }
    pub fn as_text(&self) -> &str {
        match self {
            Value::Text(s) => s,
            _ => "",
        }
    }
    pub fn as_vector(&self) -> Vec3 {
        match self {
            Value::Vector(v) => *v,
            _ => Vec3::new(f64::NAN, f64::NAN, f64::NAN),
        }
    }
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Count(n) => write!(f, "{n}"),
            Value::Text(s) => write!(f, "{s}"),
            Value::Vector(v) => write!(f, "[{}, {}, {}]", v.x, v.y, v.z),
        }
    }
}

/// A value drawn afresh for every run. Real bounds hold one entry per component (3 for vectors).
#[derive(Clone, Debug, PartialEq)]
pub enum Draw {
    Normal { mean: Vec<f64>, std: Vec<f64> },
    Uniform { low: Vec<f64>, high: Vec<f64> },
    LogUniform { low: Vec<f64>, high: Vec<f64> },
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

#[derive(Clone, Debug, PartialEq)]
pub enum Spec {
    Fixed(Value),
    Grid(Vec<Value>),
    Drawn(Draw),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    pub index: usize,
    pub samples: u64,
    /// Indexed by [`Param::index`]; `None` where the parameter does not apply to any of its maneuvers.
    pub specs: Vec<Option<Spec>>,
    /// The line of the scenario's header, for messages.
    pub line: usize,
    /// For each grid axis, how many cells one step along it spans (the last axis varies fastest).
    pub strides: Vec<u64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Manifest {
    pub path: PathBuf,
    pub name: String,
    pub description: Option<String>,
    pub seed: u64,
    pub samples: u64,
    /// Write every burn's draws (navigation and execution errors) and Δv as list columns.
    pub record_burns: bool,
    /// The part files' compression.
    pub compression: Compression,
    pub scenarios: Vec<Scenario>,
    /// The manifest's own text, without any `[engine]` table a dataset copy carries.
    pub text: String,
}

/// How the part files are compressed (`compression`). Snappy by default: on these columns zstd
/// level 1 is 8 % smaller and costs a sweep about 4 % of its speed on one core.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Compression {
    #[default]
    Snappy,
    Zstd,
    Lz4,
    None,
}

impl Compression {
    pub const ALL: [Compression; 4] = [
        Compression::Snappy,
        Compression::Zstd,
        Compression::Lz4,
        Compression::None,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Compression::Snappy => "snappy",
            Compression::Zstd => "zstd",
            Compression::Lz4 => "lz4",
            Compression::None => "none",
        }
    }
}

/// Where a scenario's cells and runs sit among the manifest's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScenarioSpan {
    pub first_cell: u64,
    pub cells: u64,
    pub first_run: u64,
    pub samples: u64,
}

/// A parameter's value in a cell: known for the whole cell, or drawn per run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CellValue<'a> {
    Known(&'a Value),
    Drawn(&'a Draw),
}

/// The marker that starts the engine's own section in a dataset's copy of a manifest.
pub const ENGINE_MARKER: &str =
    "# --- added by rpod when the run started; not part of the experiment ---";

struct Ctx<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn line_of(&self, span: &Range<usize>) -> usize {
        self.text[..span.start.min(self.text.len())]
            .matches('\n')
            .count()
            + 1
    }
    fn err(&self, span: &Range<usize>, key: &str, msg: impl Into<String>) -> InputError {
        InputError::new(msg)
            .in_file(self.path)
            .at_line(Some(self.line_of(span)))
            .for_key(key)
    }
}

fn type_name(v: &DeValue) -> &'static str {
    match v {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a float",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a date",
        DeValue::Array(_) => "a list",
        DeValue::Table(_) => "a table",
    }
}

fn int_of(v: &DeValue) -> Option<i64> {
    match v {
        DeValue::Integer(i) => i64::from_str_radix(&i.as_str().replace('_', ""), i.radix()).ok(),
        _ => None,
    }
}

fn num_of(v: &DeValue) -> Option<f64> {
    match v {
        DeValue::Integer(_) => int_of(v).map(|i| i as f64),
        DeValue::Float(f) => f.as_str().replace('_', "").parse().ok(),
        _ => None,
    }
}

impl Manifest {
    /// Reads and validates a manifest file.
    pub fn load(path: &Path) -> Result<Manifest, InputError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| InputError::new(format!("cannot read the manifest: {e}")).in_file(path))?;
        Manifest::parse(path, &text)
    }

    /// Validates manifest `text`; `path` names it in messages.
    pub fn parse(path: &Path, text: &str) -> Result<Manifest, InputError> {
        let own = match text.find(ENGINE_MARKER) {
            Some(i) => text[..i].trim_end().to_string() + "\n",
            None => text.to_string(),
        };
        let ctx = Ctx { path, text };
        let doc = DeTable::parse(text).map_err(|e| {
            let line = e.span().map(|s| ctx.line_of(&s));
            let msg = e.message().trim().to_string();
            InputError::new(format!("TOML syntax error: {msg}"))
                .in_file(path)
                .at_line(line)
        })?;
        let mut name = None;
        let mut description = None;
        let mut seed = None;
        let mut samples = 1u64;
        let mut record_burns = false;
        let mut compression = Compression::default();
        let mut raw_scenarios = None;
        for (k, v) in doc.get_ref().iter() {
            let key = k.get_ref().as_ref();
            let span = k.span();
            match key {
                "name" => {
                    let s = v.get_ref().as_str().ok_or_else(|| {
                        ctx.err(
                            &span,
                            key,
                            format!("must be a string, not {}", type_name(v.get_ref())),
                        )
                    })?;
                    if s.is_empty()
                        || !s
                            .chars()
                            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
                    {
                        return Err(ctx.err(&span, key, format!(
                            "`{s}` is not a usable dataset name: use letters, digits, '-', '_' and '.'"
                        )));
                    }
                    name = Some(s.to_string());
                }
                "description" => {
                    description = Some(
                        v.get_ref()
                            .as_str()
                            .ok_or_else(|| ctx.err(&span, key, "must be a string"))?
                            .to_string(),
                    );
                }
                "seed" => {
                    let i = int_of(v.get_ref()).ok_or_else(|| {
                        ctx.err(
                            &span,
                            key,
                            format!("must be a whole number, not {}", type_name(v.get_ref())),
                        )
                    })?;
                    if i < 0 {
                        return Err(ctx.err(
                            &span,
                            key,
                            format!("must be zero or positive (got {i})"),
                        ));
                    }
                    seed = Some(i as u64);
                }
                "samples" => samples = parse_samples(&ctx, key, &span, v.get_ref())?,
                "record_burns" => {
                    record_burns = v.get_ref().as_bool().ok_or_else(|| {
                        ctx.err(
                            &span,
                            key,
                            format!("must be true or false, not {}", type_name(v.get_ref())),
                        )
                    })?;
                }
                "compression" => {
                    let s = v.get_ref().as_str();
                    compression = Compression::ALL
                        .into_iter()
                        .find(|c| Some(c.name()) == s)
                        .ok_or_else(|| {
                            let names = Compression::ALL.map(|c| format!("\"{}\"", c.name()));
                            ctx.err(&span, key, format!("must be one of {}", names.join(", ")))
                        })?;
                }
                "scenario" => raw_scenarios = Some(v),
                "engine" => {} // the engine's own notes in a dataset's copy
                _ => {
                    return Err(ctx.err(
                        &span,
                        key,
                        "unknown key (expected one of: name, description, seed, samples, record_burns, compression, [[scenario]])",
                    ));
                }
            }
        }
        let top = 0..0;
        let name =
            name.ok_or_else(|| ctx.err(&top, "name", "missing: every manifest names its dataset"))?;
        let seed = seed.ok_or_else(|| {
            ctx.err(
                &top,
                "seed",
                "missing: the master seed makes the dataset reproducible",
            )
        })?;
        let raw = raw_scenarios.ok_or_else(|| {
            ctx.err(
                &top,
                "scenario",
                "missing: a manifest needs at least one [[scenario]]",
            )
        })?;
        let list = match raw.get_ref() {
            DeValue::Array(a) if !a.is_empty() => a,
            DeValue::Array(_) => return Err(ctx.err(&raw.span(), "scenario", "is empty")),
            other => {
                return Err(ctx.err(
                    &raw.span(),
                    "scenario",
                    format!(
                        "must be a list of tables ([[scenario]]), not {}",
                        type_name(other)
                    ),
                ));
            }
        };
        let mut scenarios = Vec::new();
        for (i, item) in list.iter().enumerate() {
            let t = match item.get_ref() {
                DeValue::Table(t) => t,
                other => {
                    return Err(ctx.err(
                        &item.span(),
                        &format!("scenario[{}]", i + 1),
                        format!("must be a table, not {}", type_name(other)),
                    ));
                }
            };
            scenarios.push(parse_scenario(&ctx, i, t, &item.span(), samples)?);
        }
        let m = Manifest {
            path: path.to_path_buf(),
            name,
            description,
            seed,
            samples,
            record_burns,
            compression,
            scenarios,
            text: own,
        };
        m.cells_checked()?;
        Ok(m)
    }

    /// The cells and runs of each scenario, in order: cells are numbered across scenarios, runs too.
    pub fn spans(&self) -> Vec<ScenarioSpan> {
        let (mut first_cell, mut first_run) = (0u64, 0u64);
        self.scenarios
            .iter()
            .map(|sc| {
                let span = ScenarioSpan {
                    first_cell,
                    cells: sc.cell_count(),
                    first_run,
                    samples: sc.samples,
                };
                first_cell += span.cells;
                first_run += span.cells * span.samples;
                span
            })
            .collect()
    }

    pub fn cell_count(&self) -> u64 {
        self.scenarios.iter().map(|s| s.cell_count()).sum()
    }

    fn cells_checked(&self) -> Result<u64, InputError> {
        let mut cells: u128 = 0;
        let mut runs: u128 = 0;
        for sc in &self.scenarios {
            let n: u128 = sc
                .specs
                .iter()
                .map(|s| match s {
                    Some(Spec::Grid(v)) => v.len() as u128,
                    _ => 1,
                })
                .product();
            cells += n;
            runs += n * sc.samples as u128;
        }
        if cells > u32::MAX as u128 || runs > (1u128 << 48) {
            return Err(InputError::new(format!(
                "{cells} cells and {runs} runs are more than rpod handles (2^32 cells, 2^48 runs)"
            ))
            .in_file(&self.path));
        }
        Ok(runs as u64)
    }

    pub fn run_count(&self) -> u64 {
        self.cells_checked().unwrap_or(0)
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
            let _ = writeln!(s, "scenario {} samples={}", sc.index, sc.samples);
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

fn parse_samples(
    ctx: &Ctx,
    key: &str,
    span: &Range<usize>,
    v: &DeValue,
) -> Result<u64, InputError> {
    let i = int_of(v).ok_or_else(|| {
        ctx.err(
            span,
            key,
            format!("must be a whole number, not {}", type_name(v)),
        )
    })?;
    if i < 1 {
        return Err(ctx.err(span, key, format!("must be at least 1 (got {i})")));
    }
    Ok(i as u64)
}

fn parse_scenario(
    ctx: &Ctx,
    index: usize,
    t: &DeTable,
    span: &Range<usize>,
    default_samples: u64,
) -> Result<Scenario, InputError> {
    let label = format!("scenario[{}]", index + 1);
    let mut specs: Vec<Option<Spec>> = vec![None; Param::COUNT];
    let mut spans: Vec<Range<usize>> = vec![span.clone(); Param::COUNT];
    let mut samples = default_samples;
    for (k, v) in t.iter() {
        let key = k.get_ref().as_ref();
        let kspan = k.span();
        let full = format!("{label}.{key}");
        if key == "samples" {
            samples = parse_samples(ctx, &full, &kspan, v.get_ref())?;
            continue;
        }
        if key == "dispersion" {
            let d = match v.get_ref() {
                DeValue::Table(d) => d,
                other => {
                    return Err(ctx.err(
                        &kspan,
                        &full,
                        format!("must be a table, not {}", type_name(other)),
                    ));
                }
            };
            for (dk, dv) in d.iter() {
                let dkey = dk.get_ref().as_ref();
                let dfull = format!("{full}.{dkey}");
                let p = Param::from_name(dkey, true).ok_or_else(|| {
                    let names: Vec<&str> = Param::ALL
                        .iter()
                        .filter(|p| p.is_dispersion())
                        .map(|p| p.name())
                        .collect();
                    ctx.err(
                        &dk.span(),
                        &dfull,
                        format!("unknown dispersion (expected one of: {})", names.join(", ")),
                    )
                })?;
                specs[p.index()] = Some(parse_spec(ctx, &dfull, p, dv)?);
                spans[p.index()] = dk.span();
            }
            continue;
        }
        let p = Param::from_name(key, false).ok_or_else(|| {
            let names: Vec<&str> = Param::ALL
                .iter()
                .filter(|p| !p.is_dispersion())
                .map(|p| p.name())
                .collect();
            let hint = if Param::from_name(key, true).is_some() {
                " (it belongs in [scenario.dispersion])".to_string()
            } else {
                format!(
                    " (expected one of: {}, samples, [scenario.dispersion])",
                    names.join(", ")
                )
            };
            ctx.err(&kspan, &full, format!("unknown key{hint}"))
        })?;
        specs[p.index()] = Some(parse_spec(ctx, &full, p, v)?);
        spans[p.index()] = kspan;
    }

    let err_at =
        |p: Param, msg: String| ctx.err(&spans[p.index()], &format!("{label}.{}", p.name()), msg);
    let maneuvers: Vec<ManeuverKind> = match &specs[Param::Maneuver.index()] {
        None => {
            return Err(ctx.err(
                span,
                &format!("{label}.maneuver"),
                format!("missing: say which maneuver ({})", MANEUVERS.join(" | ")),
            ));
        }
        Some(spec) => spec_values(spec)
            .iter()
            .filter_map(|v| ManeuverKind::parse(v.as_text()))
            .collect(),
    };
    for p in Param::ALL {
        if specs[p.index()].is_some() && !maneuvers.iter().any(|m| p.applies_to(*m)) {
            let names: Vec<&str> = maneuvers.iter().map(|m| m.name()).collect();
            return Err(err_at(p, format!("does not apply to {}", names.join(", "))));
        }
    }
    let circles = maneuvers.iter().any(|m| m.is_circumnavigation());
    let intercepts = maneuvers.iter().any(|m| !m.is_circumnavigation());
    let mut required = vec![Param::Impulses, Param::AltitudeKm];
    if circles {
        required.push(Param::SizeKm);
    }
    if intercepts {
        required.extend([Param::StartKm, Param::SpanS]);
    }
    for p in required {
        if specs[p.index()].is_none() {
            let what = match p {
                Param::StartKm => "an intercept needs a start position [x, y, z] in km".to_string(),
                Param::SpanS => "an intercept needs its duration in s".to_string(),
                Param::SizeKm => "a circumnavigation needs its size in km".to_string(),
                Param::Impulses => "say how many burns (a revolution, for circles)".to_string(),
                _ => format!("required for {}", p.name()),
            };
            return Err(ctx.err(
                span,
                &format!("{label}.{}", p.name()),
                format!("missing: {what}"),
            ));
        }
    }
    if let Some(spec) = &specs[Param::Impulses.index()] {
        let least = match spec {
            Spec::Drawn(Draw::Uniform { low, .. }) => low[0] as u64,
            s => spec_values(s)
                .iter()
                .map(|v| v.as_count())
                .min()
                .unwrap_or(0),
        };
        for m in &maneuvers {
            if least < m.min_impulses() as u64 {
                return Err(err_at(
                    Param::Impulses,
                    format!(
                        "{least} is too few for {} (it needs at least {}{})",
                        m.name(),
                        m.min_impulses(),
                        if m.is_circumnavigation() {
                            " a revolution: CW targeting is singular over half a revolution"
                        } else {
                            ""
                        }
                    ),
                ));
            }
        }
    }
    let defaults = [
        (Param::Guidance, Value::Text("cw".into())),
        (Param::Truth, Value::Text("two-body".into())),
        (Param::Revolutions, Value::Count(1)),
        (Param::GoalKm, Value::Vector(Vec3::ZERO)),
    ];
    for (p, v) in defaults {
        if specs[p.index()].is_none() && maneuvers.iter().any(|m| p.applies_to(*m)) {
            specs[p.index()] = Some(Spec::Fixed(v));
        }
    }
    for p in Param::ALL.into_iter().filter(|p| p.is_dispersion()) {
        if specs[p.index()].is_none() {
            specs[p.index()] = Some(Spec::Fixed(Value::Real(0.0)));
        }
    }
    let mut strides = vec![0u64; Param::COUNT];
    let mut stride = 1u64;
    for p in Param::ALL.into_iter().rev() {
        if let Some(Spec::Grid(v)) = &specs[p.index()] {
            strides[p.index()] = stride;
            stride = stride.saturating_mul(v.len() as u64);
        }
    }
    Ok(Scenario {
        index,
        samples,
        specs,
        line: ctx.line_of(span),
        strides,
    })
}

/// The values a fixed, grid or choice spec can take (empty for continuous draws).
pub fn spec_values(spec: &Spec) -> Vec<Value> {
    match spec {
        Spec::Fixed(v) => vec![v.clone()],
        Spec::Grid(v) => v.clone(),
        Spec::Drawn(Draw::Choice(v)) => v.clone(),
        Spec::Drawn(_) => vec![],
    }
}

fn describe(kind: Kind) -> String {
    match kind {
        Kind::Text(options) => format!("one of: {}", options.join(", ")),
        Kind::Count(min) => format!("a whole number of at least {min}"),
        Kind::Real { strict: true } => "a number greater than zero".into(),
        Kind::Real { strict: false } => "a number, zero or more".into(),
        Kind::AnyReal => "a number".into(),
        Kind::Vector => "a vector [x, y, z] of numbers".into(),
    }
}

fn parse_scalar(ctx: &Ctx, key: &str, p: Param, v: &Spanned<DeValue>) -> Result<Value, InputError> {
    let span = v.span();
    let bad = |what: String| ctx.err(&span, key, what);
    let want = describe(p.kind());
    match p.kind() {
        Kind::Text(options) => {
            let s = v
                .get_ref()
                .as_str()
                .ok_or_else(|| bad(format!("must be {want}, not {}", type_name(v.get_ref()))))?;
            if !options.contains(&s) {
                return Err(bad(format!("unknown value `{s}` (expected {want})")));
            }
            Ok(Value::Text(s.to_string()))
        }
        Kind::Count(min) => {
            let i = int_of(v.get_ref())
                .ok_or_else(|| bad(format!("must be {want}, not {}", type_name(v.get_ref()))))?;
            if i < min as i64 {
                return Err(bad(format!("must be at least {min} (got {i})")));
            }
            Ok(Value::Count(i as u64))
        }
        Kind::Real { strict } => {
            let x = real(ctx, key, v)?;
            if strict && x <= 0.0 {
                return Err(bad(format!("must be greater than zero (got {x})")));
            }
            if !strict && x < 0.0 {
                return Err(bad(format!("must not be negative (got {x})")));
            }
            Ok(Value::Real(x))
        }
        Kind::AnyReal => Ok(Value::Real(real(ctx, key, v)?)),
        Kind::Vector => Ok(Value::Vector(vector(ctx, key, v)?)),
    }
}

fn real(ctx: &Ctx, key: &str, v: &Spanned<DeValue>) -> Result<f64, InputError> {
    let x = num_of(v.get_ref()).ok_or_else(|| {
        ctx.err(
            &v.span(),
            key,
            format!("must be a number, not {}", type_name(v.get_ref())),
        )
    })?;
    if !x.is_finite() {
        return Err(ctx.err(&v.span(), key, format!("must be a finite number (got {x})")));
    }
    Ok(x)
}

fn vector(ctx: &Ctx, key: &str, v: &Spanned<DeValue>) -> Result<Vec3, InputError> {
    match v.get_ref() {
        DeValue::Array(a) if a.len() == 3 => Ok(Vec3::new(
            real(ctx, key, &a[0])?,
            real(ctx, key, &a[1])?,
            real(ctx, key, &a[2])?,
        )),
        DeValue::Array(a) => Err(ctx.err(
            &v.span(),
            key,
            format!("a vector needs 3 components [x, y, z], not {}", a.len()),
        )),
        other => Err(ctx.err(
            &v.span(),
            key,
            format!(
                "must be a vector [x, y, z] of numbers, not {}",
                type_name(other)
            ),
        )),
    }
}

fn parse_spec(ctx: &Ctx, key: &str, p: Param, v: &Spanned<DeValue>) -> Result<Spec, InputError> {
    match v.get_ref() {
        DeValue::Table(t) => Ok(Spec::Drawn(parse_draw(ctx, key, p, t, &v.span())?)),
        DeValue::Array(a) => {
            let is_grid = match p.kind() {
                Kind::Vector => a.iter().all(|x| x.get_ref().is_array()) || a.is_empty(),
                _ => true,
            };
            if !is_grid {
                return Ok(Spec::Fixed(parse_scalar(ctx, key, p, v)?));
            }
            if a.is_empty() {
                return Err(ctx.err(
                    &v.span(),
                    key,
                    "an empty list is an empty grid: give at least one value",
                ));
            }
            let values = a
                .iter()
                .map(|x| parse_scalar(ctx, key, p, x))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(Spec::Grid(values))
        }
        _ => Ok(Spec::Fixed(parse_scalar(ctx, key, p, v)?)),
    }
}

fn parse_draw(
    ctx: &Ctx,
    key: &str,
    p: Param,
    t: &DeTable,
    span: &Range<usize>,
) -> Result<Draw, InputError> {
    let get = |name: &str| {
        t.iter()
            .find(|(k, _)| k.get_ref().as_ref() == name)
            .map(|(_, v)| v)
    };
    let kind = p.kind();
    if let Some(choice) = get("choice") {
        if let Some((k, _)) = t.iter().find(|(k, _)| k.get_ref().as_ref() != "choice") {
            return Err(ctx.err(
                &k.span(),
                &format!("{key}.{}", k.get_ref()),
                "a choice table takes only `choice`",
            ));
        }
        let list = match choice.get_ref() {
            DeValue::Array(a) if !a.is_empty() => a,
            _ => {
                return Err(ctx.err(
                    &choice.span(),
                    &format!("{key}.choice"),
                    "must be a non-empty list of values",
                ));
            }
        };
        let values = list
            .iter()
            .map(|x| parse_scalar(ctx, &format!("{key}.choice"), p, x))
            .collect::<Result<Vec<_>, _>>()?;
        return Ok(Draw::Choice(values));
    }
    let dist = get("dist").ok_or_else(|| {
        ctx.err(span, key, "a drawn value needs `dist = \"normal\" | \"uniform\" | \"loguniform\"` or `choice = [...]`")
    })?;
    let dname = dist
        .get_ref()
        .as_str()
        .ok_or_else(|| ctx.err(&dist.span(), &format!("{key}.dist"), "must be a string"))?;
    let fields: &[&str] = match dname {
        "normal" => &["mean", "std"],
        "uniform" | "loguniform" => &["low", "high"],
        other => {
            return Err(ctx.err(
                &dist.span(),
                &format!("{key}.dist"),
                format!("unknown distribution `{other}` (expected normal, uniform or loguniform)"),
            ));
        }
    };
    for (k, _) in t.iter() {
        let kn = k.get_ref().as_ref();
        if kn != "dist" && !fields.contains(&kn) {
            return Err(ctx.err(
                &k.span(),
                &format!("{key}.{kn}"),
                format!(
                    "unknown key for a {dname} distribution (it takes {})",
                    fields.join(" and ")
                ),
            ));
        }
    }
    let dim = if kind == Kind::Vector { 3 } else { 1 };
    let comp = |name: &str| -> Result<Vec<f64>, InputError> {
        let v = get(name).ok_or_else(|| {
            ctx.err(
                span,
                &format!("{key}.{name}"),
                format!(
                    "missing: a {dname} distribution needs {}",
                    fields.join(" and ")
                ),
            )
        })?;
        let k = format!("{key}.{name}");
        if dim == 3 {
            match v.get_ref() {
                DeValue::Array(_) => Ok(vector(ctx, &k, v)?.to_array().to_vec()),
                _ => Ok(vec![real(ctx, &k, v)?; 3]),
            }
        } else {
            Ok(vec![real(ctx, &k, v)?])
        }
    };
    let (a, b) = (comp(fields[0])?, comp(fields[1])?);
    let at = |name: &str| {
        let s = get(name).map(|v| v.span()).unwrap_or(span.clone());
        (s, format!("{key}.{name}"))
    };
    match kind {
        Kind::Text(_) => {
            return Err(ctx.err(
                span,
                key,
                "a text value can only be drawn with `choice = [...]`",
            ));
        }
        Kind::Count(min) => {
            if dname != "uniform" {
                return Err(ctx.err(span, key, format!(
                    "a whole number is drawn with `choice = [...]` or a uniform distribution over whole numbers, not {dname}"
                )));
            }
            let (lo, hi) = (a[0], b[0]);
            if lo.fract() != 0.0 || hi.fract() != 0.0 {
                return Err(ctx.err(
                    span,
                    key,
                    "uniform bounds of a whole number must be whole numbers",
                ));
            }
            if lo < min as f64 {
                let (s, k) = at("low");
                return Err(ctx.err(&s, &k, format!("must be at least {min} (got {lo})")));
            }
        }
        _ => {}
    }
    match dname {
        "normal" => {
            if b.iter().any(|s| *s < 0.0) {
                let (s, k) = at("std");
                return Err(ctx.err(&s, &k, "a standard deviation must not be negative"));
            }
            Ok(Draw::Normal { mean: a, std: b })
        }
        _ => {
            for i in 0..dim {
                if a[i] > b[i] {
                    let (s, k) = at("high");
                    return Err(ctx.err(
                        &s,
                        &k,
                        format!("must not be below low ({} < {})", b[i], a[i]),
                    ));
                }
                if dname == "loguniform" && a[i] <= 0.0 {
                    let (s, k) = at("low");
                    return Err(ctx.err(
                        &s,
                        &k,
                        format!("a loguniform distribution needs low > 0 (got {})", a[i]),
                    ));
                }
            }
            if dname == "uniform" {
                Ok(Draw::Uniform { low: a, high: b })
            } else {
                Ok(Draw::LogUniform { low: a, high: b })
            }
        }
    }
}

impl Scenario {
    /// The grid axes in their order (the last varies fastest), with their lengths.
    pub fn axes(&self) -> Vec<(Param, usize)> {
        Param::ALL
            .into_iter()
            .filter_map(|p| match &self.specs[p.index()] {
                Some(Spec::Grid(v)) => Some((p, v.len())),
                _ => None,
            })
            .collect()
    }

    pub fn cell_count(&self) -> u64 {
        self.axes().iter().map(|(_, n)| *n as u64).product()
    }

    /// The value of `p` in the scenario's `local_cell`-th cell (`None`: not set, not applicable).
    pub fn value(&self, p: Param, local_cell: u64) -> Option<CellValue<'_>> {
        match self.specs[p.index()].as_ref()? {
            Spec::Fixed(v) => Some(CellValue::Known(v)),
            Spec::Drawn(d) => Some(CellValue::Drawn(d)),
            Spec::Grid(values) => {
                let stride = self.strides[p.index()];
                Some(CellValue::Known(
                    &values[((local_cell / stride) % values.len() as u64) as usize],
                ))
            }
        }
    }

    /// The value of `p` where it is the same for every run of the cell.
    pub fn known(&self, p: Param, local_cell: u64) -> Option<&Value> {
        match self.value(p, local_cell)? {
            CellValue::Known(v) => Some(v),
            CellValue::Drawn(_) => None,
        }
    }
}
