//! Linear covariance (LinCov): the dispersions of a CW-guided cell in one pass, in CW dynamics,
//! after Geller (JGCD 29(6), 2006), for the errors the Monte Carlo draws.
//!
//! The state is the true relative state's deviation from the nominal, δx (Hill axes), with one more
//! entry, s = Σ_k u_kᵀ δΔv_k, the first-order deviation of the total Δv (u_k the unit vector of
//! burn k's nominal Δv), so that the burns' correlations are carried. At burn k the estimate is
//! δx + n_k (n_k the navigation error, fresh at every burn), CW guidance commands
//! δΔv = G_k (δx + n_k) with G_k = [−Φrv⁻¹Φrr, −I] (for the stop, [0, −I]), and the burn executes
//! δΔv + e_k (e_k the Gates errors about the nominal burn):
//!
//!   z⁺ = M z + L n + K e,  M = [[I + B G, 0], [uᵀ G, 1]],  L = [B G; uᵀ G],  K = [B; uᵀ],
//!
//! B = [0; I]. Between burns z coasts by diag(Φ, 1). Where a nominal burn is zero, its magnitude has no
//! first-order deviation: it adds nothing to s, and its `burn_dv_sigma_mps` is the RMS of its
//! magnitude, sqrt(tr Cov(δΔv)).
//!
//! A cell navigated by a filter carries the filter's estimation error beside the true dispersion
//! ([`filtered`]).

pub mod filtered;

use crate::dataset::{Dataset, write_frame};
use crate::error::{Conflict, Error, InputError, Result};
use crate::manifest::{Manifest, Param, Spec};
use crate::record::{GuidanceModel, RunSpec, StreamSeeds};
use crate::schema::runs;
use faer::Mat;
use polars::prelude::*;
use rpod_physics::cw::{CwTransfer, GuidanceError, HillStm};
use rpod_physics::maneuver::{Aim, Plan, Sigmas};
use rpod_physics::{HillState, Vec3};
use std::path::Path;

/// One cell's covariance results (m and m/s).
#[derive(Clone, Debug, PartialEq)]
pub struct CellCovariance {
    /// sqrt of the trace of the position covariance at the final waypoint, before its burn.
    pub miss_sigma_m: f64,
    /// The final position covariance (Hill axes, m²), at the final waypoint before its burn.
    pub miss_covariance_m2: [[f64; 3]; 3],
    /// First-order σ of the total Δv.
    pub dv_total_sigma_mps: f64,
    /// The nominal total Δv (CW dynamics, no errors).
    pub dv_total_nominal_mps: f64,
    /// Each burn's σ (first order; the RMS magnitude where the nominal burn is zero).
    pub burn_dv_sigma_mps: Vec<f64>,
    /// Each burn's nominal magnitude.
    pub burn_dv_nominal_mps: Vec<f64>,
    /// Burns whose nominal Δv is zero (their magnitude is not first-order).
    pub zero_burns: u32,
    /// Each burn's RMS navigation position error, sqrt(tr Cov(estimate − truth)) (m).
    pub burn_nav_sigma_m: Vec<f64>,
    /// Each burn's RMS navigation velocity error (m/s).
    pub burn_nav_velocity_sigma_mps: Vec<f64>,
    /// The filter's own RMS position σ at each burn, sqrt(tr P) (m): the navigation error's where
    /// the navigation errors are white.
    pub burn_filter_sigma_m: Vec<f64>,
}

impl CellCovariance {
    fn new(burns: usize) -> Self {
        CellCovariance {
            miss_sigma_m: 0.0,
            miss_covariance_m2: [[0.0; 3]; 3],
            dv_total_sigma_mps: 0.0,
            dv_total_nominal_mps: 0.0,
            burn_dv_sigma_mps: Vec::with_capacity(burns),
            burn_dv_nominal_mps: Vec::with_capacity(burns),
            zero_burns: 0,
            burn_nav_sigma_m: Vec::with_capacity(burns),
            burn_nav_velocity_sigma_mps: Vec::with_capacity(burns),
            burn_filter_sigma_m: Vec::with_capacity(burns),
        }
    }

