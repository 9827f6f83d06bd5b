//! The world a plan is flown in: exact two-body motion of target and chaser (about a circular
//! equatorial target in closed form, [`TwoBody`], or about any target orbit, [`Kepler`]), target and
//! chaser integrated through a force model ([`Perturbed`]: J2, zonal harmonics, drag), or CW
//! dynamics itself ([`Linear`], which gives the ideal cost of a plan, with no model mismatch).

use crate::physics::consts::{MU_EARTH_KM3_S2, R_EARTH_KM};
use crate::physics::cw::CwStm;
use crate::physics::frames::{CircularFrame, CircularTarget};
use crate::physics::kepler::{self, AngleHint, CoastError, KeplerError};
use crate::physics::ode::OdeError;
use crate::physics::pair::{Pair, PairError, PairState, TargetTrack};
use crate::physics::{HillFrame, HillState, InertialState, Vec3};

/// Why a flight stopped early.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Failure {
    /// The chaser's conic dips below the Earth's surface on leg `leg` (0-based), to `min_radius_km`.
    BelowSurface {
        /// The leg (0-based).
        leg: usize,
        /// The lowest radius reached (km).
        min_radius_km: f64,
    },
    /// The propagation of leg `leg` failed.
    Propagation {
        /// The leg (0-based).
        leg: usize,
        /// Why.
        error: KeplerError,
    },
    /// Guidance had no solution at burn `burn`.
    Guidance {
        /// The burn (0-based).
        burn: usize,
        /// Why.
        error: crate::physics::cw::GuidanceError,
    },
    /// A burn or state was not finite at burn `burn`.
    NonFinite {
        /// The burn (0-based).
        burn: usize,
    },
    /// The numerical integration of leg `leg` failed.
    Integration {
        /// The leg (0-based).
        leg: usize,
        /// Why.
        error: OdeError,
    },
}

impl Failure {
    /// The failure of leg `leg` whose coast failed so.
    pub(crate) fn of_coast(e: CoastError, leg: usize) -> Failure {
        match e {
            CoastError::Kepler(error) => Failure::Propagation { leg, error },
            CoastError::BelowFloor { min_radius_km } => {
                Failure::BelowSurface { leg, min_radius_km }
            }
        }
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::BelowSurface { leg, min_radius_km } => write!(
                f,
                "leg {} passes {:.1} km below the surface (radius {:.1} km)",
                leg + 1,
                R_EARTH_KM - min_radius_km,
                min_radius_km
            ),
            Failure::Propagation { leg, error } => write!(f, "leg {}: {error}", leg + 1),
            Failure::Guidance { burn, error } => write!(f, "burn {}: {error}", burn + 1),
            Failure::NonFinite { burn } => write!(f, "burn {}: non-finite state", burn + 1),
            Failure::Integration { leg, error } => write!(f, "leg {}: {error}", leg + 1),
        }
    }
}

/// A world in which the chaser coasts and burns; it reports the true relative state.
pub trait Truth {
    /// Places the chaser at `initial` at t = 0.
    fn reset(&mut self, initial: HillState);
    /// Coasts both spacecraft to `t_s`, as leg number `leg`.
    fn coast_to(&mut self, t_s: f64, leg: usize) -> Result<(), Failure>;
    /// The chaser's true state relative to the target, in the Hill frame.
    fn hill(&self) -> HillState;
    /// An instantaneous velocity change, given in Hill axes.
    fn apply_dv(&mut self, dv_hill_kmps: Vec3);
}

/// Two-body truth: a circular target (closed form) and the chaser propagated exactly by Kepler.
#[derive(Clone, Debug)]
pub struct TwoBody {
    target: CircularTarget,
    chaser: InertialState,
    frame: CircularFrame,
    clock: LegClock,
    floor_km: f64,
}

/// The time a two-body flight has reached, and the target's phase advance over the last leg length:
/// it steps the phase (by angle addition) and gives the chaser's Kepler solve its first guess, so that
/// equal legs cost no libm call.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LegClock {
    pub t_s: f64,
    step: Option<(f64, AngleHint)>,
}

impl LegClock {
    /// The coast to `t_s` at mean motion `n_rad_s`: its length and the target's phase advance over it.
    /// A leg within 1e-12 of the last one's length (schedules give k T / N, whose differences vary in
    /// the last bits) is flown as exactly that length, so that it reuses the phase step, and no libm
    /// call is made.
    #[inline(always)]
    pub fn step_to(&mut self, t_s: f64, n_rad_s: f64) -> (f64, AngleHint) {
        let dt = t_s - self.t_s;
        match self.step {
            Some((d, h)) if (dt - d).abs() <= 1e-12 * d => (d, h),
            _ => {
                let h = AngleHint::new(n_rad_s * dt);
                self.step = Some((dt, h));
                (dt, h)
            }
        }
    }
}

