//! The world beyond two-body: zonal gravity against its potential, conservation laws, the node's
//! secular drift, drag's decay against the small-decay formula and its work, the numerical pair
//! against Kepler, and the relative motion of an NMC under J2 against independent values
//! (docs/reference-cases.md, "Cases kept for the models to come").

use crate::common::*;
use rpod_physics::consts::{J2_EARTH, MU_EARTH_KM3_S2 as MU, OMEGA_EARTH_RAD_S, R_EARTH_KM};
use rpod_physics::forces::{Body, Drag, ForceModel, ForceTerm, GravityModel, density_kg_m3};
use rpod_physics::maneuver::{Perturbed, Truth};
use rpod_physics::ode::{Dop853, Dynamics};
use rpod_physics::pair::{Pair, PairState};
use rpod_physics::{HillState, InertialState, Vec3, kepler};
use std::f64::consts::{PI, TAU};

/// Complex numbers, for complex-step derivatives of a potential.
#[derive(Clone, Copy, Debug)]
pub(crate) struct C(pub(crate) f64, pub(crate) f64);

impl C {
    pub(crate) fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    pub(crate) fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    pub(crate) fn scale(self, k: f64) -> C {
        C(self.0 * k, self.1 * k)
    }
    pub(crate) fn div(self, o: C) -> C {
        let d = o.0 * o.0 + o.1 * o.1;
        C(
            (self.0 * o.0 + self.1 * o.1) / d,
            (self.1 * o.0 - self.0 * o.1) / d,
        )
    }
    pub(crate) fn sqrt(self) -> C {
        let m = (self.0 * self.0 + self.1 * self.1).sqrt();
        let re = ((m + self.0) / 2.0).sqrt();
        C(re, self.1 / (2.0 * re))
    }
    pub(crate) fn powi(self, k: u32) -> C {
        (0..k).fold(C(1.0, 0.0), |a, _| a.mul(self))
    }
}

/// The potential of docs/conventions.md, V = (μ / r) [1 − Σ J_k (R / r)^k P_k(z / r)], with the
/// Legendre polynomials written out, for J2 alone (`degree` 2) or J2 … J6.
fn potential(x: [C; 3], degree: usize) -> C {
    const J: [f64; 7] = [
        0.0,
        0.0,
        1.082_626_68e-3,
        -2.532_656_49e-6,
        -1.619_621_59e-6,
        -2.272_960_83e-7,
        5.406_812_39e-7,
    ];
    let r = x[0]
        .mul(x[0])
        .add(x[1].mul(x[1]))
        .add(x[2].mul(x[2]))
        .sqrt();
    let s = x[2].div(r);
    let p = |k: usize| -> C {
        let c = |a: &[f64]| {
            a.iter().enumerate().fold(C(0.0, 0.0), |acc, (i, v)| {
                acc.add(s.powi(i as u32).scale(*v))
            })
        };
        match k {
            2 => c(&[-0.5, 0.0, 1.5]),
            3 => c(&[0.0, -1.5, 0.0, 2.5]),
            4 => c(&[3.0 / 8.0, 0.0, -30.0 / 8.0, 0.0, 35.0 / 8.0]),
            5 => c(&[0.0, 15.0 / 8.0, 0.0, -70.0 / 8.0, 0.0, 63.0 / 8.0]),
            6 => c(&[
                -5.0 / 16.0,
                0.0,
                105.0 / 16.0,
                0.0,
                -315.0 / 16.0,
                0.0,
                231.0 / 16.0,
            ]),
            _ => unreachable!(),
        }
    };
    let q = C(R_EARTH_KM, 0.0).div(r);
    let mut bracket = C(1.0, 0.0);
    for (k, j) in J.iter().enumerate().take(degree + 1).skip(2) {
        bracket = bracket.add(q.powi(k as u32).mul(p(k)).scale(-j));
    }
    C(MU, 0.0).div(r).mul(bracket)
}

fn real_potential(r: Vec3, degree: usize) -> f64 {
    potential([C(r.x, 0.0), C(r.y, 0.0), C(r.z, 0.0)], degree).0
}