    /// Records a burn: its nominal `b`, the covariance `cdv` of its Δv (km²/s²).
    fn push_burn(&mut self, b: &NominalBurn, cdv: &Mat<f64>) {
        let u = b.u;
        let var = if !b.zero {
            (0..3)
                .flat_map(|a| (0..3).map(move |c| (a, c)))
                .map(|(a, c)| u[a] * cdv[(a, c)] * u[c])
                .sum::<f64>()
        } else {
            self.zero_burns += 1;
            cdv[(0, 0)] + cdv[(1, 1)] + cdv[(2, 2)]
        };
        self.burn_dv_sigma_mps.push(var.max(0.0).sqrt() * 1e3);
        self.burn_dv_nominal_mps.push(b.mag * 1e3);
        self.dv_total_nominal_mps += b.mag * 1e3;
    }

    /// Records the miss: the position covariance `p` at the final waypoint (km²).
    fn set_miss(&mut self, p: [[f64; 3]; 3]) {
        self.miss_covariance_m2 = std::array::from_fn(|a| std::array::from_fn(|b| p[a][b] * 1e6));
        self.miss_sigma_m = (p[0][0] + p[1][1] + p[2][2]).sqrt() * 1e3;
    }
}

/// A burn of the nominal plan in CW dynamics, and CW guidance's derivative there.
struct NominalBurn {
    /// G: the commanded Δv's derivative by the estimated state (3×6).
    g: Mat<f64>,
    /// The nominal Δv (km/s), its magnitude, and its unit vector (zero for a zero burn).
    dv: Vec3,
    mag: f64,
    u: [f64; 3],
    /// Whether the nominal burn is zero to rounding.
    zero: bool,
}

/// Burn `j` (aimed by `aim`) of the nominal at `nominal`, which it changes to its velocity after.
fn nominal_burn(
    n: f64,
    j: usize,
    aim: Aim,
    nominal: &mut HillState,
) -> std::result::Result<NominalBurn, SingularPlan> {
    let mut g = Mat::<f64>::zeros(3, 6);
    let singular = |error| SingularPlan::Burn { burn: j, error };
    let wanted = match aim {
        Aim::Reach { rho_km, dt_s } => {
            let t = CwTransfer::new(n, dt_s).map_err(singular)?;
            // v = Φrv⁻¹ (ρf − Φrr ρ), linear in ρ: its columns are the velocities wanted from the
            // axes' unit vectors to the origin.
            for a in 0..3 {
                let mut e = [0.0; 3];
                e[a] = 1.0;
                let col = t
                    .departure_velocity(Vec3::from_array(e), Vec3::ZERO)
                    .map_err(singular)?;
                for (r, x) in col.to_array().into_iter().enumerate() {
                    g[(r, a)] = x;
                }
            }
            t.departure_velocity(nominal.rho_km, rho_km)
                .map_err(singular)?
        }
        Aim::Stop => Vec3::ZERO,
    };
    for a in 0..3 {
        g[(a, a + 3)] = -1.0;
    }
    let dv = wanted - nominal.rhodot_kmps;
    // Zero to rounding: an NMC's burns in CW dynamics come out at 1e-16 of its velocities.
    let scale = wanted.norm() + nominal.rhodot_kmps.norm() + n * nominal.rho_km.norm();
    let zero = dv.norm() <= 1e-9 * scale;
    nominal.rhodot_kmps = wanted;
    let mag = if zero { 0.0 } else { dv.norm() };
    let u = if zero { Vec3::ZERO } else { dv * (1.0 / mag) };
    Ok(NominalBurn {
        g,
        dv,
        mag,
        u: u.to_array(),
        zero,
    })
}

/// The plan's start in CW dynamics: its first position and the velocity its departure needs.
fn nominal_start(plan: &Plan, n: f64) -> std::result::Result<HillState, SingularPlan> {
    let (p0, departure) = plan.start();
    let v0 = match departure {
        Some(Aim::Reach { rho_km, dt_s }) => CwTransfer::new(n, dt_s)
            .and_then(|t| t.departure_velocity(p0, rho_km))
            .map_err(SingularPlan::Start)?,
        _ => Vec3::ZERO,
    };
    Ok(HillState::new(p0, v0))
}

