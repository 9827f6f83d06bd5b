//! LinCov of a cell navigated by a filter (Geller 2006): the true dispersion δx and the filter's
//! estimation error e = x̂ − x (its six relative-state components and its two angle-bias states)
//! are carried together, with the total Δv's first-order deviation s:
//! z = [δx (6), e (8), s (1)].
//!
//! The truth (CW here, without process noise) and the filter (CW, matched) move both by Φ between
//! measurements; the biases' errors decay by e^(−dt/τ) and gain the truth's Gauss–Markov noise. A
//! measurement, linearized at the nominal, updates e to (I − K H) e + K v, with the gain K of the
//! filter's own covariance (which, with process noise, is not e's: LinCov follows the error the
//! filter makes, the filter the one it believes). A burn commands δΔv = G (δx + e_x) and executes
//! it with the Gates error ε: δx gains B (δΔv + ε); the filter, told the command, gains B δΔv, so
//! e loses B ε; s gains uᵀ (δΔv + ε).

// Matrix arithmetic reads best by its indices.
#![allow(clippy::needless_range_loop)]

use super::{CellCovariance, SingularPlan, nominal_burn, nominal_start};
use faer::Mat;
use rpod_physics::cw::HillStm;
use rpod_physics::maneuver::navigated::measurement_times;
use rpod_physics::maneuver::{NavSpec, Plan, Sigmas};
use rpod_physics::nav::{Ekf, STATES, stm_of, white_acceleration};
use rpod_physics::{HillState, Vec3};

/// The true dispersion's first index, the estimation error's, and the Δv deviation's.
const X: usize = 0;
const E: usize = 6;
const S: usize = E + STATES;
const N: usize = S + 1;

/// The augmented covariance: fixed-size, so that a cell of thousands of updates allocates nothing.
type Big = [[f64; N]; N];

/// `a p aᵀ` for an `R`×N map `a`.
fn sandwich<const R: usize>(a: &[[f64; N]; R], p: &Big) -> [[f64; R]; R] {
    let mut ap = [[0.0; N]; R];
    for i in 0..R {
        for k in 0..N {
            let aik = a[i][k];
            if aik != 0.0 {
                for j in 0..N {
                    ap[i][j] += aik * p[k][j];
                }
            }
        }
    }
    std::array::from_fn(|i| std::array::from_fn(|j| (0..N).map(|k| ap[i][k] * a[j][k]).sum()))
}

/// `p + k c kᵀ` for an N×3 map `k` (as its columns' transpose, 3×N) and a 3×3 `c`.
fn add_noise(p: &mut Big, kt: &[[f64; N]; 3], c: &[[f64; 3]; 3]) {
    for i in 0..N {
        for j in 0..N {
            let mut v = 0.0;
            for a in 0..3 {
                for b in 0..3 {
                    v += kt[a][i] * c[a][b] * kt[b][j];
                }
            }
            p[i][j] += v;
        }
    }
}