#[test]
fn zonal_acceleration_is_the_gradient_of_the_potential() {
    // Complex step: ∂V/∂x = Im V(x + i h) / h, exact to rounding (no difference is taken).
    let mut rng = TestRng(12);
    for (gravity, degree) in [(GravityModel::J2, 2), (GravityModel::Zonal, 6)] {
        let model = ForceModel::earth(gravity, false);
        let zonal = model.zonal.unwrap();
        for _ in 0..200 {
            let rn = rng.uniform(6500.0, 45000.0);
            let (lat, lon) = (rng.uniform(-1.55, 1.55), rng.uniform(-PI, PI));
            let r = Vec3::new(
                rn * lat.cos() * lon.cos(),
                rn * lat.cos() * lon.sin(),
                rn * lat.sin(),
            );
            let h = 1e-20 * rn;
            let mut grad = Vec3::ZERO;
            for i in 0..3 {
                let mut x = [C(r.x, 0.0), C(r.y, 0.0), C(r.z, 0.0)];
                x[i].1 = h;
                let d = potential(x, degree).1 / h;
                match i {
                    0 => grad.x = d,
                    1 => grad.y = d,
                    _ => grad.z = d,
                }
            }
            let a = model.gravity(r);
            assert!(
                (a - grad).norm() <= 1e-12 * grad.norm(),
                "degree {degree} at {r:?}: {a:?} against {grad:?}"
            );
            // The zonal term alone is the gradient of the potential less the point mass.
            let perturbing = zonal.acceleration(r, Vec3::ZERO, &Body::default());
            let point = r * (-MU / r.norm().powi(3));
            assert!((perturbing - (grad - point)).norm() <= 1e-9 * (grad - point).norm());
            let v = real_potential(r, degree);
            assert_close(
                zonal.potential(r) + MU / r.norm(),
                v,
                1e-13 * v,
                "potential",
            );
        }
    }
}

/// One body under a force model, with the work drag has done on it as a seventh component.
struct OneBody {
    forces: ForceModel,
    body: Body,
}

impl Dynamics<7> for OneBody {
    fn rate(&self, _t: f64, y: &[f64; 7]) -> [f64; 7] {
        let (r, v) = (Vec3::new(y[0], y[1], y[2]), Vec3::new(y[3], y[4], y[5]));
        let a = self.forces.acceleration(0.0, r, v, &self.body);
        let drag = self
            .forces
            .drag
            .map_or(Vec3::ZERO, |d| d.acceleration(r, v, &self.body));
        [v.x, v.y, v.z, a.x, a.y, a.z, drag.dot(v)]
    }
}

fn y7(s: &InertialState) -> [f64; 7] {
    [
        s.r_km.x, s.r_km.y, s.r_km.z, s.v_kmps.x, s.v_kmps.y, s.v_kmps.z, 0.0,
    ]
}

fn state7(y: &[f64; 7]) -> InertialState {
    InertialState::new(Vec3::new(y[0], y[1], y[2]), Vec3::new(y[3], y[4], y[5]))
}

fn orbit(alt: f64, e: f64, i_deg: f64) -> (InertialState, f64) {
    let a = R_EARTH_KM + alt;
    let s = from_elements(MU, a, e, i_deg.to_radians(), 0.3, 0.7, 0.2);
    (s, TAU * (a * a * a / MU).sqrt())
}

#[test]
fn energy_and_polar_angular_momentum_are_kept_under_zonal_gravity() {
    // An axisymmetric, conservative field: v²/2 − V and h_z are constants of the motion.
    for (gravity, degree) in [(GravityModel::J2, 2), (GravityModel::Zonal, 6)] {
        let f = OneBody {
            forces: ForceModel::earth(gravity, false),
            body: Body::default(),
        };
        let (s0, period) = orbit(400.0, 0.05, 51.6);
        let energy = |s: &InertialState| 0.5 * s.v_kmps.norm2() - real_potential(s.r_km, degree);
        let end = Dop853::new(1e-13, 1e-13)
            .integrate(&f, 0.0, y7(&s0), 100.0 * period)
            .unwrap();
        let s1 = state7(&end.y);
        let (e0, e1) = (energy(&s0), energy(&s1));
        assert!(
            ((e1 - e0) / e0).abs() < 1e-10,
            "degree {degree}: energy {e0} -> {e1}"
        );
        let (h0, h1) = (s0.angular_momentum().z, s1.angular_momentum().z);
        assert!(
            ((h1 - h0) / h0).abs() < 1e-10,
            "degree {degree}: h_z {h0} -> {h1}"
        );
        // And the orbit did move: the node regressed by degrees.
        let node = |s: &InertialState| {
            let h = s.angular_momentum();
            h.x.atan2(-h.y)
        };
        assert!((node(&s1) - node(&s0)).abs() > 0.05);
    }
}