/// The CW state-transition matrix over `t_s` as a 7×7 block diag(Φ, 1).
fn coast(n: f64, t_s: f64) -> Mat<f64> {
    let stm = HillStm::new(n, t_s);
    let blocks = [[stm.rr, stm.rv], [stm.vr, stm.vv]];
    Mat::from_fn(7, 7, |i, j| match (i, j) {
        (6, 6) => 1.0,
        (6, _) | (_, 6) => 0.0,
        _ => blocks[i / 3][j / 3].0[i % 3][j % 3],
    })
}

/// `a P aᵀ`.
fn sandwich(a: &Mat<f64>, p: &Mat<f64>) -> Mat<f64> {
    a * p * a.transpose()
}

/// A plan LinCov cannot propagate: a transfer of its CW guidance is singular.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SingularPlan {
    /// The start's transfer (the departure onto a circle).
    #[error("the start's transfer: {0}")]
    Start(GuidanceError),
    /// Burn `burn`'s (0-based).
    #[error("burn {burn}: {error}")]
    Burn {
        /// The burn.
        burn: usize,
        /// Why.
        error: GuidanceError,
    },
}

/// The covariance of `plan` flown with CW guidance in CW dynamics at mean motion `n` with the errors
/// of `s`. `Err`: the plan has a singular transfer.
pub fn propagate(
    plan: &Plan,
    n: f64,
    s: &Sigmas,
) -> std::result::Result<CellCovariance, SingularPlan> {
    let km = |x: f64| x * 1e-3;
    let mut p = Mat::<f64>::zeros(7, 7);
    for i in 0..3 {
        p[(i, i)] = km(s.initial_position_m).powi(2);
        p[(i + 3, i + 3)] = km(s.initial_velocity_mps).powi(2);
    }
    let mut nav = Mat::<f64>::zeros(6, 6);
    for i in 0..3 {
        nav[(i, i)] = km(s.nav_position_m).powi(2);
        nav[(i + 3, i + 3)] = km(s.nav_velocity_mps).powi(2);
    }
    let mut nominal = nominal_start(plan, n)?;
    let burns = plan.burn_count();
    let mut out = CellCovariance::new(burns);
    let white_nav = (3.0 * (s.nav_position_m.powi(2))).sqrt();
    let white_vel = (3.0 * (s.nav_velocity_mps.powi(2))).sqrt();
    let mut t_now = 0.0;
    for (j, (t_s, aim)) in plan.schedule().enumerate() {
        if t_s > t_now {
            p = sandwich(&coast(n, t_s - t_now), &p);
            nominal = rpod_physics::cw::propagate(n, &nominal, t_s - t_now);
            t_now = t_s;
        }
        if j + 1 == burns {
            out.set_miss(std::array::from_fn(|a| std::array::from_fn(|b| p[(a, b)])));
        }
        let b = nominal_burn(n, j, aim, &mut nominal)?;
        let (g, u) = (&b.g, b.u);
        let gates = s.gates_covariance(b.dv);
        let exec = Mat::from_fn(3, 3, |a, c| gates[a][c]);
        // The burn's own covariance: G (P + N) Gᵀ + E.
        let pxx = p.submatrix(0, 0, 6, 6).to_owned();
        let cdv = sandwich(g, &(&pxx + &nav)) + &exec;
        let ug = Mat::from_fn(1, 6, |_, c| (0..3).map(|r| u[r] * g[(r, c)]).sum());
        let m = Mat::from_fn(7, 7, |r, c| {
            let id = if r == c { 1.0 } else { 0.0 };
            match (r, c) {
                (0..3, _) => id,
                (3..6, 0..6) => id + g[(r - 3, c)],
                (3..6, _) => 0.0,
                (_, 0..6) => ug[(0, c)],
                _ => 1.0,
            }
        });
        let l = Mat::from_fn(7, 6, |r, c| match r {
            0..3 => 0.0,
            3..6 => g[(r - 3, c)],
            _ => ug[(0, c)],
        });
        let k = Mat::from_fn(7, 3, |r, c| match r {
            0..3 => 0.0,
            3..6 => f64::from(u8::from(r - 3 == c)),
            _ => u[c],
        });
        p = sandwich(&m, &p) + sandwich(&l, &nav) + sandwich(&k, &exec);
        out.push_burn(&b, &cdv);
        out.burn_nav_sigma_m.push(white_nav);
        out.burn_nav_velocity_sigma_mps.push(white_vel);
        out.burn_filter_sigma_m.push(white_nav);
    }
    out.dv_total_sigma_mps = p[(6, 6)].max(0.0).sqrt() * 1e3;
    Ok(out)
}

