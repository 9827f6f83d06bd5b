//! How a burn is aimed: the velocity a guidance model says reaches the burn's aim, from the
//! (navigated) relative state. CW ([`CwGuidance`]), any other linear model ([`LinearGuidance`]:
//! Schweighart–Sedwick, Yamanaka–Ankersen), or the truth itself ([`ExactGuidance`]).

use super::truth::{Failure, Truth};
use crate::physics::Vec3;
use crate::physics::cw::HillStm;
use crate::physics::cw::{CwTransfer, GuidanceError};
use crate::physics::linear::{self, LinearModel};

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
/// matrix depends on the transfer time alone keeps the last one.
#[derive(Clone, Debug)]
pub struct LinearGuidance<M: LinearModel> {
    model: M,
    last: Option<(f64, HillStm)>,
    memo: M::Memo,
}

impl<M: LinearModel> LinearGuidance<M> {
    /// Guidance by `model`.
    pub fn new(model: M) -> Self {
        LinearGuidance {
            model,
            last: None,
            memo: M::Memo::default(),
        }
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
            &self.model.stm_memo(t_s, dt_s, &mut self.memo)
        };
        linear::target_velocity(stm, n, dt_s, rho_km, aim_km).map_err(failure(leg))
    }
}

/// Exact guidance: each burn is aimed through the truth itself ([`Truth::exact_velocity`]: Lambert
/// under two-body truth, shooting under the numerical truths, the model's own solve in linear ones).
#[derive(Clone, Copy, Debug, Default)]
pub struct ExactGuidance;

impl Guidance for ExactGuidance {
    const READS_TRUTH: bool = true;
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
