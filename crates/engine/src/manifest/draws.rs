//! Reading a drawn value's table (`{ dist = "uniform", low = …, high = … }` and the other
//! distributions) into a [`Draw`], every mistake refused with the file, the line and the key.

use super::parse::{Ctx, parse_scalar, real, type_name, vector};
use super::{Draw, Kind, Param};
use crate::error::InputError;
use std::ops::Range;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// A drawn value's table as it is read: its key in the manifest and its entries.
struct DrawTable<'a, 't> {
    ctx: &'a Ctx<'a>,
    key: &'a str,
    t: &'a DeTable<'t>,
    span: &'a Range<usize>,
}

impl DrawTable<'_, '_> {
    fn get(&self, name: &str) -> Option<&Spanned<DeValue<'_>>> {
        self.t
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == name)
            .map(|(_, v)| v)
    }

    /// The error at entry `name` (at the table where it is absent).
    fn err_at(&self, name: &str, msg: impl Into<String>) -> InputError {
        let span = self
            .get(name)
            .map(|v| v.span())
            .unwrap_or(self.span.clone());
        self.ctx.err(&span, &format!("{}.{name}", self.key), msg)
    }

    fn err(&self, msg: impl Into<String>) -> InputError {
        self.ctx.err(self.span, self.key, msg)
    }
}

pub(super) fn parse_draw(
    ctx: &Ctx,
    key: &str,
    p: Param,
    t: &DeTable,
    span: &Range<usize>,
) -> Result<Draw, InputError> {
    let d = DrawTable { ctx, key, t, span };
    if let Some(choice) = d.get("choice") {
        return parse_choice(&d, p, choice);
    }
    let dist = d.get("dist").ok_or_else(|| {
        d.err("a drawn value needs `dist = \"normal\" | \"uniform\" | \"loguniform\"` or `choice = [...]`")
    })?;
    let dname = dist.get_ref().as_str().ok_or_else(|| {
        d.err_at(
            "dist",
            format!("must be a string, not {}", type_name(dist.get_ref())),
        )
    })?;
    let fields: &[&str] = match dname {
        "normal" => &["mean", "std"],
        "uniform" | "loguniform" => &["low", "high"],
        other => {
            return Err(d.err_at(
                "dist",
                format!("unknown distribution `{other}` (expected normal, uniform or loguniform)"),
            ));
        }
    };
    for (k, _) in t.iter() {
        let kn = k.get_ref().as_ref();
        if kn != "dist" && !fields.contains(&kn) {
            return Err(d.err_at(
                kn,
                format!(
                    "unknown key for a {dname} distribution (it takes {})",
                    fields.join(" and ")
                ),
            ));
        }
    }
    let dim = if p.kind().is_vector() { 3 } else { 1 };
    let comp = |name: &str| -> Result<Vec<f64>, InputError> {
        let v = d.get(name).ok_or_else(|| {
            d.err_at(
                name,
                format!(
                    "missing: a {dname} distribution needs {}",
                    fields.join(" and ")
                ),
            )
        })?;
        let k = format!("{key}.{name}");
        match (dim, v.get_ref()) {
            (3, DeValue::Array(_)) => Ok(vector(ctx, &k, v)?.to_array().to_vec()),
            (3, _) => Ok(vec![real(ctx, &k, v)?; 3]),
            _ => Ok(vec![real(ctx, &k, v)?]),
        }
    };
    let (a, b) = (comp(fields[0])?, comp(fields[1])?);
    check_drawn_kind(&d, p.kind(), dname, &a, &b)?;
    finish_draw(&d, dname, a, b)
}

/// `choice = [...]`, alone in its table.
fn parse_choice(d: &DrawTable, p: Param, choice: &Spanned<DeValue>) -> Result<Draw, InputError> {
    if let Some((k, _)) = d.t.iter().find(|(k, _)| k.get_ref().as_ref() != "choice") {
        return Err(d.err_at(k.get_ref().as_ref(), "a choice table takes only `choice`"));
    }
    let list = match choice.get_ref() {
        DeValue::Array(a) if !a.is_empty() => a,
        _ => return Err(d.err_at("choice", "must be a non-empty list of values")),
    };
    let key = format!("{}.choice", d.key);
    let values = list
        .iter()
        .map(|x| parse_scalar(d.ctx, &key, p, x))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Draw::Choice(values))
}

/// Text is drawn only by choice; a whole number only uniformly between whole bounds.
fn check_drawn_kind(
    d: &DrawTable,
    kind: Kind,
    dname: &str,
    low: &[f64],
    high: &[f64],
) -> Result<(), InputError> {
    match kind {
        Kind::Name(_) => Err(d.err("a named value can only be drawn with `choice = [...]`")),
        Kind::Count(min) => {
            if dname != "uniform" {
                return Err(d.err(format!(
                    "a whole number is drawn with `choice = [...]` or a uniform distribution over whole numbers, not {dname}"
                )));
            }
            let (lo, hi) = (low[0], high[0]);
            if lo.fract() != 0.0 || hi.fract() != 0.0 {
                return Err(d.err("uniform bounds of a whole number must be whole numbers"));
            }
            if lo < min as f64 {
                return Err(d.err_at("low", format!("must be at least {min} (got {lo})")));
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// The distribution, its bounds or spread checked.
fn finish_draw(d: &DrawTable, dname: &str, a: Vec<f64>, b: Vec<f64>) -> Result<Draw, InputError> {
    if dname == "normal" {
        if b.iter().any(|s| *s < 0.0) {
            return Err(d.err_at("std", "a standard deviation must not be negative"));
        }
        return Ok(Draw::Normal { mean: a, std: b });
    }
    for (lo, hi) in a.iter().zip(&b) {
        if lo > hi {
            return Err(d.err_at("high", format!("must not be below low ({hi} < {lo})")));
        }
        if dname == "loguniform" && *lo <= 0.0 {
            return Err(d.err_at(
                "low",
                format!("a loguniform distribution needs low > 0 (got {lo})"),
            ));
        }
    }
    Ok(if dname == "uniform" {
        Draw::Uniform { low: a, high: b }
    } else {
        Draw::LogUniform { low: a, high: b }
    })
}
