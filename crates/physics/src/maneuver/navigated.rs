//! Navigation in the loop: a sensor measures the truth every `rate_s` seconds along each coast and an
//! extended Kalman filter ([`crate::nav::Ekf`]) in the guidance model's linear dynamics
//! ([`FilterDynamics`]) estimates the relative state, told each
//! commanded burn with Gates' execution covariance; every burn is aimed from its estimate. This
//! replaces the white navigation errors of [`super::Dispersed`]; the initial and execution errors are
//! its, drawn from the same streams.

use super::dispersion::{Dispersed, Perturb, Sigmas};
use super::watch::Motion;
use crate::cw::HillStm;
use crate::linear::{Cw, LinearModel, Ss, Ya};
use crate::nav::{Ekf, Measured, STATES, Sensor, stm_of, white_acceleration};
use crate::{HillState, Vec3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// A 6×6 block: a transition or a process noise.
type Block6 = [[f64; 6]; 6];

/// The linear dynamics the filter propagates its estimate and covariance with: the guidance model's
/// own (CW's for guidance by the truth), so that the filter's model mismatch is part of the study.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilterDynamics {
    /// Clohessy–Wiltshire.
    Cw(Cw),
    /// Schweighart–Sedwick.
    Ss(Ss),
    /// Yamanaka–Ankersen (time-varying: its matrix depends on the interval's start).
    Ya(Ya),
}

impl FilterDynamics {
    /// The transition from `t0_s` over `dt_s`, `memo` carrying YA's anomaly from one to the next.
    #[inline]
    pub fn stm(&self, t0_s: f64, dt_s: f64, memo: &mut Option<(f64, f64)>) -> HillStm {
        match self {
            FilterDynamics::Cw(m) => m.stm(t0_s, dt_s),
            FilterDynamics::Ss(m) => m.stm(t0_s, dt_s),
            FilterDynamics::Ya(m) => m.stm_memo(t0_s, dt_s, memo),
        }
    }

    /// Whether the transition depends on the interval's length alone (then it is kept).
    #[inline]
    pub fn time_invariant(&self) -> bool {
        !matches!(self, FilterDynamics::Ya(_))
    }
}

/// The measurement times of a filter at `t_filter_s` along a coast that ends at `t1_s`: the grid
/// points k·rate_s after the filter's time, up to and with the coast's end.
pub fn measurement_times(t_filter_s: f64, t1_s: f64, rate_s: f64) -> impl Iterator<Item = f64> {
    let k0 = (t_filter_s / rate_s).floor() + 1.0;
    (0u64..)
        .map(move |i| (k0 + i as f64) * rate_s)
        .take_while(move |t| *t <= t1_s)
        .filter(move |t| *t > t_filter_s)
}

/// A run's sensor and filter, in the crate's units (km, s, rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavSpec {
    /// What is measured, and how well.
    pub sensor: Sensor,
    /// One measurement every this many seconds, on the grid k·rate_s of the flight's clock.
    pub rate_s: f64,
    /// The angles' Gauss–Markov bias, 1σ (rad; 0: none).
    pub angle_bias_rad: f64,
    /// Its correlation time (s).
    pub bias_tau_s: f64,
    /// The filter's white acceleration noise, the square root of its spectral density (km/s²/√Hz).
    pub process_noise_kmps2: f64,
    /// No measurement beyond this range (km).
    pub max_range_km: f64,
}

/// What a filtered flight tallies for its row.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NavTally {
    /// Measurements taken.
    pub measurements: u32,
    /// Sum of the NEES after each measurement, and how many there are.
    pub nees_sum: f64,
    /// How many NEES values the sum holds.
    pub nees_count: u32,
    /// Sums over burns of the estimate's squared position (km²) and velocity (km²/s²) errors.
    pub pos_sq_km2: f64,
    /// See `pos_sq_km2`.
    pub vel_sq_km2s2: f64,
    /// Burns seen.
    pub burns: u32,
}

/// One burn's estimate error and the filter's 1σ there, per Hill axis (km, km/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BurnEstimate {
    /// Estimate less truth, position.
    pub error_km: Vec3,
    /// Estimate less truth, velocity.
    pub error_kmps: Vec3,
    /// The filter's position σ per axis.
    pub sigma_km: Vec3,
    /// The filter's velocity σ per axis.
    pub sigma_kmps: Vec3,
}

