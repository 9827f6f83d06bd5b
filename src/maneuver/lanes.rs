//! Several dispersed runs flown side by side in two-body truth: [`fly`](super::fly) with the
//! chasers' Kepler solves ([`kepler::coast_lanes`]), guidance, the Gates model and the Hill frame
//! computed stage by stage across the runs, one lane a run. Each lane gives the same bits as its
//! run flown alone; a lane that fails stops, the others go on.

use super::truth::LegClock;
use super::{Aim, Dispersed, Failure, Flight, Perturb, Plan, Transfers};
use crate::physics::consts::{MU_EARTH_KM3_S2, R_EARTH_KM};
use crate::physics::frames::{CircularFrame, CircularFrameLanes, CircularTarget};
use crate::physics::kepler::{self, AngleHint, LANES, StateLanes};
use crate::physics::{HillState, Vec3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// One run of a side-by-side flight: its plan, the mean motion its guidance uses, its target, and
/// its errors.
pub struct Lane<'a, R: Rng> {
    pub plan: &'a Plan,
    pub n_rad_s: f64,
    pub target: CircularTarget,
    pub perturb: &'a mut Dispersed<R>,
}

/// Flies up to [`LANES`] plans of one burn count, as [`super::fly`] flies each over
/// [`super::TwoBody`]; gives each lane's outcome, in order (`None` past `lanes.len()`).
#[inline(always)]
pub fn fly_two_body<R: Rng>(lanes: &mut [Lane<'_, R>]) -> [Option<Result<Flight, Failure>>; LANES] {
    let k = lanes.len();
    assert!((1..=LANES).contains(&k), "1 to {LANES} lanes");
    let burns = lanes[0].plan.burn_count();
    assert!(lanes.iter().all(|l| l.plan.burn_count() == burns));
    let mut out: [Option<Result<Flight, Failure>>; LANES] = [None; LANES];
    let mut live = [false; LANES];
    let mut transfers: [Transfers; LANES] = std::array::from_fn(|l| Transfers {
        n_rad_s: lanes[l.min(k - 1)].n_rad_s,
        last: None,
    });
    let mut schedules: [_; LANES] = std::array::from_fn(|l| lanes[l.min(k - 1)].plan.schedule());
    let frames: [CircularFrame; LANES] =
        std::array::from_fn(|l| lanes[l.min(k - 1)].target.circular_frame(0.0, 1.0));
    let mut clocks = [LegClock::default(); LANES];
    let mut flights = [Flight::default(); LANES];
    let mut states = StateLanes::default();
    for l in 0..k {
        let lane = &mut lanes[l];
        let (p0, departure) = lane.plan.start();
        let v0 = match departure {
            Some(Aim::Reach { rho_km, dt_s }) => transfers[l]
                .get(dt_s)
                .and_then(|t| t.departure_velocity(p0, rho_km))
                .map_err(|error| Failure::Guidance { burn: 0, error }),
            _ => Ok(Vec3::ZERO),
        };
        let v0 = match v0 {
            Ok(v) => v,
            Err(f) => {
                out[l] = Some(Err(f));
                continue;
            }
        };
        let e = lane.perturb.initial_error();
        let initial = HillState::new(p0 + e.rho_km, v0 + e.rhodot_kmps);
        states.set(l, &frames[l].to_inertial(&initial));
        flights[l].burns = burns as u32;
        live[l] = true;
    }
    let mut fl = CircularFrameLanes::new(&frames);
    let sig = Spreads::of(lanes);
    let mut draws_nav = [false; LANES];
    let mut draws_exec = [false; LANES];
    for l in 0..k {
        let d = &*lanes[l].perturb;
        (draws_nav[l], draws_exec[l]) = (d.draws_nav(), d.draws_exec());
    }
    let mut t_now = [0.0; LANES];
    for j in 0..burns {
        if !live.iter().any(|l| *l) {
            break;
        }
        let mut z_nav = [[0.0; LANES]; 6];
        let mut z_exec = [[0.0; LANES]; 3];
        // Each lane's normals from its own streams (they do not depend on the state, so the core
        // overlaps them with the flight's chains).
        for l in 0..k {
            if !live[l] {
                continue;
            }
            let (nav, exec) = lanes[l].perturb.streams();
            if draws_nav[l] {
                for z in &mut z_nav {
                    z[l] = StandardNormal.sample(&mut *nav);
                }
            }
            if draws_exec[l] {
                for z in &mut z_exec {
                    z[l] = StandardNormal.sample(&mut *exec);
                }
            }
        }
        let mut aims = [Aim::Stop; LANES];
        let mut coasting = [false; LANES];
        let mut t_next = [0.0; LANES];
        let mut dt = [0.0; LANES];
        let mut hints = [AngleHint {
            angle: 0.0,
            sin: 0.0,
            cos: 1.0,
        }; LANES];
        for l in (0..k).filter(|l| live[*l]) {
            let (t_s, aim) = schedules[l].next().expect("one entry a burn");
            aims[l] = aim;
            if t_s > t_now[l] {
                (dt[l], hints[l]) = clocks[l].step_to(t_s, lanes[l].target.mean_motion_rad_s);
                coasting[l] = true;
                t_next[l] = t_s;
            }
        }
        if coasting.iter().any(|c| *c) {
            let ends = kepler::coast_lanes(
                MU_EARTH_KM3_S2,
                &mut states,
                &dt,
                &hints,
                R_EARTH_KM,
                coasting,
            );
            for l in (0..k).filter(|l| coasting[*l]) {
                match ends[l] {
                    Ok(()) => {
                        clocks[l].t_s = t_next[l];
                        t_now[l] = t_next[l];
                        fl.advance(l, hints[l].sin, hints[l].cos);
                    }
                    Err(e) => {
                        out[l] = Some(Err(Failure::of_coast(e, j)));
                        live[l] = false;
                    }
                }
            }
        }
        // The true relative states, and what navigation makes of them.
        let (rho, rhodot) = fl.to_hill(&states);
        let (mut seen_r, mut seen_v) = (rho, rhodot);
        let (mut dp2, mut dv2) = ([0.0; LANES], [0.0; LANES]);
        for l in 0..LANES {
            let dp: [f64; 3] = std::array::from_fn(|c| z_nav[c][l] * sig.nav_pos[l]);
            let dv: [f64; 3] = std::array::from_fn(|c| z_nav[3 + c][l] * sig.nav_vel[l]);
            dp2[l] = dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2];
            dv2[l] = dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2];
            for c in 0..3 {
                seen_r[c][l] = if draws_nav[l] {
                    rho[c][l] + dp[c]
                } else {
                    rho[c][l]
                };
                seen_v[c][l] = if draws_nav[l] {
                    rhodot[c][l] + dv[c]
                } else {
                    rhodot[c][l]
                };
            }
        }
        // Guidance: the transfer of each lane (cached while its time repeats), and its coefficients
        // where they apply side by side; the velocity wanted, or the lane's failure.
        let mut wanted = [[0.0; LANES]; 3];
        let mut coef = [[0.0; LANES]; 8];
        let mut goal = [[0.0; LANES]; 3];
        let mut steer = [false; LANES];
        for l in 0..k {
            if !live[l] {
                continue;
            }
            if j + 1 == burns {
                let r = Vec3::new(rho[0][l], rho[1][l], rho[2][l]);
                flights[l].miss_km = (r - lanes[l].plan.final_point_km()).norm();
            }
            let d = &mut *lanes[l].perturb;
            d.burns_seen += 1;
            if draws_nav[l] {
                d.nav_pos_sq_km2 += dp2[l];
                d.nav_vel_sq_km2s2 += dv2[l];
            }
            let Aim::Reach { rho_km, dt_s } = aims[l] else {
                continue; // a stop: no velocity wanted
            };
            let seen = Vec3::new(seen_r[0][l], seen_r[1][l], seen_r[2][l]);
            let w = transfers[l]
                .get(dt_s)
                .and_then(|t| match t.targeting_coefficients() {
                    Some(c) => {
                        for (i, x) in c.into_iter().enumerate() {
                            coef[i][l] = x;
                        }
                        (goal[0][l], goal[1][l], goal[2][l]) = (rho_km.x, rho_km.y, rho_km.z);
                        steer[l] = true;
                        Ok(Vec3::ZERO)
                    }
                    None => t.departure_velocity(seen, rho_km),
                });
            match w {
                Ok(w) => (wanted[0][l], wanted[1][l], wanted[2][l]) = (w.x, w.y, w.z),
                Err(error) => {
                    out[l] = Some(Err(Failure::Guidance { burn: j, error }));
                    live[l] = false;
                }
            }
        }
        for l in 0..LANES {
            // `CwTransfer::departure_velocity`, term for term.
            let c = |i: usize| coef[i][l];
            let (x, y, z) = (seen_r[0][l], seen_r[1][l], seen_r[2][l]);
            let dx = goal[0][l] - c(0) * x;
            let dy = goal[1][l] - (c(1) * x + y);
            let dz = goal[2][l] - c(2) * z;
            let w = [c(3) * dx + c(4) * dy, c(5) * dx + c(6) * dy, c(7) * dz];
            for i in 0..3 {
                wanted[i][l] = if steer[l] { w[i] } else { wanted[i][l] };
            }
        }
        // Execution (`Dispersed::execute_drawn`, term for term) and the burn applied.
        let mut dv = [[0.0; LANES]; 3];
        let mut err_norm = [0.0; LANES];
        for l in 0..LANES {
            let cmd: [f64; 3] = std::array::from_fn(|i| wanted[i][l] - seen_v[i][l]);
            let mag = (cmd[0] * cmd[0] + cmd[1] * cmd[1] + cmd[2] * cmd[2]).sqrt();
            let (a, b) = (sig.mag_prop[l] * mag, sig.point_prop[l] * mag);
            let s_along = (sig.mag_fixed[l] * sig.mag_fixed[l] + a * a).sqrt();
            let s_perp = (sig.point_fixed[l] * sig.point_fixed[l] + b * b).sqrt();
            let u: [f64; 3] = if mag > 0.0 {
                std::array::from_fn(|i| cmd[i] / mag)
            } else {
                [1.0, 0.0, 0.0]
            };
            let z: [f64; 3] = std::array::from_fn(|i| z_exec[i][l]);
            let along = z[0] * u[0] + z[1] * u[1] + z[2] * u[2];
            let err: [f64; 3] =
                std::array::from_fn(|i| u[i] * (along * s_along) + (z[i] - u[i] * along) * s_perp);
            err_norm[l] = (err[0] * err[0] + err[1] * err[1] + err[2] * err[2]).sqrt();
            for i in 0..3 {
                dv[i][l] = if draws_exec[l] {
                    cmd[i] + err[i]
                } else {
                    cmd[i]
                };
            }
        }
        let mut burning = [false; LANES];
        for l in 0..k {
            if !live[l] {
                continue;
            }
            if draws_exec[l] {
                lanes[l].perturb.execution_error_kmps += err_norm[l];
            }
            if (0..3).all(|i| dv[i][l].is_finite()) {
                burning[l] = true;
            } else {
                out[l] = Some(Err(Failure::NonFinite { burn: j }));
                live[l] = false;
            }
        }
        let turned = fl.vector_to_inertial(&dv);
        let mut m = [0.0; LANES];
        for l in 0..LANES {
            for (v, t) in states.v_kmps.iter_mut().zip(&turned) {
                v[l] = if burning[l] { v[l] + t[l] } else { v[l] };
            }
            m[l] = (dv[0][l] * dv[0][l] + dv[1][l] * dv[1][l] + dv[2][l] * dv[2][l]).sqrt();
        }
        for l in (0..k).filter(|l| burning[*l]) {
            flights[l].dv_total_kmps += m[l];
            flights[l].dv_max_kmps = flights[l].dv_max_kmps.max(m[l]);
        }
    }
    for l in (0..k).filter(|l| live[*l]) {
        out[l] = Some(Ok(flights[l]));
    }
    out
}

/// The lanes' error spreads (km, km/s, fractions, radians), by kind.
struct Spreads {
    nav_pos: [f64; LANES],
    nav_vel: [f64; LANES],
    mag_prop: [f64; LANES],
    mag_fixed: [f64; LANES],
    point_prop: [f64; LANES],
    point_fixed: [f64; LANES],
}

impl Spreads {
    fn of<R: Rng>(lanes: &[Lane<'_, R>]) -> Spreads {
        let k = lanes.len();
        let get = |f: fn(&Dispersed<R>) -> f64| -> [f64; LANES] {
            std::array::from_fn(|l| if l < k { f(lanes[l].perturb) } else { 0.0 })
        };
        Spreads {
            nav_pos: get(|d| d.nav_pos_km),
            nav_vel: get(|d| d.nav_vel_kmps),
            mag_prop: get(|d| d.mag_prop),
            mag_fixed: get(|d| d.mag_fixed_kmps),
            point_prop: get(|d| d.point_prop_rad),
            point_fixed: get(|d| d.point_fixed_kmps),
        }
    }
}
