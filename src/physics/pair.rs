//! A target and a chaser propagated together through a force model: the target's inertial state and
//! the chaser's state relative to it (inertial axes), integrated as one system by Dormand–Prince
//! 8(5,3). The relative state is integrated as such, with its error measured against its own size,
//! so that a separation of metres keeps its precision beside an orbit of thousands of kilometres.

use super::forces::{Body, ForceModel, ForceTerm};
use super::ode::{Dop853, Dynamics, OdeError};
use super::{InertialState, Vec3};

/// The target's inertial state and the chaser's, the latter as an offset from the target.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PairState {
    /// The target.
    pub target: InertialState,
    /// The chaser's position minus the target's (km, inertial axes).
    pub offset_r_km: Vec3,
    /// The chaser's velocity minus the target's (km/s, inertial axes).
    pub offset_v_kmps: Vec3,
}

impl PairState {
    /// The chaser's inertial state.
    pub fn chaser(&self) -> InertialState {
        InertialState::new(
            self.target.r_km + self.offset_r_km,
            self.target.v_kmps + self.offset_v_kmps,
        )
    }

    fn to_array(self) -> [f64; 12] {
        let mut y = [0.0; 12];
        for (k, v) in [
            self.target.r_km,
            self.target.v_kmps,
            self.offset_r_km,
            self.offset_v_kmps,
        ]
        .iter()
        .enumerate()
        {
            y[3 * k..3 * k + 3].copy_from_slice(&v.to_array());
        }
        y
    }

    fn from_array(y: &[f64; 12]) -> PairState {
        let v = |k: usize| Vec3::new(y[3 * k], y[3 * k + 1], y[3 * k + 2]);
        PairState {
            target: InertialState::new(v(0), v(1)),
            offset_r_km: v(2),
            offset_v_kmps: v(3),
        }
    }
}

/// Why a pair's propagation stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PairError {
    /// The chaser's altitude went below the floor at an integration step, at this radius (km).
    BelowFloor {
        /// The chaser's radius at that step.
        radius_km: f64,
    },
    /// The integrator failed.
    Integration(OdeError),
}

/// The target and the chaser under one force model, each with its own body (drag coefficient).
#[derive(Clone, Copy, Debug)]
pub struct Pair {
    /// The forces.
    pub forces: ForceModel,
    /// The target's body.
    pub target: Body,
    /// The chaser's body.
    pub chaser: Body,
    /// The integrator and its tolerances.
    pub integrator: Dop853,
    /// The chaser's radius below which it has hit the Earth (km).
    pub floor_km: f64,
}

impl Dynamics<12> for Pair {
    #[inline(always)]
    fn rate(&self, _t: f64, y: &[f64; 12]) -> [f64; 12] {
        let s = PairState::from_array(y);
        let c = s.chaser();
        let a_t = self
            .forces
            .acceleration(s.target.r_km, s.target.v_kmps, &self.target);
        let a_c = self.forces.acceleration(c.r_km, c.v_kmps, &self.chaser);
        let d = a_c - a_t;
        let (vt, dv) = (s.target.v_kmps, s.offset_v_kmps);
        [
            vt.x, vt.y, vt.z, a_t.x, a_t.y, a_t.z, dv.x, dv.y, dv.z, d.x, d.y, d.z,
        ]
    }

    /// Each component against its vector's length.
    #[inline(always)]
    fn magnitudes(&self, y: &[f64; 12]) -> [f64; 12] {
        let mut m = [0.0; 12];
        for k in (0..12).step_by(3) {
            let n = (y[k] * y[k] + y[k + 1] * y[k + 1] + y[k + 2] * y[k + 2]).sqrt();
            m[k..k + 3].fill(n);
        }
        m
    }
}

/// The relative tolerance truths integrate at. Every Δv comes out within 1e-4 relative (or 1 µm/s) of
/// the same world integrated at 1e-12 (tested over circles and intercepts, 4 to 64 burns, 1 to 300 km,
/// J2, zonal and drag, circular and eccentric targets). On NMCs and forced circles of 1 to 100 km
/// with 4 to 64 burns under J2 and drag, 1e-7 keeps the worst error at a tenth of that allowance
/// (1e-8: 1.3 %), and a leg of a sixteenth of a revolution takes one step rather than two.
pub const RTOL: f64 = 1e-7;
/// The absolute tolerance (km, km/s): a micrometre, a micrometre a second.
pub const ATOL: f64 = 1e-12;

impl Pair {
    /// The Earth's `forces` on target and chaser, integrated at [`RTOL`], the floor at the surface.
    pub fn earth(forces: ForceModel, target: Body, chaser: Body) -> Pair {
        Pair {
            forces,
            target,
            chaser,
            integrator: Dop853::new(RTOL, ATOL),
            floor_km: super::consts::R_EARTH_KM,
        }
    }

    /// The target's acceleration in state `s` (for its Hill frame's rotation rate).
    pub fn target_acceleration(&self, s: &PairState) -> Vec3 {
        self.forces
            .acceleration(s.target.r_km, s.target.v_kmps, &self.target)
    }

    /// The pair propagated by `dt_s`; fails where the chaser goes below the floor at a step.
    pub fn propagate(&self, s: &PairState, dt_s: f64) -> Result<PairState, PairError> {
        self.propagate_from(s, dt_s, None).map(|(s, _)| s)
    }

    /// [`Pair::propagate`] from a first step of `first_step` (the last leg's proposal, say), giving
    /// the step the next leg may start from. Inlined, so that the sweep's AVX2 build reaches it.
    #[inline(always)]
    pub fn propagate_from(
        &self,
        s: &PairState,
        dt_s: f64,
        first_step: Option<f64>,
    ) -> Result<(PairState, f64), PairError> {
        let floor2 = self.floor_km * self.floor_km;
        let mut low = None;
        let end = self.integrator.integrate_observed(
            self,
            0.0,
            s.to_array(),
            dt_s,
            first_step,
            |_, y| {
                let c = Vec3::new(y[0] + y[6], y[1] + y[7], y[2] + y[8]);
                let below = c.norm2() < floor2;
                if below {
                    low = Some(c.norm());
                }
                !below
            },
        );
        match (end, low) {
            (_, Some(radius_km)) => Err(PairError::BelowFloor { radius_km }),
            (Ok(i), None) => Ok((PairState::from_array(&i.y), i.next_step)),
            (Err(e), None) => Err(PairError::Integration(e)),
        }
    }
}
