//! `samples`: a cell's run count, or the rule that stops it on precision.

use super::Stopping;
use super::parse::{Ctx, int_of, num_of, whole};
use crate::error::InputError;
use std::ops::Range;
use toml::de::DeValue;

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
        if !["ci95_rel", "batch", "max"].contains(&kn) {
            return Err(ctx.err(
                &k.span(),
                &format!("{key}.{kn}"),
                "unknown key (a stopping rule takes ci95_rel, batch and max)",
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
    let (rel, rel_at) = field("ci95_rel")?;
    let rel_key = format!("{key}.ci95_rel");
    let ci95_rel = num_of(rel).ok_or_else(|| ctx.wrong_type(&rel_at, &rel_key, "a number", rel))?;
    if !(ci95_rel > 0.0 && ci95_rel.is_finite()) {
        return Err(ctx.err(
            &rel_at,
            &rel_key,
            format!("must be above 0: the half-width asked for, as a fraction of the mean (got {ci95_rel})"),
        ));
    }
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
        ci95_rel,
        batch,
        max,
    }))
}