/// Why LinCov cannot linearize a scenario's cells, if it cannot: a drawn value (it linearizes about
/// one nominal plan) or a guidance model other than CW in some cell.
fn unlinearizable(m: &Manifest) -> Option<String> {
    for sc in &m.scenarios {
        for p in Param::ALL {
            if p != Param::DvBudgetMps && matches!(sc.specs[p.index()], Some(Spec::Drawn(_))) {
                return Some(format!(
                    "scenario[{}] (line {}) draws {} run by run: LinCov linearizes about one nominal plan (fix it, or make it a grid axis)",
                    sc.index + 1,
                    sc.line,
                    p.name()
                ));
            }
        }
    }
    None
}

/// LinCov's RMS over the burns of the navigation position error, the expectation of the runs'
/// `nav_error_position_rms_m` squared, square-rooted.
pub const NAV_RMS: &str = "nav_error_position_rms_m";

/// The columns `rpod lincov` prints.
pub const SHOWN: &[&str] = &[
    runs::CELL.name,
    runs::MANEUVER.name,
    runs::TRUTH.name,
    runs::SIZE_KM.name,
    runs::IMPULSES.name,
    "dv_total_nominal_mps",
    "dv_total_sigma_mps",
    "miss_sigma_m",
    "zero_burns",
    crate::schema::navigation::SENSOR.name,
    NAV_RMS,
];

/// LinCov of every cell of `m`: `lincov.parquet`'s rows. Refused (bad input) where a cell cannot be
/// linearized, naming it.
pub fn frame(m: &Manifest) -> Result<DataFrame> {
    let bad = |msg: String| -> Error { InputError::new(msg).in_file(&m.path).into() };
    if let Some(why) = unlinearizable(m) {
        return Err(bad(why));
    }
    let mut c = Columns {
        fingerprint: m.fingerprint(),
        ..Default::default()
    };
    for (sc, sp) in m.scenarios.iter().zip(m.spans()) {
        for local in 0..sp.cells {
            let cell = sp.first_cell + local;
            // No value LinCov takes is drawn: the cell's known values are its run's.
            let (spec, extras) =
                crate::sweep::run::resolve_watched(sc, local, StreamSeeds::single(0))
                    .map_err(|e| bad(format!("cell {cell}: {e}")))?;
            if spec.guidance != GuidanceModel::Cw {
                return Err(bad(format!(
                    "cell {cell} (scenario[{}], line {}) is guided by {}: LinCov propagates CW guidance in CW dynamics only",
                    sc.index + 1,
                    sc.line,
                    spec.guidance.name()
                )));
            }
            let (plan, n) = (spec.plan(), spec.mean_motion_rad_s());
            let cov = match &extras.navigation {
                Some(nav) => filtered::propagate(&plan, n, &spec.sigmas, &nav.nav_spec()),
                None => propagate(&plan, n, &spec.sigmas),
            }
            .map_err(|e| bad(format!("cell {cell}: {e}")))?;
            c.push(
                cell,
                sc.index,
                &spec,
                extras.navigation.map(|n| n.sensor.name()),
                cov,
            );
        }
    }
    c.frame()
}

/// Writes `lincov.parquet` into `dir` (creating it where it is not there) and returns it. A folder
/// holding the dataset of another manifest is refused.
pub fn write(m: &Manifest, dir: &Path) -> Result<DataFrame> {
    let ds = Dataset::new(dir);
    if let Some((other, _)) = ds.stored_manifest()? {
        if other.fingerprint() != m.fingerprint() {
            return Err(Conflict::OtherExperiment {
                dir: dir.to_path_buf(),
                name: other.name,
            }
            .into());
        }
    }
    let mut df = frame(m)?;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    write_frame(&ds.lincov_path(), &mut df)?;
    Ok(df)
}

