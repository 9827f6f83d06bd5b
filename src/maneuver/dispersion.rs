//! Errors a real flight meets: initial offsets, navigation (knowledge) errors at every burn, and burn
//! execution errors after the Gates model (1963). Each kind draws from its own random stream, so that
//! changing one sigma leaves the others' draws, run by run, unchanged (common random numbers).

use crate::physics::{HillState, Vec3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// 1-sigma dispersions in the manifest's units (m, m/s, fraction, deg).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sigmas {
    pub initial_position_m: f64,
    pub initial_velocity_mps: f64,
    pub burn_magnitude: f64,
    pub burn_magnitude_fixed_mps: f64,
    pub burn_pointing_deg: f64,
    pub burn_pointing_fixed_mps: f64,
    pub nav_position_m: f64,
    pub nav_velocity_mps: f64,
}

impl Sigmas {
    pub fn any_initial(&self) -> bool {
        self.initial_position_m > 0.0 || self.initial_velocity_mps > 0.0
    }
    pub fn any_nav(&self) -> bool {
        self.nav_position_m > 0.0 || self.nav_velocity_mps > 0.0
    }
    pub fn any_execution(&self) -> bool {
        self.burn_magnitude > 0.0
            || self.burn_magnitude_fixed_mps > 0.0
            || self.burn_pointing_deg > 0.0
            || self.burn_pointing_fixed_mps > 0.0
    }
    pub fn any(&self) -> bool {
        self.any_initial() || self.any_nav() || self.any_execution()
    }
}

/// How errors enter a flight.
pub trait Perturb {
    /// The error added to the planned initial state.
    fn initial_error(&mut self) -> HillState;
    /// What guidance believes the relative state is.
    fn navigate(&mut self, truth: HillState) -> HillState;
    /// The velocity change a commanded burn really gives.
    fn execute(&mut self, commanded_kmps: Vec3) -> Vec3;
}

/// No errors at all.
#[derive(Clone, Copy, Debug)]
pub struct Nominal;

impl Perturb for Nominal {
    fn initial_error(&mut self) -> HillState {
        HillState::default()
    }
    fn navigate(&mut self, truth: HillState) -> HillState {
        truth
    }
    fn execute(&mut self, commanded_kmps: Vec3) -> Vec3 {
        commanded_kmps
    }
}

/// Drawn errors, with the tallies a dataset row records.
pub struct Dispersed<R: Rng> {
    // Internal units: km and km/s, radians.
    init_pos_km: f64,
    init_vel_kmps: f64,
    nav_pos_km: f64,
    nav_vel_kmps: f64,
    mag_prop: f64,
    mag_fixed_kmps: f64,
    point_prop_rad: f64,
    point_fixed_kmps: f64,
    exec: bool,
    rng_initial: R,
    rng_nav: R,
    rng_exec: R,
    pub drawn_initial: HillState,
    /// Sum over burns of |executed - commanded| (km/s).
    pub execution_error_kmps: f64,
    /// Sums over burns of the squared navigation errors (km^2, km^2/s^2).
    pub nav_pos_sq_km2: f64,
    pub nav_vel_sq_km2s2: f64,
    pub burns_seen: u32,
}

#[inline(always)]
fn normal3<R: Rng>(rng: &mut R, sigma: f64) -> Vec3 {
    let mut d = || -> f64 { StandardNormal.sample(rng) };
    let v = Vec3::new(d(), d(), d());
    v * sigma
}

impl<R: Rng> Dispersed<R> {
    pub fn new(s: &Sigmas, rng_initial: R, rng_nav: R, rng_exec: R) -> Self {
        Dispersed {
            init_pos_km: s.initial_position_m * 1e-3,
            init_vel_kmps: s.initial_velocity_mps * 1e-3,
            nav_pos_km: s.nav_position_m * 1e-3,
            nav_vel_kmps: s.nav_velocity_mps * 1e-3,
            mag_prop: s.burn_magnitude,
            mag_fixed_kmps: s.burn_magnitude_fixed_mps * 1e-3,
            point_prop_rad: s.burn_pointing_deg.to_radians(),
            point_fixed_kmps: s.burn_pointing_fixed_mps * 1e-3,
            exec: s.any_execution(),
            rng_initial,
            rng_nav,
            rng_exec,
            drawn_initial: HillState::default(),
            execution_error_kmps: 0.0,
            nav_pos_sq_km2: 0.0,
            nav_vel_sq_km2s2: 0.0,
            burns_seen: 0,
        }
    }
}