/// The node's mean rate (rad/s) over `days`, fitted to its value at every revolution.
fn node_rate(alt: f64, i_deg: f64, days: f64) -> (f64, f64) {
    let f = OneBody {
        forces: ForceModel::earth(GravityModel::J2, false),
        body: Body::default(),
    };
    let a = R_EARTH_KM + alt;
    let s0 = from_elements(MU, a, 0.0, i_deg.to_radians(), 0.0, 0.0, 0.0);
    let period = TAU * (a * a * a / MU).sqrt();
    let revs = (days * 86400.0 / period) as usize;
    let mut y = y7(&s0);
    let (mut ts, mut nodes) = (vec![0.0], vec![0.0]);
    let mut last = 0.0;
    for k in 1..=revs {
        y = Dop853::new(1e-11, 1e-11)
            .integrate(&f, 0.0, y, period)
            .unwrap()
            .y;
        let h = state7(&y).angular_momentum();
        let mut node = h.x.atan2(-h.y);
        while node - last > PI {
            node -= TAU;
        }
        while node - last < -PI {
            node += TAU;
        }
        last = node;
        ts.push(k as f64 * period);
        nodes.push(node);
    }
    let n = ts.len() as f64;
    let (mt, mn) = (ts.iter().sum::<f64>() / n, nodes.iter().sum::<f64>() / n);
    let cov: f64 = ts
        .iter()
        .zip(&nodes)
        .map(|(t, o)| (t - mt) * (o - mn))
        .sum();
    let var: f64 = ts.iter().map(|t| (t - mt).powi(2)).sum();
    let n_rad_s = (MU / (a * a * a)).sqrt();
    let secular = -1.5 * n_rad_s * J2_EARTH * (R_EARTH_KM / a).powi(2) * i_deg.to_radians().cos();
    (cov / var, secular)
}

#[test]
fn the_node_drifts_at_the_secular_j2_rate_and_a_sun_synchronous_orbit_sits_at_98_6_degrees() {
    for i in [28.5, 51.6, 98.6] {
        let (got, want) = node_rate(800.0, i, 30.0);
        assert!(
            (got / want - 1.0).abs() < 0.01,
            "i = {i}: {got:e} rad/s against −(3/2) n J2 (R/p)² cos i = {want:e}"
        );
    }
    // Sun-synchronous: one turn a tropical year, eastward.
    let (got, _) = node_rate(800.0, 98.6, 30.0);
    let sun = TAU / (365.2422 * 86400.0);
    assert!(
        (got / sun - 1.0).abs() < 0.01,
        "800 km at 98.6°: {got:e} against {sun:e}"
    );
}

