//! How a burn is aimed: the velocity a guidance model says reaches the burn's aim, from the
//! (navigated) relative state. CW ([`CwGuidance`]), any other linear model ([`LinearGuidance`]:
//! Schweighart–Sedwick, Yamanaka–Ankersen), or the truth itself ([`ExactGuidance`]).

use super::truth::{Failure, Truth};
use crate::Vec3;
use crate::cw::HillStm;
use crate::cw::{CwTransfer, GuidanceError};
use crate::linear::{self, LinearModel};

/// A guidance model.
pub trait Guidance {
    /// Whether it aims through the truth (then the start is aimed from the truth at t = 0).
    const READS_TRUTH: bool = false;
    /// The relative velocity (Hill axes) wanted at `rho_km` at `t_s` to reach `aim_km` after `dt_s`;
    /// `leg` is the leg the flight coasts next (0-based), `burn` the burn being aimed.
    fn velocity<T: Truth>(
        &mut self,
        truth: &T,
        t_s: f64,
        rho_km: Vec3,
        aim_km: Vec3,
        dt_s: f64,
        leg: usize,
    ) -> Result<Vec3, Failure>;
}

#[inline]
fn failure(leg: usize) -> impl Fn(GuidanceError) -> Failure {
    move |error| Failure::Guidance {
        burn: leg.saturating_sub(1),
        error,
    }
}

/// CW guidance, reusing the targeting inverse while consecutive burns have the same transfer time.
#[derive(Clone, Debug)]
pub struct CwGuidance {
    n_rad_s: f64,
    last: Option<CwTransfer>,
}

impl CwGuidance {
    /// CW guidance at mean motion `n_rad_s`.
    #[inline]
    pub fn new(n_rad_s: f64) -> Self {
        CwGuidance {
            n_rad_s,
            last: None,
        }
    }

    /// The transfer over `dt_s`: the last one where it has that duration.
    #[inline(always)]
    pub fn transfer(&mut self, dt_s: f64) -> Result<&CwTransfer, GuidanceError> {
        match self.last {
            Some(ref t) if t.dt_s == dt_s => {}
            _ => self.last = Some(CwTransfer::new(self.n_rad_s, dt_s)?),
        }
        Ok(self.last.as_ref().expect("just set"))
    }
}

impl Guidance for CwGuidance {
    #[inline(always)]
    fn velocity<T: Truth>(
        &mut self,
        _truth: &T,
        _t_s: f64,
        rho_km: Vec3,
        aim_km: Vec3,
        dt_s: f64,
        leg: usize,
    ) -> Result<Vec3, Failure> {
        self.transfer(dt_s)
            .and_then(|t| t.departure_velocity(rho_km, aim_km))
            .map_err(failure(leg))
    }
}

/// Guidance by a linear model's state-transition matrix: v0 = Φrv⁻¹ (ρf − Φrr ρ0). A model whose
/// matrix depends on the transfer time alone keeps the last one; a time-varying one keeps each leg's,
/// for the next run of the same plan about the same orbit.
#[derive(Clone, Debug)]
pub struct LinearGuidance<M: LinearModel> {
    model: M,
    last: Option<(f64, HillStm)>,
    memo: M::Memo,
    /// Leg by leg: (start, span, the memo the matrix was computed from, the matrix, the memo after).
    /// A leg's matrix is reused only where all of these agree, so that it is the one this run would
    /// compute itself, bit for bit, whichever runs came before.
    legs: Vec<LegStm<M::Memo>>,
}

/// One leg's matrix as [`LinearGuidance`] keeps it.
type LegStm<Memo> = (f64, f64, Memo, HillStm, Memo);

impl<M: LinearModel> LinearGuidance<M> {
    /// Guidance by `model`.
    #[inline]
    pub fn new(model: M) -> Self {
        LinearGuidance {
            model,
            last: None,
            memo: M::Memo::default(),
            legs: Vec::new(),
        }
    }

    /// The model it guides by.
    #[inline]
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The matrix of leg `leg`, over [t0, t0 + dt], from the one kept where it fits.
    #[inline]
    fn leg_stm(&mut self, leg: usize, t0_s: f64, dt_s: f64) -> HillStm {
        if leg == 0 {
            // A run starts its anomalies afresh: its matrices depend on its own legs alone.
            self.memo = M::Memo::default();
        }
        if let Some(&(t, d, before, stm, after)) = self.legs.get(leg) {
            if t == t0_s && d == dt_s && before == self.memo {
                self.memo = after;
                return stm;
            }
        }
        let before = self.memo;
        let stm = self.model.stm_memo(t0_s, dt_s, &mut self.memo);
        if self.legs.len() <= leg {
            self.legs
                .resize(leg + 1, (f64::NAN, f64::NAN, before, stm, before));
        }
        self.legs[leg] = (t0_s, dt_s, before, stm, self.memo);
        stm
    }
}

impl<M: LinearModel> Guidance for LinearGuidance<M> {
    #[inline(always)]
    fn velocity<T: Truth>(
        &mut self,
        _truth: &T,
        t_s: f64,
        rho_km: Vec3,
        aim_km: Vec3,
        dt_s: f64,
        leg: usize,
    ) -> Result<Vec3, Failure> {
        let n = self.model.mean_motion_rad_s();
        let stm = if M::TIME_INVARIANT {
            match &self.last {
                Some((d, stm)) if *d == dt_s => stm,
                _ => &self.last.insert((dt_s, self.model.stm(t_s, dt_s))).1,
            }
        } else {
            &self.leg_stm(leg, t_s, dt_s)
        };
        linear::target_velocity(stm, n, dt_s, rho_km, aim_km).map_err(failure(leg))
    }
}

/// Exact guidance: each burn is aimed through the truth itself ([`Truth::exact_velocity`]: Lambert's
/// solution under two-body truth (by Kepler shooting near the target, by Lambert's solver farther
/// out), shooting under the numerical truths, the model's own solve in linear ones).
#[derive(Clone, Copy, Debug, Default)]
pub struct ExactGuidance;

impl Guidance for ExactGuidance {
    const READS_TRUTH: bool = true;
    #[inline]
    fn velocity<T: Truth>(
        &mut self,
        truth: &T,
        _t_s: f64,
        rho_km: Vec3,
        aim_km: Vec3,
        dt_s: f64,
        leg: usize,
    ) -> Result<Vec3, Failure> {
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return Err(failure(leg)(GuidanceError::BadTransferTime));
        }
        truth.exact_velocity(rho_km, aim_km, dt_s, leg)
    }
}