impl TwoBody {
    /// Two-body truth about a target on `target`'s circle.
    pub fn new(target: CircularTarget) -> Self {
        TwoBody {
            target,
            chaser: target.state_at(0.0),
            frame: target.circular_frame(0.0, 1.0),
            clock: LegClock::default(),
            floor_km: R_EARTH_KM,
        }
    }
    /// The chaser's inertial state.
    pub fn chaser(&self) -> InertialState {
        self.chaser
    }
    /// The target's Hill frame now.
    pub fn frame(&self) -> &CircularFrame {
        &self.frame
    }
}

impl Truth for TwoBody {
    fn reset(&mut self, initial: HillState) {
        self.clock.t_s = 0.0;
        self.frame = self.target.circular_frame(0.0, 1.0);
        self.chaser = self.frame.to_inertial(&initial);
    }

    #[inline(always)]
    fn coast_to(&mut self, t_s: f64, leg: usize) -> Result<(), Failure> {
        let (dt, h) = self.clock.step_to(t_s, self.target.mean_motion_rad_s);
        self.chaser = kepler::coast(MU_EARTH_KM3_S2, &self.chaser, dt, Some(h), self.floor_km)
            .map_err(|e| Failure::of_coast(e, leg))?;
        self.clock.t_s = t_s;
        self.frame = self.frame.advanced(h.sin, h.cos);
        Ok(())
    }

    #[inline(always)]
    fn hill(&self) -> HillState {
        self.frame.to_hill(&self.chaser)
    }

    #[inline(always)]
    fn apply_dv(&mut self, dv_hill_kmps: Vec3) {
        self.chaser.v_kmps += self.frame.vector_to_inertial(dv_hill_kmps);
    }
}

/// CW dynamics as the truth: the relative state moves by the CW state-transition matrix.
#[derive(Clone, Debug)]
pub struct Linear {
    n_rad_s: f64,
    state: HillState,
    t_s: f64,
    cached: Option<(f64, CwStm)>,
}

impl Linear {
    /// CW dynamics of mean motion `n_rad_s`.
    pub fn new(n_rad_s: f64) -> Self {
        Linear {
            n_rad_s,
            state: HillState::default(),
            t_s: 0.0,
            cached: None,
        }
    }
}

impl Truth for Linear {
    fn reset(&mut self, initial: HillState) {
        self.state = initial;
        self.t_s = 0.0;
    }

    fn coast_to(&mut self, t_s: f64, _leg: usize) -> Result<(), Failure> {
        let dt = t_s - self.t_s;
        // Borrowed, not copied: the matrix is 36 numbers.
        let stm = match &self.cached {
            Some((d, stm)) if *d == dt => stm,
            _ => &self.cached.insert((dt, CwStm::new(self.n_rad_s, dt))).1,
        };
        self.state = stm.propagate(&self.state);
        self.t_s = t_s;
        Ok(())
    }

    fn hill(&self) -> HillState {
        self.state
    }

    fn apply_dv(&mut self, dv_hill_kmps: Vec3) {
        self.state.rhodot_kmps += dv_hill_kmps;
    }
}

/// Two-body truth about any target orbit: target and chaser each propagated exactly by Kepler's
/// equation, the relative state formed from the two at every burn in the target's Hill frame.
#[derive(Clone, Debug)]
pub struct Kepler {
    target0: InertialState,
    target: InertialState,
    chaser: InertialState,
    t_s: f64,
    floor_km: f64,
}

impl Kepler {
    /// Two-body truth about a target in state `target0` at t = 0.
    pub fn new(target0: InertialState) -> Self {
        Kepler {
            target0,
            target: target0,
            chaser: target0,
            t_s: 0.0,
            floor_km: R_EARTH_KM,
        }
    }
}

impl Truth for Kepler {
    fn reset(&mut self, initial: HillState) {
        self.t_s = 0.0;
        self.target = self.target0;
        self.chaser = HillFrame::of_target(self.target0).to_inertial(&initial);
    }

    fn coast_to(&mut self, t_s: f64, leg: usize) -> Result<(), Failure> {
        let dt = t_s - self.t_s;
        self.chaser = kepler::coast(MU_EARTH_KM3_S2, &self.chaser, dt, None, self.floor_km)
            .map_err(|e| Failure::of_coast(e, leg))?;
        // From t = 0 each time, so that the target's errors do not add up leg by leg.
        self.target = kepler::propagate(MU_EARTH_KM3_S2, &self.target0, t_s)
            .map_err(|error| Failure::Propagation { leg, error })?;
        self.t_s = t_s;
        Ok(())
    }

    fn hill(&self) -> HillState {
        HillFrame::of_target(self.target).to_hill(&self.chaser)
    }

