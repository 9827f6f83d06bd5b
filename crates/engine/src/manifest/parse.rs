//! Reading a manifest's TOML into a [`Manifest`]: every key checked, every mistake refused with the
//! file, the line, the key and what is wrong.

use super::checks::{check_guidance, check_impulses, check_required};
use super::draws::parse_draw;
use super::samples::{Samples, parse_samples};
use super::{Compression, ENGINE_MARKER, Kind, Manifest, Names, Param, Scenario, Section, Spec};
use super::{Value, spec_values};
use crate::error::InputError;
use rpod_physics::Vec3;
use rpod_physics::maneuver::ManeuverKind;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// The file being read, for messages.
pub(super) struct Ctx<'a> {
    pub(super) path: &'a Path,
    text: &'a str,
    /// The folder its relative paths name files in (absolute).
    pub(super) base: std::path::PathBuf,
}

impl Ctx<'_> {
    fn line_of(&self, span: &Range<usize>) -> usize {
        self.text[..span.start.min(self.text.len())]
            .matches('\n')
            .count()
            + 1
    }

    pub(super) fn err(&self, span: &Range<usize>, key: &str, msg: impl Into<String>) -> InputError {
        InputError::new(msg)
            .in_file(self.path)
            .at_line(Some(self.line_of(span)))
            .for_key(key)
    }

    /// "must be `want`, not <what `v` is>".
    pub(super) fn wrong_type(
        &self,
        span: &Range<usize>,
        key: &str,
        want: &str,
        v: &DeValue,
    ) -> InputError {
        self.err(span, key, format!("must be {want}, not {}", type_name(v)))
    }
}

pub(super) fn type_name(v: &DeValue) -> &'static str {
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

pub(super) fn int_of(v: &DeValue) -> Option<i64> {
    match v {
        DeValue::Integer(i) => i64::from_str_radix(&i.as_str().replace('_', ""), i.radix()).ok(),
        _ => None,
    }
}

pub(super) fn num_of(v: &DeValue) -> Option<f64> {
    match v {
        DeValue::Integer(_) => int_of(v).map(|i| i as f64),
        DeValue::Float(f) => f.as_str().replace('_', "").parse().ok(),
        _ => None,
    }
}

/// The top-level keys as they are read.
#[derive(Default)]
struct Top<'t> {
    name: Option<String>,
    description: Option<String>,
    seed: Option<u64>,
    samples: Option<Samples>,
    record_burns: bool,
    sensitivity: Option<Range<usize>>,
    compression: Compression,
    scenarios: Option<&'t Spanned<DeValue<'t>>>,
}

/// Reads and checks manifest `text` (`path` names it in messages).
pub(super) fn manifest(path: &Path, text: &str) -> Result<Manifest, InputError> {
    let own = match text.find(ENGINE_MARKER) {
        Some(i) => text[..i].trim_end().to_string() + "\n",
        None => text.to_string(),
    };
    let ctx = Ctx {
        path,
        text,
        base: base_dir(path, text),
    };
    let doc = DeTable::parse(text).map_err(|e| {
        let line = e.span().map(|s| ctx.line_of(&s));
        let msg = e.message().trim().to_string();
        InputError::new(format!("TOML syntax error: {msg}"))
            .in_file(path)
            .at_line(line)
    })?;
    let mut top = Top::default();
    for (k, v) in doc.get_ref().iter() {
        top_key(&ctx, &mut top, k.get_ref().as_ref(), &k.span(), v)?;
    }
    let at_top = 0..0;
    let name = top
        .name
        .ok_or_else(|| ctx.err(&at_top, "name", "missing: every manifest names its dataset"))?;
    let seed = top.seed.ok_or_else(|| {
        ctx.err(
            &at_top,
            "seed",
            "missing: the master seed makes the dataset reproducible",
        )
    })?;
    let samples = top.samples.unwrap_or(Samples::Fixed(1));
    let raw = top.scenarios.ok_or_else(|| {
        ctx.err(
            &at_top,
            "scenario",
            "missing: a manifest needs at least one [[scenario]]",
        )
    })?;
    let mut scenarios = scenario_list(&ctx, raw)?
        .into_iter()
        .enumerate()
        .map(|(i, (t, span))| parse_scenario(&ctx, i, t, &span, samples))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(span) = &top.sensitivity {
        let mut any = false;
        for sc in &mut scenarios {
            any |= super::design::attach(sc).map_err(|why| {
                ctx.err(
                    span,
                    "sensitivity",
                    format!("scenario[{}] (line {}) {why}", sc.index + 1, sc.line),
                )
            })?;
        }
        if !any {
            return Err(ctx.err(
                span,
                "sensitivity",
                "no scenario has a random input (a dispersion or a drawn value) to apportion",
            ));
        }
    }
    Ok(Manifest {
        path: path.to_path_buf(),
        base_dir: ctx.base.clone(),
        name,
        description: top.description,
        seed,
        samples: samples.reserved(),
        stopping: samples.stopping(),
        record_burns: top.record_burns,
        sensitivity: top.sensitivity.is_some(),
        compression: top.compression,
        scenarios,
        text: own,
    })
}

