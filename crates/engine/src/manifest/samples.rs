//! `samples`: a cell's run count, or the rule that stops it on precision.

use super::parse::{Ctx, int_of, num_of, whole};
use super::{StopOn, Stopping, Zone};
use crate::error::InputError;
use std::ops::Range;
use toml::de::{DeTable, DeValue};

/// `samples` as written: a count, or a stopping rule.
#[derive(Clone, Copy, Debug)]
pub(super) enum Samples {
    Fixed(u64),
    Stop(Stopping),
}

impl Samples {
    /// The runs a cell reserves.
    pub(super) fn reserved(self) -> u64 {
        match self {
            Samples::Fixed(n) => n,
            Samples::Stop(s) => s.max,
        }
    }
    pub(super) fn stopping(self) -> Option<Stopping> {
        match self {
            Samples::Fixed(_) => None,
            Samples::Stop(s) => Some(s),
        }
    }
}

/// The largest batch: a batch is one part file, held in memory whole while it is written.
const MAX_BATCH: u64 = 1 << 20;

pub(super) fn parse_samples(
    ctx: &Ctx,
    key: &str,
    span: &Range<usize>,
    v: &DeValue,
) -> Result<Samples, InputError> {
    let DeValue::Table(t) = v else {
        let i = whole(ctx, span, key, v)?;
        if i < 1 {
            return Err(ctx.err(span, key, format!("must be at least 1 (got {i})")));
        }
        return Ok(Samples::Fixed(i as u64));
    };
    let field = |name: &str| -> Result<(&DeValue, Range<usize>), InputError> {
        t.get(name).map(|v| (v.get_ref(), v.span())).ok_or_else(|| {
            ctx.err(
                span,
                &format!("{key}.{name}"),
                "missing: a stopping rule is { ci95_rel = 0.01, batch = 250, max = 20000 }",
            )
        })
    };
    for (k, _) in t.iter() {
        let kn = k.get_ref().as_ref();
        if !["ci95_rel", "below", "on", "batch", "max"].contains(&kn) {
            return Err(ctx.err(
                &k.span(),
                &format!("{key}.{kn}"),
                "unknown key (a stopping rule takes on, ci95_rel or below, batch and max)",
            ));
        }
    }
    let count = |name: &str| -> Result<u64, InputError> {
        let (v, at) = field(name)?;
        let full = format!("{key}.{name}");
        let i = int_of(v).ok_or_else(|| ctx.wrong_type(&at, &full, "a whole number", v))?;
        if i < 1 {
            return Err(ctx.err(&at, &full, format!("must be at least 1 (got {i})")));
        }
        Ok(i as u64)
    };
    let on = parse_on(ctx, key, t)?;
    let below = match t.get("below") {
        None => None,
        Some(v) => {
            let full = format!("{key}.below");
            let x = num_of(v.get_ref())
                .ok_or_else(|| ctx.wrong_type(&v.span(), &full, "a number", v.get_ref()))?;
            if on == StopOn::MeanDv {
                return Err(ctx.err(
                    &v.span(),
                    &full,
                    "a threshold is for a share (on = \"p_abort_violation\", say), not the mean Δv",
                ));
            }
            if !(x > 0.0 && x < 1.0) {
                return Err(ctx.err(
                    &v.span(),
                    &full,
                    format!("must be a share above 0 and below 1 (got {x})"),
                ));
            }
            if t.get("ci95_rel").is_some() {
                return Err(ctx.err(
                    &v.span(),
                    &full,
                    "give ci95_rel or below, not both: a rule stops on a width or on a threshold",
                ));
            }
            Some(x)
        }
    };
    let ci95_rel = if below.is_some() {
        f64::NAN
    } else {
        let (rel, rel_at) = field("ci95_rel")?;
        let rel_key = format!("{key}.ci95_rel");
        let ci95_rel =
            num_of(rel).ok_or_else(|| ctx.wrong_type(&rel_at, &rel_key, "a number", rel))?;
        if !(ci95_rel > 0.0 && ci95_rel.is_finite()) {
            return Err(ctx.err(
                &rel_at,
                &rel_key,
                format!("must be above 0: the half-width asked for, as a fraction of the estimate (got {ci95_rel})"),
            ));
        }
        ci95_rel
    };
    let (batch, max) = (count("batch")?, count("max")?);
    if batch > MAX_BATCH {
        let at = field("batch")?.1;
        return Err(ctx.err(
            &at,
            &format!("{key}.batch"),
            format!(
                "must be at most {MAX_BATCH} (a batch is one part file, held whole; got {batch})"
            ),
        ));
    }
    if max < batch {
        let at = field("max")?.1;
        return Err(ctx.err(
            &at,
            &format!("{key}.max"),
            format!("must be at least the batch, {batch} (got {max})"),
        ));
    }
    Ok(Samples::Stop(Stopping {
        on,
        ci95_rel,
        below,
        batch,
        max,
    }))
}

/// A rule's `on`: the mean Δv by default, or a zone's share.
fn parse_on(ctx: &Ctx, key: &str, t: &DeTable) -> Result<StopOn, InputError> {
    let Some(v) = t.get("on") else {
        return Ok(StopOn::MeanDv);
    };
    let full = format!("{key}.on");
    let names: Vec<&str> = ["dv_mean_mps"]
        .into_iter()
        .chain(Zone::ALL.map(Zone::share_name))
        .collect();
    let s = v.get_ref().as_str();
    if s == Some("dv_mean_mps") {
        return Ok(StopOn::MeanDv);
    }
    Zone::ALL
        .into_iter()
        .find(|z| Some(z.share_name()) == s)
        .map(StopOn::Share)
        .ok_or_else(|| {
            ctx.err(
                &v.span(),
                &full,
                format!("must be one of: {}", names.join(", ")),
            )
        })
}
