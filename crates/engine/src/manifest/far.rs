//! The far world's keys of a scenario: `epoch` and `ephemeris`, and the checks that tie them and
//! the radiation pressure coefficients to the truths that use them.

use super::parse::Ctx;
use super::{Epoch, Param, Spec, Value};
use crate::ephemeris::SpkFile;
use crate::error::InputError;
use std::ops::Range;
use toml::Spanned;
use toml::de::DeValue;

/// How long past its epoch a flight may read an ephemeris file: a year.
const EPHEMERIS_YEAR_S: f64 = 365.25 * 86_400.0;

/// The far world's terms any of a scenario's truths has.
pub(super) fn far_terms(specs: &[Option<Spec>]) -> rpod_physics::far::FarTerms {
    let truths: Vec<rpod_physics::models::TruthModel> = specs[Param::Truth.index()]
        .as_ref()
        .map(super::cells::spec_values)
        .unwrap_or_default()
        .iter()
        .filter_map(Value::truth)
        .collect();
    let mut far = rpod_physics::far::FarTerms::default();
    for t in truths {
        let f = t.far();
        far.sun |= f.sun;
        far.moon |= f.moon;
        far.srp |= f.srp;
    }
    far
}

/// The scenario's radiation pressure coefficients, refused where no truth has `+srp`.
pub(super) fn check_srp(
    specs: &[Option<Spec>],
    far: rpod_physics::far::FarTerms,
    err_at: &dyn Fn(Param, String) -> InputError,
) -> Result<(), InputError> {
    if !far.srp {
        for p in [Param::SrpChaserM2Kg, Param::SrpTargetM2Kg] {
            if specs[p.index()].is_some() {
                return Err(err_at(
                    p,
                    "solar radiation pressure does not act: no truth of the scenario has +srp"
                        .into(),
                ));
            }
        }
    }
    Ok(())
}

/// `ephemeris = "path"`: the file, read (once a process), and the span of its value.
pub(super) fn ephemeris_key(
    ctx: &Ctx,
    full: &str,
    v: &Spanned<DeValue>,
) -> Result<(&'static SpkFile, Range<usize>), InputError> {
    let DeValue::String(path) = v.get_ref() else {
        return Err(ctx.wrong_type(
            &v.span(),
            full,
            "the path of a JPL ephemeris file (SPK)",
            v.get_ref(),
        ));
    };
    // A relative path is the manifest's folder's, and the dataset copy's that of the manifest run.
    let resolved = ctx.base.join(path.as_ref());
    let resolved = resolved.to_string_lossy();
    // A message names the file as the manifest does, the same from whatever folder it is read.
    let file = crate::ephemeris::open(&resolved)
        .map_err(|why| ctx.err(&v.span(), full, why.replace(resolved.as_ref(), path)))?;
    Ok((file, v.span()))
}

/// The scenario's epoch: its own, or the default where it flies a far term; refused where no
/// truth uses it, and where its ephemeris file does not cover it and the year after it.
pub(super) fn epoch(
    ctx: &Ctx,
    label: &str,
    span: &Range<usize>,
    given: Option<Epoch>,
    ephemeris: &Option<(&'static SpkFile, Range<usize>)>,
    far: rpod_physics::far::FarTerms,
) -> Result<Option<Epoch>, InputError> {
    let idle = "does nothing here: no truth of the scenario has +sun, +moon or +srp";
    if given.is_some() && !far.any() {
        return Err(ctx.err(span, &format!("{label}.epoch"), format!("an epoch {idle}")));
    }
    if let (Some((_, vspan)), false) = (ephemeris, far.any()) {
        return Err(ctx.err(
            vspan,
            &format!("{label}.ephemeris"),
            format!("an ephemeris {idle}"),
        ));
    }
    let epoch = match given {
        Some(e) => Some(e),
        None if far.any() => Some(Epoch::parse(Epoch::DEFAULT_TEXT).expect("a date")),
        None => None,
    };
    if let (Some((file, vspan)), Some(e)) = (ephemeris, &epoch) {
        let (a, b) = file.covers_tt_s;
        if e.tt_s < a || e.tt_s + EPHEMERIS_YEAR_S > b {
            return Err(ctx.err(
                vspan,
                &format!("{label}.ephemeris"),
                format!(
                    "{} covers {} to {} TDB: the epoch {} and the year after it must lie inside",
                    file.path,
                    hifitime::Epoch::from_tdb_seconds(a),
                    hifitime::Epoch::from_tdb_seconds(b),
                    e.text
                ),
            ));
        }
    }
    Ok(epoch)
}