/// The folder a manifest's relative paths name files in: the one its dataset copy's notes record
/// (`origin`, the folder of the manifest that was run), else the manifest's own (the working
/// folder's for a manifest of no file), made absolute so that a path resolves the same from any
/// working folder.
fn base_dir(path: &Path, text: &str) -> std::path::PathBuf {
    let noted = text.find(ENGINE_MARKER).and_then(|i| {
        let t: toml::Table = toml::from_str(&text[i..]).ok()?;
        Some(std::path::PathBuf::from(
            t.get("engine")?.get("origin")?.as_str()?,
        ))
    });
    noted.unwrap_or_else(|| {
        let cwd = std::env::current_dir().unwrap_or_default();
        match path.parent() {
            Some(d) if path.is_file() && !d.as_os_str().is_empty() => cwd.join(d),
            _ => cwd,
        }
    })
}

/// One top-level key into `top`.
fn top_key<'t>(
    ctx: &Ctx,
    top: &mut Top<'t>,
    key: &str,
    span: &Range<usize>,
    v: &'t Spanned<DeValue<'t>>,
) -> Result<(), InputError> {
    let value = v.get_ref();
    match key {
        "name" => top.name = Some(dataset_name(ctx, span, key, value)?),
        "description" => {
            let s = value
                .as_str()
                .ok_or_else(|| ctx.wrong_type(span, key, "a string", value))?;
            top.description = Some(s.to_string());
        }
        "seed" => {
            let i = whole(ctx, span, key, value)?;
            if i < 0 {
                return Err(ctx.err(span, key, format!("must be zero or positive (got {i})")));
            }
            top.seed = Some(i as u64);
        }
        "samples" => top.samples = Some(parse_samples(ctx, key, span, value)?),
        "record_burns" => {
            top.record_burns = value
                .as_bool()
                .ok_or_else(|| ctx.wrong_type(span, key, "true or false", value))?;
        }
        "sensitivity" => {
            let on = value
                .as_bool()
                .ok_or_else(|| ctx.wrong_type(span, key, "true or false", value))?;
            top.sensitivity = on.then(|| span.clone());
        }
        "compression" => {
            let s = value.as_str();
            top.compression = Compression::ALL
                .into_iter()
                .find(|c| Some(c.name()) == s)
                .ok_or_else(|| {
                    let names = Compression::ALL.map(|c| format!("\"{}\"", c.name()));
                    ctx.err(span, key, format!("must be one of {}", names.join(", ")))
                })?;
        }
        "scenario" => top.scenarios = Some(v),
        "engine" => {} // the engine's own notes in a dataset's copy
        _ => {
            return Err(ctx.err(
                span,
                key,
                "unknown key (expected one of: name, description, seed, samples, sensitivity, record_burns, compression, [[scenario]])",
            ));
        }
    }
    Ok(())
}

/// A dataset name: a folder name that is safe everywhere.
fn dataset_name(
    ctx: &Ctx,
    span: &Range<usize>,
    key: &str,
    v: &DeValue,
) -> Result<String, InputError> {
    let s = v
        .as_str()
        .ok_or_else(|| ctx.wrong_type(span, key, "a string", v))?;
    let usable = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.');
    if s.is_empty() || !s.chars().all(usable) {
        return Err(ctx.err(
            span,
            key,
            format!("`{s}` is not a usable dataset name: use letters, digits, '-', '_' and '.'"),
        ));
    }
    Ok(s.to_string())
}