    fn apply_dv(&mut self, dv_hill_kmps: Vec3) {
        self.chaser.v_kmps += HillFrame::of_target(self.target).vector_to_inertial(dv_hill_kmps);
    }
}

/// Target and chaser integrated together through a force model ([`Pair`]): the Hill frame at every
/// burn is the target's true one, turning at the rate its true acceleration gives.
#[derive(Clone, Debug)]
pub struct Perturbed {
    pair: Pair,
    target0: InertialState,
    state: PairState,
    /// The target's Hill frame now (a burn changes only the chaser).
    frame: HillFrame,
    t_s: f64,
    /// Where the next leg's integration starts: the last one's proposed step (a twentieth of the
    /// target's period for the first leg, about what the tolerance allows).
    step_s: Option<f64>,
    first_step_s: f64,
    /// The target's path over the plan's legs, where it is shared with other runs.
    track: Option<std::sync::Arc<TargetTrack>>,
}

impl Perturbed {
    /// The world of `pair` about a target in state `target0` at t = 0.
    pub fn new(pair: Pair, target0: InertialState) -> Self {
        let state = PairState {
            target: target0,
            ..Default::default()
        };
        let a = -pair.forces.point_mass.mu / (2.0 * target0.energy(pair.forces.point_mass.mu));
        let period = std::f64::consts::TAU * (a * a * a / pair.forces.point_mass.mu).sqrt();
        let first_step_s = if period.is_finite() {
            period / 20.0
        } else {
            60.0
        };
        Perturbed {
            pair,
            target0,
            state,
            frame: Self::frame_of(&pair, &state),
            t_s: 0.0,
            step_s: Some(first_step_s),
            first_step_s,
            track: None,
        }
    }

    /// The first step a numerical flight about this target starts from: a twentieth of its period.
    pub fn first_step_s(&self) -> f64 {
        self.first_step_s
    }

    /// This world with the chaser flown beside `track` (the same target's, from the same start),
    /// leg by leg, integrating only itself; a leg whose steps do not hold the chaser's error within
    /// the tolerance is integrated as a pair.
    pub fn with_track(self, track: std::sync::Arc<TargetTrack>) -> Self {
        Perturbed {
            track: Some(track),
            ..self
        }
    }

    fn frame_of(pair: &Pair, s: &PairState) -> HillFrame {
        HillFrame::of_accelerated_target(s.target, pair.target_acceleration(s))
    }

    /// The target's Hill frame now.
    pub fn frame(&self) -> HillFrame {
        self.frame
    }

    /// Both spacecraft now.
    pub fn state(&self) -> &PairState {
        &self.state
    }
}

impl Truth for Perturbed {
    fn reset(&mut self, initial: HillState) {
        self.t_s = 0.0;
        self.step_s = Some(self.first_step_s);
        self.state = PairState {
            target: self.target0,
            ..Default::default()
        };
        self.frame = Self::frame_of(&self.pair, &self.state);
        (self.state.offset_r_km, self.state.offset_v_kmps) = self.frame.hill_to_offset(&initial);
    }

    #[inline(always)]
    fn coast_to(&mut self, t_s: f64, leg: usize) -> Result<(), Failure> {
        let below = |radius_km| Failure::BelowSurface {
            leg,
            min_radius_km: radius_km,
        };
        if let Some(l) = self.track.as_ref().and_then(|t| t.legs.get(leg)) {
            if l.t0 == self.t_s && l.t1 == t_s {
                match self.pair.propagate_on_track(&self.state, l) {
                    Some(Ok(s)) => {
                        self.state = s;
                        self.frame = Self::frame_of(&self.pair, &self.state);
                        self.t_s = t_s;
                        return Ok(());
                    }
                    Some(Err(PairError::BelowFloor { radius_km })) => return Err(below(radius_km)),
                    Some(Err(PairError::Integration(error))) => {
                        return Err(Failure::Integration { leg, error });
                    }
                    None => {} // the chaser needs steps of its own: the pair, below
                }
            }
        }
        let step;
        (self.state, step) = self
            .pair
            .propagate_from(&self.state, t_s - self.t_s, self.step_s)
            .map_err(|e| match e {
                PairError::BelowFloor { radius_km } => Failure::BelowSurface {
                    leg,
                    min_radius_km: radius_km,
                },
                PairError::Integration(error) => Failure::Integration { leg, error },
            })?;
        self.step_s = Some(step);
        self.frame = Self::frame_of(&self.pair, &self.state);
        self.t_s = t_s;
        Ok(())
    }

    fn hill(&self) -> HillState {
        self.frame
            .offset_to_hill(self.state.offset_r_km, self.state.offset_v_kmps)
    }

    fn apply_dv(&mut self, dv_hill_kmps: Vec3) {
        self.state.offset_v_kmps += self.frame.vector_to_inertial(dv_hill_kmps);
    }
}