/// `lincov.parquet`'s columns as they are gathered.
#[derive(Default)]
struct Columns {
    /// The manifest's fingerprint, so that a figure sets LinCov beside its own Monte Carlo only.
    fingerprint: String,
    cell: Vec<u32>,
    scenario: Vec<u32>,
    maneuver: Vec<&'static str>,
    truth: Vec<&'static str>,
    altitude_km: Vec<f64>,
    size_km: Vec<Option<f64>>,
    impulses: Vec<u32>,
    span_s: Vec<Option<f64>>,
    miss_sigma_m: Vec<f64>,
    dv_total_sigma_mps: Vec<f64>,
    dv_total_nominal_mps: Vec<f64>,
    zero_burns: Vec<u32>,
    burn_sigma: Vec<Series>,
    burn_nominal: Vec<Series>,
    sensor: Vec<Option<&'static str>>,
    nav_rms: Vec<f64>,
    burn_nav: Vec<Series>,
    burn_nav_velocity: Vec<Series>,
    burn_filter: Vec<Series>,
}

impl Columns {
    fn push(
        &mut self,
        cell: u64,
        scenario: usize,
        spec: &RunSpec,
        sensor: Option<&'static str>,
        cov: CellCovariance,
    ) {
        let k = cov.burn_nav_sigma_m.len().max(1) as f64;
        let ms = cov.burn_nav_sigma_m.iter().map(|s| s * s).sum::<f64>() / k;
        self.sensor.push(sensor);
        self.nav_rms.push(ms.sqrt());
        let series = |v: &[f64]| Series::new(PlSmallStr::EMPTY, v);
        self.burn_nav.push(series(&cov.burn_nav_sigma_m));
        self.burn_nav_velocity
            .push(series(&cov.burn_nav_velocity_sigma_mps));
        self.burn_filter.push(series(&cov.burn_filter_sigma_m));
        self.cell.push(cell as u32);
        self.scenario.push(scenario as u32);
        self.maneuver.push(spec.maneuver.name());
        self.truth.push(spec.truth.name());
        self.altitude_km.push(spec.orbit.altitude_km);
        self.size_km.push(spec.shape.size_km());
        self.impulses.push(spec.impulses);
        self.span_s.push(spec.shape.span_s());
        self.miss_sigma_m.push(cov.miss_sigma_m);
        self.dv_total_sigma_mps.push(cov.dv_total_sigma_mps);
        self.dv_total_nominal_mps.push(cov.dv_total_nominal_mps);
        self.zero_burns.push(cov.zero_burns);
        self.burn_sigma
            .push(Series::new(PlSmallStr::EMPTY, cov.burn_dv_sigma_mps));
        self.burn_nominal
            .push(Series::new(PlSmallStr::EMPTY, cov.burn_dv_nominal_mps));
    }

    fn frame(self) -> Result<DataFrame> {
        let list = |name: &str, v: Vec<Series>| -> Column {
            let l: ListChunked = v.into_iter().map(Some).collect();
            l.into_series().with_name(name.into()).into_column()
        };
        let h = self.cell.len();
        Ok(DataFrame::new(
            h,
            vec![
                Column::new(runs::CELL.name.into(), self.cell),
                Column::new(runs::SCENARIO.name.into(), self.scenario),
                Column::new(runs::MANEUVER.name.into(), self.maneuver),
                Column::new(runs::TRUTH.name.into(), self.truth),
                Column::new(runs::ALTITUDE_KM.name.into(), self.altitude_km),
                Column::new(runs::SIZE_KM.name.into(), self.size_km),
                Column::new(runs::IMPULSES.name.into(), self.impulses),
                Column::new(runs::SPAN_S.name.into(), self.span_s),
                Column::new("miss_sigma_m".into(), self.miss_sigma_m),
                Column::new("dv_total_sigma_mps".into(), self.dv_total_sigma_mps),
                Column::new("dv_total_nominal_mps".into(), self.dv_total_nominal_mps),
                Column::new("zero_burns".into(), self.zero_burns),
                list("burn_dv_sigma_mps", self.burn_sigma),
                list("burn_dv_nominal_mps", self.burn_nominal),
                Column::new(crate::schema::navigation::SENSOR.name.into(), self.sensor),
                Column::new(NAV_RMS.into(), self.nav_rms),
                list("burn_nav_sigma_m", self.burn_nav),
                list("burn_nav_velocity_sigma_mps", self.burn_nav_velocity),
                list("burn_filter_sigma_m", self.burn_filter),
                Column::new(
                    "manifest_fingerprint".into(),
                    vec![self.fingerprint.as_str(); h],
                ),
            ],
        )?)
    }
}
