//! Numerical integration: Dormand–Prince 8(5,3) with step-size control (Hairer's DOP853 tableau),
//! for any first-order system of fixed dimension. Used to cross-check the analytic propagators and
//! built so that perturbed force models (J2 here; drag later) plug in as another [`Dynamics`].

#![allow(clippy::excessive_precision)] // the tableau keeps its published digits

use super::consts::{J2_EARTH, R_EARTH_KM};

/// A first-order system y' = f(t, y).
pub trait Dynamics<const N: usize> {
    /// The rate y' at (t, y).
    fn rate(&self, t: f64, y: &[f64; N]) -> [f64; N];
    /// The sizes each component's error is measured against (its own magnitude; a system of
    /// vectors may give each component its vector's length, so that a component crossing zero does
    /// not shrink the steps).
    #[inline(always)]
    fn magnitudes(&self, y: &[f64; N]) -> [f64; N] {
        y.map(f64::abs)
    }
    /// The longest step that may start at (t, y): where the rate changes faster than any stage
    /// would see (the Earth's penumbra), steps that resolve it. No limit by default.
    #[inline(always)]
    fn max_step(&self, _t: f64, _y: &[f64; N]) -> f64 {
        f64::INFINITY
    }
}

/// Why an integration failed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum OdeError {
    /// More steps than `max_steps`.
    #[error("integrator exceeded its step budget")]
    StepBudgetExceeded,
    /// The step size underflowed.
    #[error("integrator step size underflow")]
    StepTooSmall,
    /// The state became non-finite.
    #[error("integrator produced a non-finite state")]
    NonFinite,
    /// The observer stopped it.
    #[error("integration stopped by its observer")]
    Stopped,
}

/// An accepted step, as an observer sees it: where it ended, and its stages.
#[derive(Clone, Copy, Debug)]
pub struct Accepted<'a, const N: usize> {
    /// The time the step ended at.
    pub t: f64,
    /// The state there.
    pub y: &'a [f64; N],
    /// The step (signed).
    pub h: f64,
    /// The twelve stages' states (the first is the step's start).
    pub stages: &'a [[f64; N]; 12],
    /// The rates at the stages.
    pub rates: &'a [[f64; N]; 12],
}

/// The Dormand–Prince 8(5,3) tableau: nodes, stage coefficients, weights and the two error
/// estimators, for code that steps a system beside one this integrator stepped (sharing its steps).
pub struct Tableau;

impl Tableau {
    /// The nodes c.
    pub const C: [f64; 12] = C;
    /// The stage coefficients a.
    pub const A: [[f64; 12]; 12] = A;
    /// The eighth-order weights b.
    pub const B: [f64; 12] = B;
    /// The fifth-order error estimator.
    pub const E5: [f64; 12] = E5;
    /// The third-order error estimator.
    pub const E3: [f64; 12] = E3;
}

/// Dormand–Prince 8(5,3) with step-size control.
#[derive(Clone, Copy, Debug)]
pub struct Dop853 {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// The step budget.
    pub max_steps: usize,
}

/// The end of an integration.
#[derive(Clone, Copy, Debug)]
pub struct Integration<const N: usize> {
    /// The final state.
    pub y: [f64; N],
    /// Steps accepted.
    pub accepted: usize,
    /// Steps rejected.
    pub rejected: usize,
    /// The step size the controller proposed after the last accepted step (before any clipping
    /// to the end): where a following integration of the same system may start.
    pub next_step: f64,
}

impl Default for Dop853 {
    #[inline]
    fn default() -> Self {
        Dop853 {
            rtol: 1e-12,
            atol: 1e-12,
            max_steps: 1_000_000,
        }
    }
}

const C: [f64; 12] = [
    0.0,
    0.526001519587677318785587544488e-01,
    0.789002279381515978178381316732e-01,
    0.118350341907227396726757197510,
    0.281649658092772603273242802490,
    0.333333333333333333333333333333,
    0.25,
    0.307692307692307692307692307692,
    0.651282051282051282051282051282,
    0.6,
    0.857142857142857142857142857142,
    1.0,
];