/// Errors drawn as [`Dispersed`] draws them, and navigation by a filter.
pub struct Filtered<R: Rng> {
    errors: Dispersed<R>,
    sigmas: Sigmas,
    spec: NavSpec,
    dynamics: FilterDynamics,
    /// YA's anomaly where its last transition ended.
    memo: Option<(f64, f64)>,
    rng: R,
    /// Draws the truth's angle biases.
    rng_bias: R,
    ekf: Option<Ekf>,
    t_s: f64,
    /// The truth's angle biases and when they were last moved on.
    bias: [f64; 2],
    bias_t_s: f64,
    initial: HillState,
    /// The transition and process noise over one measurement interval, kept.
    step: Option<(f64, Block6, Block6)>,
    /// What the row records.
    pub tally: NavTally,
    /// Each burn's estimate, where kept.
    pub burns: Option<Vec<BurnEstimate>>,
}

impl<R: Rng + Clone> Filtered<R> {
    /// The errors of `sigmas` (their white navigation errors unused) and the navigation of `spec`,
    /// its filter in `dynamics`; `rng_nav` draws the measurements' noise, `rng_bias` the sensor's
    /// angle biases.
    pub fn new(
        sigmas: &Sigmas,
        spec: NavSpec,
        dynamics: FilterDynamics,
        rng_initial: R,
        rng_nav: R,
        rng_bias: R,
        rng_exec: R,
    ) -> Self {
        let errors = Sigmas {
            nav_position_m: 0.0,
            nav_velocity_mps: 0.0,
            ..*sigmas
        };
        Filtered {
            errors: Dispersed::new(&errors, rng_initial, rng_nav.clone(), rng_exec),
            sigmas: *sigmas,
            spec,
            dynamics,
            memo: None,
            rng: rng_nav,
            rng_bias,
            ekf: None,
            t_s: 0.0,
            bias: [0.0; 2],
            bias_t_s: 0.0,
            initial: HillState::default(),
            step: None,
            tally: NavTally::default(),
            burns: None,
        }
    }

    /// Keeps each burn's estimate.
    pub fn keeping_burns(mut self) -> Self {
        self.burns = Some(Vec::new());
        self
    }

    /// The initial state error drawn (km, km/s).
    pub fn drawn_initial(&self) -> HillState {
        self.initial
    }

    /// Execution's errors: the sum of |executed − commanded| (km/s).
    pub fn execution_error_kmps(&self) -> f64 {
        self.errors.execution_error_kmps()
    }