#[test]
fn drag_decays_a_circular_orbit_as_the_small_decay_formula_and_takes_the_energy_it_works() {
    let ballistic = 0.01;
    for i_deg in [0.0, 51.6, 98.0] {
        let f = OneBody {
            forces: ForceModel::earth(GravityModel::PointMass, true),
            body: Body {
                ballistic_m2_kg: ballistic,
                srp_m2_kg: 0.0,
            },
        };
        let a = R_EARTH_KM + 400.0;
        let s0 = from_elements(MU, a, 0.0, f64::to_radians(i_deg), 0.4, 0.0, 0.0);
        let period = TAU * (a * a * a / MU).sqrt();
        let revs = 3.0;
        let end = Dop853::new(1e-12, 1e-15)
            .integrate(&f, 0.0, y7(&s0), revs * period)
            .unwrap();
        let s1 = state7(&end.y);
        let energy = |s: &InertialState| 0.5 * s.v_kmps.norm2() - MU / s.r_km.norm();
        let sma = |s: &InertialState| -MU / (2.0 * energy(s));
        let da = (sma(&s0) - sma(&s1)) / revs;
        let v = (MU / a).sqrt();
        let rho_b_per_km = density_kg_m3(400.0) * ballistic * 1e3;
        let wind = 1.0 - OMEGA_EARTH_RAD_S * a * f64::to_radians(i_deg).cos() / v;
        let want = TAU * rho_b_per_km * a * a * wind * wind;
        assert!(
            (da / want - 1.0).abs() < 0.01,
            "i = {i_deg}: {da} km a revolution against 2π ρ B a² (1 − ω a cos i / v)² = {want}"
        );
        // The energy lost is the work drag did, to a part in a million of it (the energy itself is
        // 250 000 times larger, and integrated to about 1e-13 of it).
        let lost = energy(&s1) - energy(&s0);
        assert!(
            (lost - end.y[6]).abs() < 1e-6 * lost.abs(),
            "energy {lost} against work {}",
            end.y[6]
        );
    }
    // The table: Vallado's density at its base altitudes, and the scale height between them.
    assert_eq!(density_kg_m3(400.0), 3.725e-12);
    assert_close(
        density_kg_m3(420.0),
        3.725e-12 * (-20.0f64 / 58.515).exp(),
        1e-26,
        "the 400 km layer, 20 km up",
    );
    assert_eq!(density_kg_m3(1000.0), 3.019e-15);
    // Two densities at once (a target's and its chaser's) are each the table's, to a part in 1e15.
    let mut rng = TestRng(5);
    for _ in 0..20_000 {
        let h1 = rng.uniform(150.0, 1100.0);
        let h2 = h1 + rng.uniform(-20.0, 20.0) * rng.uniform(0.0, 1.0).powi(3);
        let (a, b) = rpod_physics::forces::densities_kg_m3(h1, h2);
        assert_eq!(a, density_kg_m3(h1));
        let want = density_kg_m3(h2);
        assert!(
            (b - want).abs() <= 1e-15 * want,
            "{h1} {h2}: {b} against {want}"
        );
    }
    assert!(density_kg_m3(1500.0) < 3.019e-15 && density_kg_m3(1500.0) > 0.0);
    let drag = Drag::earth();
    let still = drag.relative_velocity(
        Vec3::new(7000.0, 0.0, 0.0),
        Vec3::new(0.0, OMEGA_EARTH_RAD_S * 7000.0, 0.0),
    );
    assert!(still.norm() < 1e-9, "the atmosphere turns with the Earth");
}

#[test]
fn the_numerical_pair_with_point_mass_gravity_is_kepler() {
    let pair = Pair {
        integrator: Dop853::new(1e-13, 1e-14),
        ..Pair::earth(
            ForceModel::earth(GravityModel::PointMass, false),
            Body::default(),
            Body::default(),
        )
    };
    for (alt, e, i) in [(400.0, 0.0, 51.6), (2000.0, 0.1, 30.0), (700.0, 0.01, 98.0)] {
        let (t0, period) = orbit(alt, e, i);
        let offset_r = Vec3::new(0.3, -1.2, 0.4);
        let offset_v = Vec3::new(1e-4, 2e-4, -1e-4);
        let c0 = InertialState::new(t0.r_km + offset_r, t0.v_kmps + offset_v);
        let s = PairState {
            target: t0,
            offset_r_km: offset_r,
            offset_v_kmps: offset_v,
        };
        let end = pair.propagate(&s, 10.0 * period).unwrap();
        let tk = kepler::propagate(MU, &t0, 10.0 * period).unwrap();
        let ck = kepler::propagate(MU, &c0, 10.0 * period).unwrap();
        let r = tk.r_km.norm();
        assert!((end.target.r_km - tk.r_km).norm() < 1e-10 * r, "target");
        assert!((end.chaser().r_km - ck.r_km).norm() < 1e-10 * r, "chaser");
        // The separation itself, to a part in 1e8 of its own size.
        let sep = ck.r_km - tk.r_km;
        assert!(
            (end.offset_r_km - sep).norm() < 1e-8 * sep.norm(),
            "separation"
        );
    }
}