/// The covariance of `plan` flown with CW guidance in CW dynamics at mean motion `n`, with the
/// initial and execution errors of `s`, navigated by `nav`'s filter in CW dynamics.
pub fn propagate(
    plan: &Plan,
    n: f64,
    s: &Sigmas,
    nav: &NavSpec,
) -> std::result::Result<CellCovariance, SingularPlan> {
    let (sp, sv) = (s.initial_position_m * 1e-3, s.initial_velocity_mps * 1e-3);
    let sb = nav.angle_bias_rad;
    // The filter starts at the nominal: its error is minus the drawn initial error.
    let mut p = [[0.0; N]; N];
    let mut pf = [[0.0; STATES]; STATES];
    for i in 0..6 {
        let v = if i < 3 { sp * sp } else { sv * sv };
        p[X + i][X + i] = v;
        p[E + i][E + i] = v;
        p[X + i][E + i] = -v;
        p[E + i][X + i] = -v;
        pf[i][i] = v;
    }
    for i in 6..STATES {
        p[E + i][E + i] = sb * sb;
        pf[i][i] = sb * sb;
    }
    let mut fly = Flight {
        n,
        nav,
        p,
        filter: Ekf::new([0.0; STATES], pf),
        nominal: nominal_start(plan, n)?,
        t_s: 0.0,
    };
    let burns = plan.burn_count();
    let mut out = CellCovariance::new(burns);
    for (j, (t_s, aim)) in plan.schedule().enumerate() {
        if t_s > fly.t_s {
            for t in measurement_times(fly.t_s, t_s, nav.rate_s) {
                fly.advance(t);
                fly.measure();
            }
            fly.advance(t_s);
        }
        let p = &fly.p;
        if j + 1 == burns {
            out.set_miss(std::array::from_fn(|a| std::array::from_fn(|b| p[a][b])));
        }
        let trace = |i: usize| (0..3).map(|a| p[i + a][i + a]).sum::<f64>().max(0.0).sqrt();
        out.burn_nav_sigma_m.push(trace(E) * 1e3);
        out.burn_nav_velocity_sigma_mps.push(trace(E + 3) * 1e3);
        let own = (0..3).map(|a| fly.filter.p[a][a]).sum::<f64>();
        out.burn_filter_sigma_m.push(own.max(0.0).sqrt() * 1e3);

        let b = nominal_burn(n, j, aim, &mut fly.nominal)?;
        let u = b.u;
        let gates = s.gates_covariance(b.dv);
        // The command, G (δx + e_x), as a map of z; the burn's covariance G C Gᵀ + E.
        let gz: [[f64; N]; 3] = std::array::from_fn(|r| {
            std::array::from_fn(|c| match c {
                0..6 => b.g[(r, c)],
                c if (E..E + 6).contains(&c) => b.g[(r, c - E)],
                _ => 0.0,
            })
        });
        let mut cdv = sandwich(&gz, p);
        for a in 0..3 {
            for c in 0..3 {
                cdv[a][c] += gates[a][c];
            }
        }
        let ugz: [f64; N] = std::array::from_fn(|c| (0..3).map(|r| u[r] * gz[r][c]).sum());
        let m: Big = std::array::from_fn(|r| {
            std::array::from_fn(|c| {
                let id = f64::from(u8::from(r == c));
                match r {
                    3..6 => id + gz[r - 3][c],
                    S => id + ugz[c],
                    _ => id,
                }
            })
        });
        // How ε enters: δx's velocity gains it, e's loses it, s gains uᵀ ε.
        let kt: [[f64; N]; 3] = std::array::from_fn(|a| {
            std::array::from_fn(|r| match r {
                3..6 => f64::from(u8::from(r - 3 == a)),
                r if (E + 3..E + 6).contains(&r) => -f64::from(u8::from(r - E - 3 == a)),
                S => u[a],
                _ => 0.0,
            })
        });
        fly.p = sandwich(&m, &fly.p);
        add_noise(&mut fly.p, &kt, &gates);
        fly.filter.burn(b.dv, &gates);
        out.push_burn(&b, &Mat::from_fn(3, 3, |a, c| cdv[a][c]));
    }
    out.dv_total_sigma_mps = fly.p[S][S].max(0.0).sqrt() * 1e3;
    Ok(out)
}

/// The nominal flight, the augmented covariance and the filter, at `t_s`.
struct Flight<'a> {
    n: f64,
    nav: &'a NavSpec,
    p: Big,
    filter: Ekf,
    nominal: HillState,
    t_s: f64,
}

impl Flight<'_> {
    /// Moves everything on to `t_s`.
    fn advance(&mut self, t_s: f64) {
        let dt = t_s - self.t_s;
        if !(dt > 0.0) {
            return;
        }
        let phi = stm_of(&HillStm::new(self.n, dt));
        let (decay, bias_q) = if self.nav.angle_bias_rad > 0.0 {
            let d = (-dt / self.nav.bias_tau_s).exp();
            (d, self.nav.angle_bias_rad.powi(2) * (1.0 - d * d))
        } else {
            (1.0, 0.0)
        };
        let f: Big = std::array::from_fn(|r| {
            std::array::from_fn(|c| match (r, c) {
                (0..6, 0..6) => phi[r][c],
                (E..S, E..S) if r < E + 6 && c < E + 6 => phi[r - E][c - E],
                (E..S, E..S) => f64::from(u8::from(r == c)) * decay,
                (S, S) => 1.0,
                _ => 0.0,
            })
        });
        self.p = sandwich(&f, &self.p);
        for i in E + 6..S {
            self.p[i][i] += bias_q;
        }
        let q = white_acceleration(self.nav.process_noise_kmps2.powi(2), dt);
        self.filter.predict(&phi, &q, decay, bias_q);
        self.nominal = rpod_physics::cw::propagate(self.n, &self.nominal, dt);
        self.t_s = t_s;
    }

    /// A measurement at the nominal's position, where it is within the sensor's range.
    fn measure(&mut self) {
        let rho: Vec3 = self.nominal.rho_km;
        let range = rho.norm();
        if !(range <= self.nav.max_range_km) || !(range > 0.0) {
            return;
        }
        let Some(g) = self.filter.update_covariance(self.nav.sensor, rho) else {
            return;
        };
        // e ← (I − K H) e + K v.
        let t: Big = std::array::from_fn(|r| {
            std::array::from_fn(|c| {
                let id = f64::from(u8::from(r == c));
                if (E..S).contains(&r) && (E..S).contains(&c) {
                    id - (0..g.len)
                        .map(|b| g.k[r - E][b] * g.h[b][c - E])
                        .sum::<f64>()
                } else {
                    id
                }
            })
        });
        self.p = sandwich(&t, &self.p);
        for r in 0..STATES {
            for c in 0..STATES {
                self.p[E + r][E + c] += (0..g.len)
                    .map(|b| g.k[r][b] * g.r[b] * g.k[c][b])
                    .sum::<f64>();
            }
        }
    }
}