    fn bias_normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng_bias)
    }

    /// The filter, started at `truth` (the flight's start) less the drawn initial error, with the
    /// initial error's covariance, and the truth's biases drawn.
    fn started(&mut self, truth: &HillState, t_s: f64) -> &mut Ekf {
        if self.ekf.is_none() {
            let est = HillState::new(
                truth.rho_km - self.initial.rho_km,
                truth.rhodot_kmps - self.initial.rhodot_kmps,
            );
            let (sp, sv) = (
                self.sigmas.initial_position_m * 1e-3,
                self.sigmas.initial_velocity_mps * 1e-3,
            );
            let sb = self.spec.angle_bias_rad;
            let mut p = [[0.0; STATES]; STATES];
            for i in 0..3 {
                p[i][i] = sp * sp;
                p[i + 3][i + 3] = sv * sv;
            }
            p[6][6] = sb * sb;
            p[7][7] = sb * sb;
            let (r, v) = (est.rho_km, est.rhodot_kmps);
            self.ekf = Some(Ekf::new([r.x, r.y, r.z, v.x, v.y, v.z, 0.0, 0.0], p));
            self.t_s = t_s;
            self.bias_t_s = t_s;
            if sb > 0.0 {
                self.bias = [sb * self.bias_normal(), sb * self.bias_normal()];
            }
        }
        self.ekf.as_mut().expect("started above")
    }

    /// The filter moved on to `t_s`.
    fn predict_to(&mut self, t_s: f64) {
        let dt = t_s - self.t_s;
        if !(dt > 0.0) {
            return;
        }
        let (phi, q) = match self.step {
            Some((d, phi, q)) if d == dt => (phi, q),
            _ => {
                let phi = stm_of(&self.dynamics.stm(self.t_s, dt, &mut self.memo));
                let qd = self.spec.process_noise_kmps2.powi(2);
                let q = white_acceleration(qd, dt);
                if self.dynamics.time_invariant()
                    && (dt - self.spec.rate_s).abs() <= 1e-9 * self.spec.rate_s
                {
                    self.step = Some((dt, phi, q));
                }
                (phi, q)
            }
        };
        let (decay, bias_q) = self.bias_step(dt);
        if let Some(f) = self.ekf.as_mut() {
            f.predict(&phi, &q, decay, bias_q);
        }
        self.t_s = t_s;
    }

    /// A first-order Gauss–Markov bias over `dt`: its decay and the variance it gains.
    fn bias_step(&self, dt: f64) -> (f64, f64) {
        let sb = self.spec.angle_bias_rad;
        if !(sb > 0.0) {
            return (1.0, 0.0);
        }
        let decay = (-dt / self.spec.bias_tau_s).exp();
        (decay, sb * sb * (1.0 - decay * decay))
    }

    /// A measurement of the truth `s` at `t_s`, and the filter's update with it.
    fn measure(&mut self, t_s: f64, s: &HillState) {
        let range = s.rho_km.norm();
        if !(range <= self.spec.max_range_km) || !(range > 0.0) {
            return;
        }
        let (decay, var) = self.bias_step(t_s - self.bias_t_s);
        if var > 0.0 {
            let (w0, w1) = (self.bias_normal(), self.bias_normal());
            self.bias = [
                self.bias[0] * decay + var.sqrt() * w0,
                self.bias[1] * decay + var.sqrt() * w1,
            ];
        }
        self.bias_t_s = t_s;
        let sensor = self.spec.sensor;
        let mut z: Measured = sensor.measure(s.rho_km, self.bias);
        let sig = sensor.sigmas(range);
        for (v, s) in z.values.iter_mut().zip(sig).take(z.len) {
            let w: f64 = StandardNormal.sample(&mut self.rng);
            *v += s * w;
        }
        let Some(f) = self.ekf.as_mut() else {
            return;
        };
        if f.update(sensor, &z).is_some() {
            self.tally.measurements += 1;
            if let Some(nees) = f.nees(s.rho_km, s.rhodot_kmps) {
                self.tally.nees_sum += nees;
                self.tally.nees_count += 1;
            }
        }
    }
}

impl<R: Rng + Clone> Perturb for Filtered<R> {
    const MEASURES: bool = true;

    fn initial_error(&mut self) -> HillState {
        self.initial = self.errors.initial_error();
        self.initial
    }

    fn coast(&mut self, motion: &dyn Motion) {
        let (t0, t1) = motion.span();
        if self.ekf.is_none() {
            self.started(&motion.at(t0), t0);
        }
        for t in measurement_times(self.t_s, t1, self.spec.rate_s) {
            self.predict_to(t);
            self.measure(t, &motion.at(t));
        }
        self.predict_to(t1);
    }

    fn navigate(&mut self, truth: HillState) -> HillState {
        let t = self.t_s;
        let f = *self.started(&truth, t);
        let (r, v) = (f.position_km(), f.velocity_kmps());
        let (er, ev) = (r - truth.rho_km, v - truth.rhodot_kmps);
        self.tally.pos_sq_km2 += er.norm2();
        self.tally.vel_sq_km2s2 += ev.norm2();
        self.tally.burns += 1;
        if let Some(b) = self.burns.as_mut() {
            let sd = |i: usize| f.p[i][i].max(0.0).sqrt();
            b.push(BurnEstimate {
                error_km: er,
                error_kmps: ev,
                sigma_km: Vec3::new(sd(0), sd(1), sd(2)),
                sigma_kmps: Vec3::new(sd(3), sd(4), sd(5)),
            });
        }
        HillState::new(r, v)
    }

    fn execute(&mut self, commanded_kmps: Vec3) -> Vec3 {
        let cov = self.sigmas.gates_covariance(commanded_kmps);
        if let Some(f) = self.ekf.as_mut() {
            f.burn(commanded_kmps, &cov);
        }
        self.errors.execute(commanded_kmps)
    }
}