/// A whole number of any sign.
pub(super) fn whole(
    ctx: &Ctx,
    span: &Range<usize>,
    key: &str,
    v: &DeValue,
) -> Result<i64, InputError> {
    int_of(v).ok_or_else(|| ctx.wrong_type(span, key, "a whole number", v))
}

/// The `[[scenario]]` tables, with their spans.
fn scenario_list<'t>(
    ctx: &Ctx,
    raw: &'t Spanned<DeValue<'t>>,
) -> Result<Vec<(&'t DeTable<'t>, Range<usize>)>, InputError> {
    let list = match raw.get_ref() {
        DeValue::Array(a) if !a.is_empty() => a,
        DeValue::Array(_) => return Err(ctx.err(&raw.span(), "scenario", "is empty")),
        other => {
            return Err(ctx.wrong_type(
                &raw.span(),
                "scenario",
                "a list of tables ([[scenario]])",
                other,
            ));
        }
    };
    list.iter()
        .enumerate()
        .map(|(i, item)| match item.get_ref() {
            DeValue::Table(t) => Ok((t, item.span())),
            other => Err(ctx.wrong_type(
                &item.span(),
                &format!("scenario[{}]", i + 1),
                "a table",
                other,
            )),
        })
        .collect()
}

/// A scenario's parameters as read, each with the span of its key (the header's where unset).
struct ScenarioKeys {
    specs: Vec<Option<Spec>>,
    spans: Vec<Range<usize>>,
    samples: Samples,
    /// The scenario has a `[scenario.safety]` table.
    safety: bool,
    /// The scenario has a `[scenario.navigation]` table.
    navigation: bool,
    /// A named set of dispersions its own keys override (`dispersion = "realistic"`).
    preset: Option<super::Preset>,
    /// Its `epoch`.
    epoch: Option<super::Epoch>,
    /// Its `ephemeris` file, and the span of the key's value.
    ephemeris: Option<(&'static crate::ephemeris::SpkFile, Range<usize>)>,
}

impl ScenarioKeys {
    fn set(&mut self, p: Param, spec: Spec, span: Range<usize>) {
        self.specs[p.index()] = Some(spec);
        self.spans[p.index()] = span;
    }
}

fn parse_scenario(
    ctx: &Ctx,
    index: usize,
    t: &DeTable,
    span: &Range<usize>,
    default_samples: Samples,
) -> Result<Scenario, InputError> {
    let label = format!("scenario[{}]", index + 1);
    let mut keys = ScenarioKeys {
        specs: vec![None; Param::COUNT],
        spans: vec![span.clone(); Param::COUNT],
        samples: default_samples,
        safety: false,
        navigation: false,
        preset: None,
        epoch: None,
        ephemeris: None,
    };
    for (k, v) in t.iter() {
        scenario_key(ctx, &label, &mut keys, k, v)?;
    }
    if let Some(preset) = keys.preset {
        for (p, x) in preset.values() {
            // A navigation filter replaces the white navigation errors: the preset's stay out.
            let white_nav = matches!(p, Param::NavPositionM | Param::NavVelocityMps);
            if keys.specs[p.index()].is_none() && !(white_nav && keys.navigation) {
                keys.specs[p.index()] = Some(Spec::Fixed(Value::Real(x)));
            }
        }
    }
    let err_at = |p: Param, msg: String| {
        let section = p
            .section()
            .table()
            .map_or(String::new(), |t| format!("{t}."));
        ctx.err(
            &keys.spans[p.index()],
            &format!("{label}.{section}{}", p.name()),
            msg,
        )
    };
    let maneuvers = scenario_maneuvers(ctx, &label, span, &keys.specs)?;
    for p in Param::ALL {
        if keys.specs[p.index()].is_some() && !maneuvers.iter().any(|m| p.applies_to(*m)) {
            let names: Vec<&str> = maneuvers.iter().map(|m| m.name()).collect();
            return Err(err_at(p, format!("does not apply to {}", names.join(", "))));
        }
    }
    check_required(ctx, &label, span, &keys.specs, &maneuvers)?;
    check_impulses(&keys.specs, &maneuvers, &err_at)?;
    check_guidance(&keys.specs, &maneuvers, &err_at)?;
    super::checks::check_safety(&keys.specs, &err_at)?;
    if let Some(super::StopOn::Share(zone)) = keys.samples.stopping().map(|r| r.on) {
        if !keys.safety || keys.specs[zone.needs().index()].is_none() {
            return Err(ctx.err(
                span,
                &format!("{label}.samples"),
                format!(
                    "the stopping rule watches {}, but the scenario sets no {} in [scenario.safety]",
                    zone.share_name(),
                    zone.needs().name()
                ),
            ));
        }
    }
    super::checks::check_navigation(&keys.specs, keys.navigation, &err_at)?;
    let mut specs = keys.specs;
    let far = super::far::far_terms(&specs);
    super::far::check_srp(&specs, far, &err_at)?;
    fill_defaults(&mut specs, &maneuvers, keys.navigation, far.srp);
    let epoch = super::far::epoch(ctx, &label, span, keys.epoch, &keys.ephemeris, far)?;
    let strides = strides(&specs);
    Ok(Scenario {
        index,
        samples: keys.samples.reserved(),
        stopping: keys.samples.stopping(),
        design: None,
        safety: keys.safety,
        navigation: keys.navigation,
        epoch,
        ephemeris: keys.ephemeris.map(|(f, _)| f),
        specs,
        line: ctx.line_of(span),
        strides,
    })
}

/// A dispersion preset by name.
fn preset(
    ctx: &Ctx,
    key: &str,
    span: &Range<usize>,
    name: &str,
) -> Result<super::Preset, InputError> {
    super::Preset::parse(name).ok_or_else(|| {
        let names: Vec<&str> = super::Preset::ALL.iter().map(|p| p.name()).collect();
        ctx.err(
            span,
            key,
            format!(
                "unknown dispersion preset {name:?} (expected one of: {})",
                names.join(", ")
            ),
        )
    })
}

/// One key of a scenario table into `keys`.
fn scenario_key(
    ctx: &Ctx,
    label: &str,
    keys: &mut ScenarioKeys,
    k: &Spanned<std::borrow::Cow<'_, str>>,
    v: &Spanned<DeValue>,
) -> Result<(), InputError> {
    let key = k.get_ref().as_ref();
    let kspan = k.span();
    let full = format!("{label}.{key}");
    if key == "samples" {
        keys.samples = parse_samples(ctx, &full, &kspan, v.get_ref())?;
        return Ok(());
    }
    if key == "ephemeris" {
        keys.ephemeris = Some(super::far::ephemeris_key(ctx, &full, v)?);
        return Ok(());
    }
    if key == "epoch" {
        let DeValue::String(text) = v.get_ref() else {
            return Err(ctx.wrong_type(
                &v.span(),
                &full,
                "a date and time, ISO 8601 UTC",
                v.get_ref(),
            ));
        };
        keys.epoch = Some(super::Epoch::parse(text).map_err(|why| ctx.err(&v.span(), &full, why))?);
        return Ok(());
    }
    let sections = [Section::Dispersion, Section::Safety, Section::Navigation];
    if let Some(section) = sections.into_iter().find(|s| s.table() == Some(key)) {
        if let (Section::Dispersion, DeValue::String(name)) = (section, v.get_ref()) {
            keys.preset = Some(preset(ctx, &full, &v.span(), name)?);
            return Ok(());
        }
        let DeValue::Table(d) = v.get_ref() else {
            let what = match section {
                Section::Dispersion => "a table, or a preset's name (\"realistic\")",
                _ => "a table",
            };
            return Err(ctx.wrong_type(&kspan, &full, what, v.get_ref()));
        };
        keys.safety |= section == Section::Safety;
        keys.navigation |= section == Section::Navigation;
        for (dk, dv) in d.iter() {
            let dkey = dk.get_ref().as_ref();
            let dfull = format!("{full}.{dkey}");
            if section == Section::Dispersion && dkey == "preset" {
                let DeValue::String(name) = dv.get_ref() else {
                    return Err(ctx.wrong_type(
                        &dv.span(),
                        &dfull,
                        "a preset's name",
                        dv.get_ref(),
                    ));
                };
                keys.preset = Some(preset(ctx, &dfull, &dv.span(), name)?);
                continue;
            }
            let p = Param::from_name(dkey, section).ok_or_else(|| {
                let names = Param::names(section).join(", ");
                let what = match section {
                    Section::Dispersion => "unknown dispersion",
                    Section::Navigation => "unknown navigation key",
                    _ => "unknown safety key",
                };
                ctx.err(
                    &dk.span(),
                    &dfull,
                    format!("{what} (expected one of: {names})"),
                )
            })?;
            keys.set(p, parse_spec(ctx, &dfull, p, dv)?, dk.span());
        }
        return Ok(());
    }
    let p = Param::from_name(key, Section::Scenario).ok_or_else(|| {
        let home = sections
            .into_iter()
            .find(|s| Param::from_name(key, *s).is_some())
            .and_then(Section::table);
        let hint = match home {
            Some(t) => format!(" (it belongs in [scenario.{t}])"),
            None => format!(
                " (expected one of: {}, samples, epoch, ephemeris, [scenario.dispersion], [scenario.safety], [scenario.navigation])",
                Param::names(Section::Scenario).join(", ")
            ),
        };
        ctx.err(&kspan, &full, format!("unknown key{hint}"))
    })?;
    keys.set(p, parse_spec(ctx, &full, p, v)?, kspan);
    Ok(())
}

/// The maneuvers a scenario flies (a scenario must say).
fn scenario_maneuvers(
    ctx: &Ctx,
    label: &str,
    span: &Range<usize>,
    specs: &[Option<Spec>],
) -> Result<Vec<ManeuverKind>, InputError> {
    match &specs[Param::Maneuver.index()] {
        None => Err(ctx.err(
            span,
            &format!("{label}.maneuver"),
            format!(
                "missing: say which maneuver ({})",
                Names::Maneuver.names().join(" | ")
            ),
        )),
        Some(spec) => Ok(spec_values(spec)
            .iter()
            .filter_map(|v| v.maneuver())
            .collect()),
    }
}

/// The defaults of the parameters a scenario leaves unset, where they apply (navigation's only with
/// its table, radiation pressure's only where it acts).
fn fill_defaults(
    specs: &mut [Option<Spec>],
    maneuvers: &[ManeuverKind],
    navigation: bool,
    srp: bool,
) {
    for p in Param::ALL {
        if p.section() == Section::Navigation && !navigation {
            continue;
        }
        if matches!(p, Param::SrpChaserM2Kg | Param::SrpTargetM2Kg) && !srp {
            continue;
        }
        let applies = p.is_dispersion() || maneuvers.iter().any(|m| p.applies_to(*m));
        if let (None, true, Some(v)) = (&specs[p.index()], applies, p.default_value()) {
            specs[p.index()] = Some(Spec::Fixed(v));
        }
    }
}

/// For each grid axis, how many cells one step along it spans (the last axis varies fastest).
fn strides(specs: &[Option<Spec>]) -> Vec<u64> {
    let mut strides = vec![0u64; Param::COUNT];
    let mut stride = 1u64;
    for p in Param::ALL.into_iter().rev() {
        if let Some(Spec::Grid(v)) = &specs[p.index()].as_ref().filter(|_| p.is_axis()) {
            strides[p.index()] = stride;
            stride = stride.saturating_mul(v.len() as u64);
        }
    }
    strides
}

pub(super) fn parse_scalar(
    ctx: &Ctx,
    key: &str,
    p: Param,
    v: &Spanned<DeValue>,
) -> Result<Value, InputError> {
    let span = v.span();
    let bad = |what: String| ctx.err(&span, key, what);
    let want = p.describe();
    match p.kind() {
        Kind::Name(names) => {
            let s = v
                .get_ref()
                .as_str()
                .ok_or_else(|| ctx.wrong_type(&span, key, &want, v.get_ref()))?;
            names.parse(s).ok_or_else(|| {
                bad(match names {
                    Names::Truth => super::checks::unknown_truth(s),
                    Names::Guidance => format!(
                        "unknown guidance model `{s}` (expected cw: Clohessy–Wiltshire, ss: Schweighart–Sedwick, ya: Yamanaka–Ankersen, or exact: targeting through the truth)"
                    ),
                    Names::Maneuver => format!("unknown value `{s}` (expected {want})"),
                    Names::Filter => format!("unknown filter `{s}` (expected {want})"),
                    Names::Sensor => format!(
                        "unknown sensor `{s}` (expected position: the relative position per Hill axis, range-angles: range, azimuth and elevation, or angles: azimuth and elevation alone)"
                    ),
                })
            })
        }
        Kind::Count(min) => {
            let i = int_of(v.get_ref())
                .ok_or_else(|| ctx.wrong_type(&span, key, &want, v.get_ref()))?;
            if i < min as i64 {
                return Err(bad(format!("must be at least {min} (got {i})")));
            }
            Ok(Value::Count(i as u64))
        }
        Kind::Real { strict } => {
            let x = real(ctx, key, v)?;
            if p == Param::AltitudeKm && x <= 0.0 {
                return Err(bad(format!(
                    "must be greater than zero (got {x}): it is the target's periapsis altitude, and the periapsis would be at or below the surface"
                )));
            }
            if strict && x <= 0.0 {
                return Err(bad(format!("must be greater than zero (got {x})")));
            }
            if !strict && x < 0.0 {
                return Err(bad(format!("must not be negative (got {x})")));
            }
            Ok(Value::Real(x))
        }
        Kind::AnyReal => Ok(Value::Real(real(ctx, key, v)?)),
        Kind::AcuteAngle => {
            let x = real(ctx, key, v)?;
            if !(x > 0.0 && x < 90.0) {
                return Err(bad(format!(
                    "must be above 0 and below 90 degrees (got {x}): a cone's half-angle"
                )));
            }
            Ok(Value::Real(x))
        }
        Kind::PositiveVector => {
            let x = vector(ctx, key, v)?;
            if !(x.x > 0.0 && x.y > 0.0 && x.z > 0.0) {
                return Err(bad(format!(
                    "every semi-axis must be greater than zero (got [{}, {}, {}])",
                    x.x, x.y, x.z
                )));
            }
            Ok(Value::Vector(x))
        }
        Kind::Direction => {
            let x = vector(ctx, key, v)?;
            if !(x.norm() > 0.0) {
                return Err(bad("a direction must not be zero".to_string()));
            }
            Ok(Value::Vector(x))
        }
        Kind::UnitInterval => {
            let x = real(ctx, key, v)?;
            if !(0.0..1.0).contains(&x) {
                return Err(bad(format!(
                    "must be at least 0 and below 1 (got {x}): rpod flies closed orbits"
                )));
            }
            Ok(Value::Real(x))
        }
        Kind::Vector => Ok(Value::Vector(vector(ctx, key, v)?)),
    }
}

/// Why `s` is not a truth model: which term is unknown.
pub(super) fn real(ctx: &Ctx, key: &str, v: &Spanned<DeValue>) -> Result<f64, InputError> {
    let x = num_of(v.get_ref())
        .ok_or_else(|| ctx.wrong_type(&v.span(), key, "a number", v.get_ref()))?;
    if !x.is_finite() {
        return Err(ctx.err(&v.span(), key, format!("must be a finite number (got {x})")));
    }
    Ok(x)
}

pub(super) fn vector(ctx: &Ctx, key: &str, v: &Spanned<DeValue>) -> Result<Vec3, InputError> {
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
        other => Err(ctx.wrong_type(&v.span(), key, "a vector [x, y, z] of numbers", other)),
    }
}

fn parse_spec(ctx: &Ctx, key: &str, p: Param, v: &Spanned<DeValue>) -> Result<Spec, InputError> {
    match v.get_ref() {
        DeValue::Table(_) if p == Param::DvBudgetMps => Err(ctx.err(
            &v.span(),
            key,
            "a budget is a number or a list of numbers, not drawn: it is what each cell's runs are held against",
        )),
        DeValue::Table(t) => Ok(Spec::Drawn(parse_draw(ctx, key, p, t, &v.span())?)),
        DeValue::Array(a) => {
            let is_grid = match p.kind() {
                k if k.is_vector() => a.iter().all(|x| x.get_ref().is_array()) || a.is_empty(),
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