/// The along-track drift (m a revolution) of an unguided CW-initialised NMC of radial size 1 km about
/// a 400 km circular target at inclination `i_deg`, starting at argument of latitude `u0_deg`: the
/// secular slope of y(t) over 10 revolutions, fitted with harmonics at n and 2n.
fn nmc_drift_m(gravity: GravityModel, i_deg: f64, u0_deg: f64) -> f64 {
    let a = R_EARTH_KM + 400.0;
    let n = (MU / (a * a * a)).sqrt();
    let period = TAU / n;
    let target = from_elements(
        MU,
        a,
        0.0,
        i_deg.to_radians(),
        0.0,
        0.0,
        u0_deg.to_radians(),
    );
    let pair = Pair {
        integrator: Dop853::new(1e-12, 1e-14),
        ..Pair::earth(
            ForceModel::earth(gravity, false),
            Body::default(),
            Body::default(),
        )
    };
    let mut truth = Perturbed::new(pair, target);
    let d = 1.0;
    truth.reset(HillState::new(
        Vec3::new(d, 0.0, 0.0),
        Vec3::new(0.0, -2.0 * n * d, 0.0),
    ));
    let steps = 400;
    let mut rows = Vec::new();
    let mut ys = Vec::new();
    for k in 1..=steps {
        let t = 10.0 * period * k as f64 / steps as f64;
        truth.coast_to(t, 0).unwrap();
        let p = n * t;
        rows.push([1.0, t, p.cos(), p.sin(), (2.0 * p).cos(), (2.0 * p).sin()]);
        ys.push(truth.hill().rho_km.y * 1e3);
    }
    least_squares(&rows, &ys)[1] * period
}

/// The least-squares solution of rows · x = ys (normal equations, Gaussian elimination).
fn least_squares(rows: &[[f64; 6]], ys: &[f64]) -> [f64; 6] {
    let mut m = [[0.0; 7]; 6];
    for (r, y) in rows.iter().zip(ys) {
        for i in 0..6 {
            for j in 0..6 {
                m[i][j] += r[i] * r[j];
            }
            m[i][6] += r[i] * y;
        }
    }
    for c in 0..6 {
        let p = (c..6)
            .max_by(|a, b| m[*a][c].abs().total_cmp(&m[*b][c].abs()))
            .unwrap();
        m.swap(c, p);
        let pivot = m[c];
        for (r, row) in m.iter_mut().enumerate() {
            if r != c {
                let f = row[c] / pivot[c];
                for (x, p) in row.iter_mut().zip(&pivot).skip(c) {
                    *x -= f * p;
                }
            }
        }
    }
    std::array::from_fn(|i| m[i][6] / m[i][i])
}

#[test]
fn an_unguided_nmc_drifts_as_independent_computations_say() {
    // docs/reference-cases.md: +1.39 m a revolution under two-body (3π d² / R), and J2 adds −27.3 m
    // at i = 0 whatever the starting argument of latitude, and +23.0 m at i = 51.6° from u = 90°.
    let two_body = nmc_drift_m(GravityModel::PointMass, 0.0, 0.0);
    let r = R_EARTH_KM + 400.0;
    assert_close(two_body, 3.0 * PI * 1e3 / r, 0.02, "two-body drift");
    // To 1 %: this engine gives −27.17 and +22.87 (the independent values are quoted to 0.1 m, and
    // Schweighart–Sedwick's −6π s x0 gives −27.10 at i = 0).
    for (i, u0, want) in [(0.0, 0.0, -27.3), (0.0, 60.0, -27.3), (51.6, 90.0, 23.0)] {
        let j2 = nmc_drift_m(GravityModel::J2, i, u0) - two_body;
        assert_close(
            j2,
            want,
            0.01 * want.abs(),
            &format!("J2's drift at i = {i}, u0 = {u0}"),
        );
    }
    // Averaged over the starting argument of latitude, J2's drift is Schweighart–Sedwick's −6π s x0,
    // s = 3 J2 R² / (8 r²) (1 + 3 cos 2i).
    let i = 51.6f64;
    let mean = [0.0, 45.0, 90.0, 135.0]
        .iter()
        .map(|u0| nmc_drift_m(GravityModel::J2, i, *u0) - two_body)
        .sum::<f64>()
        / 4.0;
    let s = 3.0 * J2_EARTH * R_EARTH_KM.powi(2) / (8.0 * r * r)
        * (1.0 + 3.0 * (2.0 * i.to_radians()).cos());
    let ss = -6.0 * PI * s * 1e3;
    assert_close(
        mean,
        ss,
        0.01 * ss.abs().max(1.0),
        "mean over u0 against Schweighart–Sedwick",
    );
}