impl<R: Rng> Perturb for Dispersed<R> {
    fn initial_error(&mut self) -> HillState {
        // Position then velocity, always both, so the velocity draws do not depend on the position sigma.
        let p = normal3(&mut self.rng_initial, self.init_pos_km);
        let v = normal3(&mut self.rng_initial, self.init_vel_kmps);
        self.drawn_initial = HillState::new(p, v);
        self.drawn_initial
    }

    #[inline(always)]
    fn navigate(&mut self, truth: HillState) -> HillState {
        self.burns_seen += 1;
        if self.nav_pos_km == 0.0 && self.nav_vel_kmps == 0.0 {
            return truth;
        }
        let dp = normal3(&mut self.rng_nav, self.nav_pos_km);
        let dv = normal3(&mut self.rng_nav, self.nav_vel_kmps);
        self.nav_pos_sq_km2 += dp.norm2();
        self.nav_vel_sq_km2s2 += dv.norm2();
        HillState::new(truth.rho_km + dp, truth.rhodot_kmps + dv)
    }

    #[inline(always)]
    fn execute(&mut self, commanded_kmps: Vec3) -> Vec3 {
        if !self.exec {
            return commanded_kmps;
        }
        // Gates: sigma_along along the burn, sigma_perp on each perpendicular axis. The projections of
        // one isotropic standard normal give all three independent components without building a basis.
        let z = normal3(&mut self.rng_exec, 1.0);
        let mag = commanded_kmps.norm();
        let (a, b) = (self.mag_prop * mag, self.point_prop_rad * mag);
        let s_along = (self.mag_fixed_kmps * self.mag_fixed_kmps + a * a).sqrt();
        let s_perp = (self.point_fixed_kmps * self.point_fixed_kmps + b * b).sqrt();
        let u = if mag > 0.0 {
            commanded_kmps / mag
        } else {
            Vec3::new(1.0, 0.0, 0.0)
        };
        let along = z.dot(u);
        let err = u * (along * s_along) + (z - u * along) * s_perp;
        self.execution_error_kmps += err.norm();
        commanded_kmps + err
    }
}

/// One burn as a [`Log`] saw it (Hill axes, km and km/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BurnLog {
    pub truth: HillState,
    pub estimate: HillState,
    pub commanded_kmps: Vec3,
    pub executed_kmps: Vec3,
}

/// Wraps a [`Perturb`] and records every burn's draws: what `rpod replay` prints.
pub struct Log<P: Perturb> {
    pub inner: P,
    pub burns: Vec<BurnLog>,
    pub initial_error: HillState,
}

impl<P: Perturb> Log<P> {
    pub fn new(inner: P) -> Self {
        Log {
            inner,
            burns: Vec::new(),
            initial_error: HillState::default(),
        }
    }
}

impl<P: Perturb> Perturb for Log<P> {
    fn initial_error(&mut self) -> HillState {
        self.initial_error = self.inner.initial_error();
        self.initial_error
    }
    fn navigate(&mut self, truth: HillState) -> HillState {
        let estimate = self.inner.navigate(truth);
        self.burns.push(BurnLog {
            truth,
            estimate,
            ..Default::default()
        });
        estimate
    }
    fn execute(&mut self, commanded_kmps: Vec3) -> Vec3 {
        let executed = self.inner.execute(commanded_kmps);
        if let Some(b) = self.burns.last_mut() {
            b.commanded_kmps = commanded_kmps;
            b.executed_kmps = executed;
        }
        executed
    }
}