#[rustfmt::skip]
const A: [[f64; 12]; 12] = [
    [0.0; 12],
    [5.26001519587677318785587544488e-2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [1.97250569845378994544595329183e-2, 5.91751709536136983633785987549e-2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [2.95875854768068491816892993775e-2, 0.0, 8.87627564304205475450678981324e-2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [2.41365134159266685502369798665e-1, 0.0, -8.84549479328286085344864962717e-1, 9.24834003261792003115737966543e-1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.7037037037037037037037037037e-2, 0.0, 0.0, 1.70828608729473871279604482173e-1, 1.25467687566822425016691814123e-1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.7109375e-2, 0.0, 0.0, 1.70252211019544039314978060272e-1, 6.02165389804559606850219397283e-2, -1.7578125e-2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.70920001185047927108779319836e-2, 0.0, 0.0, 1.70383925712239993810214054705e-1, 1.07262030446373284651809199168e-1, -1.53194377486244017527936158236e-2, 8.27378916381402288758473766002e-3, 0.0, 0.0, 0.0, 0.0, 0.0],
    [6.24110958716075717114429577812e-1, 0.0, 0.0, -3.36089262944694129406857109825, -8.68219346841726006818189891453e-1, 2.75920996994467083049415600797e1, 2.01540675504778934086186788979e1, -4.34898841810699588477366255144e1, 0.0, 0.0, 0.0, 0.0],
    [4.77662536438264365890433908527e-1, 0.0, 0.0, -2.48811461997166764192642586468, -5.90290826836842996371446475743e-1, 2.12300514481811942347288949897e1, 1.52792336328824235832596922938e1, -3.32882109689848629194453265587e1, -2.03312017085086261358222928593e-2, 0.0, 0.0, 0.0],
    [-9.3714243008598732571704021658e-1, 0.0, 0.0, 5.18637242884406370830023853209, 1.09143734899672957818500254654, -8.14978701074692612513997267357, -1.85200656599969598641566180701e1, 2.27394870993505042818970056734e1, 2.49360555267965238987089396762, -3.0467644718982195003823669022, 0.0, 0.0],
    [2.27331014751653820792359768449, 0.0, 0.0, -1.05344954667372501984066689879e1, -2.00087205822486249909675718444, -1.79589318631187989172765950534e1, 2.79488845294199600508499808837e1, -2.85899827713502369474065508674, -8.87285693353062954433549289258, 1.23605671757943030647266201528e1, 6.43392746015763530355970484046e-1, 0.0],
];

/// Eighth-order weights (the tableau's thirteenth row).
#[rustfmt::skip]
const B: [f64; 12] = [
    5.42937341165687622380535766363e-2, 0.0, 0.0, 0.0, 0.0, 4.45031289275240888144113950566,
    1.89151789931450038304281599044, -5.8012039600105847814672114227, 3.1116436695781989440891606237e-1,
    -1.52160949662516078556178806805e-1, 2.01365400804030348374776537501e-1, 4.47106157277725905176885569043e-2,
];

/// Third-order error estimator: B minus the third-order weights.
const E3: [f64; 12] = {
    let mut e = B;
    e[0] -= 0.244094488188976377952755905512;
    e[8] -= 0.733846688281611857341361741547;
    e[11] -= 0.220588235294117647058823529412e-1;
    e
};

/// Fifth-order error estimator.
#[rustfmt::skip]
const E5: [f64; 12] = [
    0.1312004499419488073250102996e-1, 0.0, 0.0, 0.0, 0.0, -0.1225156446376204440720569753e1,
    -0.4957589496572501915214079952, 0.1664377182454986536961530415e1, -0.3503288487499736816886487290,
    0.3341791187130174790297318841, 0.8192320648511571246570742613e-1, -0.2235530786388629525884427845e-1,
];

/// x^(−1/8), by three square roots (a fraction of `powf`'s cost; the step controller needs no more).
#[inline(always)]
pub(crate) fn inv_eighth_root(x: f64) -> f64 {
    1.0 / x.sqrt().sqrt().sqrt()
}

/// The stages the weights and error estimators use (B, E5 and E3 are zero at 1 … 4).
pub(crate) const WEIGHT_TERMS: [usize; 8] = [0, 5, 6, 7, 8, 9, 10, 11];

impl Dop853 {
    /// The integrator at these tolerances.
    #[inline]
    pub fn new(rtol: f64, atol: f64) -> Self {
        Dop853 {
            rtol,
            atol,
            ..Default::default()
        }
    }

    /// Integrates from (t0, y0) to t1 (either direction) and returns the state at t1.
    #[inline]
    pub fn integrate<const N: usize, D: Dynamics<N>>(
        &self,
        f: &D,
        t0: f64,
        y0: [f64; N],
        t1: f64,
    ) -> Result<Integration<N>, OdeError> {
        self.integrate_observed(f, t0, y0, t1, None, |_| true)
    }

    /// [`Dop853::integrate`] from a first step of `first_step` (Hairer's estimate where `None`: a
    /// following leg of the same system starts from the last one's [`Integration::next_step`]),
    /// showing every accepted step to `observe`, which stops the integration (with
    /// [`OdeError::Stopped`]) by returning false.
    #[inline(always)]
    pub fn integrate_observed<const N: usize, D: Dynamics<N>>(
        &self,
        f: &D,
        t0: f64,
        y0: [f64; N],
        t1: f64,
        first_step: Option<f64>,
        mut observe: impl FnMut(&Accepted<'_, N>) -> bool,
    ) -> Result<Integration<N>, OdeError> {
        let dir = if t1 >= t0 { 1.0 } else { -1.0 };
        let span = (t1 - t0).abs();
        let mut out = Integration {
            y: y0,
            accepted: 0,
            rejected: 0,
            next_step: 0.0,
        };
        if span == 0.0 {
            return Ok(out);
        }
        let mut t = t0;
        let mut y = y0;
        let mut k0 = f.rate(t, &y);
        let mut h = match first_step {
            Some(h) if h > 0.0 => h,
            _ => self.initial_step_of(f, t, &y, &k0, dir),
        }
        .min(span);
        let mut k = [[0.0; N]; 12];
        let mut stages = [[0.0; N]; 12];
        loop {
            if out.accepted + out.rejected >= self.max_steps {
                return Err(OdeError::StepBudgetExceeded);
            }
            let remaining = (t1 - t).abs();
            // The controller's step, taken up again after a step the system's cap shortened (an
            // edge of the Earth's shadow, say): past the cap's cause it holds as it did before.
            let wanted = h;
            let cap = f.max_step(t, &y);
            if h > cap {
                h = cap;
            }
            let capped = h < wanted;
            // A step within a hair of the end goes to the end: it leaves no sliver of a step behind.
            let last = h >= remaining * (1.0 - 1e-9);
            if last {
                h = remaining;
            }
            if h < 1e-14 * t.abs().max(span) {
                return Err(OdeError::StepTooSmall);
            }
            let hs = h * dir;
            k[0] = k0;
            stages[0] = y;
            // Stage by stage, each earlier stage's rates added across the whole state at once (a
            // loop over the components, which the compiler vectorizes).
            for s in 1..12 {
                let mut ys = y;
                for j in 0..s {
                    let a = hs * A[s][j];
                    if a != 0.0 {
                        for (v, kj) in ys.iter_mut().zip(&k[j]) {
                            *v += a * kj;
                        }
                    }
                }
                k[s] = f.rate(t + C[s] * hs, &ys);
                stages[s] = ys;
            }
            let mut y_new = y;
            let (mut d5, mut d3) = ([0.0; N], [0.0; N]);
            for j in WEIGHT_TERMS {
                let (b, e5, e3) = (hs * B[j], E5[j], E3[j]);
                for i in 0..N {
                    y_new[i] += b * k[j][i];
                    d5[i] += e5 * k[j][i];
                    d3[i] += e3 * k[j][i];
                }
            }
            let (size0, size1) = (f.magnitudes(&y), f.magnitudes(&y_new));
            let (mut e5n, mut e3n) = (0.0, 0.0);
            for i in 0..N {
                let scale = self.atol + self.rtol * size0[i].max(size1[i]);
                e5n += (d5[i] / scale).powi(2);
                e3n += (d3[i] / scale).powi(2);
            }
            if !y_new.iter().all(|v| v.is_finite()) {
                return Err(OdeError::NonFinite);
            }
            let denom = e5n + 0.01 * e3n;
            let err = if denom > 0.0 {
                h * e5n / (denom * N as f64).sqrt()
            } else {
                0.0
            };
            if err <= 1.0 {
                let factor = if err == 0.0 {
                    10.0
                } else {
                    (0.9 * inv_eighth_root(err)).min(10.0)
                };
                // After a last step clipped to the end, the step the controller had proposed.
                out.next_step = if last || capped {
                    wanted.max(h * factor)
                } else {
                    h * factor
                };
                t = if last { t1 } else { t + hs };
                y = y_new;
                out.accepted += 1;
                let step = Accepted {
                    t,
                    y: &y,
                    h: hs,
                    stages: &stages,
                    rates: &k,
                };
                if !observe(&step) {
                    return Err(OdeError::Stopped);
                }
                k0 = f.rate(t, &y);
                if last {
                    out.y = y;
                    return Ok(out);
                }
                h = out.next_step;
            } else {
                out.rejected += 1;
                h *= (0.9 * inv_eighth_root(err)).max(0.2);
            }
        }
    }

    /// Hairer's starting step: a step whose explicit-Euler error is about the tolerance.
    #[inline]
    pub(crate) fn initial_step_of<const N: usize, D: Dynamics<N>>(
        &self,
        f: &D,
        t: f64,
        y: &[f64; N],
        f0: &[f64; N],
        dir: f64,
    ) -> f64 {
        let scale = |i: usize| self.atol + self.rtol * y[i].abs();
        let rms = |v: &dyn Fn(usize) -> f64| {
            ((0..N).map(|i| v(i).powi(2)).sum::<f64>() / N as f64).sqrt()
        };
        let d0 = rms(&|i| y[i] / scale(i));
        let d1 = rms(&|i| f0[i] / scale(i));
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let mut y1 = *y;
        for i in 0..N {
            y1[i] += dir * h0 * f0[i];
        }
        let f1 = f.rate(t + dir * h0, &y1);
        let d2 = rms(&|i| (f1[i] - f0[i]) / scale(i)) / h0;
        let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(1.0 / 8.0)
        };
        (100.0 * h0).min(h1)
    }
}

/// Gravity of a point mass, optionally with the J2 zonal term of an oblate Earth.
#[derive(Clone, Copy, Debug)]
pub struct Gravity {
    /// Gravitational parameter (km³/s²).
    pub mu: f64,
    /// (J2, equatorial radius km), when the oblateness is modelled.
    pub j2: Option<(f64, f64)>,
}

impl Gravity {
    /// Point-mass gravity.
    #[inline]
    pub fn point_mass(mu: f64) -> Self {
        Gravity { mu, j2: None }
    }
    /// Point mass and the Earth's J2.
    #[inline]
    pub fn earth_j2(mu: f64) -> Self {
        Gravity {
            mu,
            j2: Some((J2_EARTH, R_EARTH_KM)),
        }
    }
}

impl Dynamics<6> for Gravity {
    #[inline]
    fn rate(&self, _t: f64, y: &[f64; 6]) -> [f64; 6] {
        let (x, yy, z) = (y[0], y[1], y[2]);
        let r2 = x * x + yy * yy + z * z;
        let r = r2.sqrt();
        let k = -self.mu / (r2 * r);
        let (mut ax, mut ay, mut az) = (k * x, k * yy, k * z);
        if let Some((j2, re)) = self.j2 {
            let q = -1.5 * j2 * self.mu * re * re / (r2 * r2 * r);
            let w = 5.0 * z * z / r2;
            ax += q * x * (1.0 - w);
            ay += q * yy * (1.0 - w);
            az += q * z * (3.0 - w);
        }
        [y[3], y[4], y[5], ax, ay, az]
    }
}

/// The Clohessy–Wiltshire equations as a first-order system: x'' = 3n²x + 2n y', y'' = -2n x', z'' = -n² z.
#[derive(Clone, Copy, Debug)]
pub struct CwDynamics {
    /// The target's mean motion.
    pub n_rad_s: f64,
}

impl Dynamics<6> for CwDynamics {
    #[inline]
    fn rate(&self, _t: f64, y: &[f64; 6]) -> [f64; 6] {
        let n = self.n_rad_s;
        [
            y[3],
            y[4],
            y[5],
            3.0 * n * n * y[0] + 2.0 * n * y[4],
            -2.0 * n * y[3],
            -n * n * y[2],
        ]
    }
}
