//! What one run flies: the waypoints and burn schedule of the four maneuvers of the interface.

use crate::Vec3;
use std::f64::consts::TAU;

/// What a run flies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ManeuverKind {
    /// Natural motion circumnavigation rho(t) = b (cos nt, -2 sin nt, 0).
    Nmc,
    /// Forced circle rho(t) = b (cos nt, -sin nt, 0).
    ForcedCircle,
    /// CW transfer to the goal, re-targeted at every burn with the time that remains.
    InterceptCw,
    /// Forced straight line from start to goal through N equally spaced points.
    InterceptLine,
}

impl ManeuverKind {
    /// Every maneuver.
    pub const ALL: [ManeuverKind; 4] = [
        ManeuverKind::Nmc,
        ManeuverKind::ForcedCircle,
        ManeuverKind::InterceptCw,
        ManeuverKind::InterceptLine,
    ];

    /// The manifest's name of the maneuver.
    #[inline]
    pub fn name(self) -> &'static str {
        match self {
            ManeuverKind::Nmc => "nmc",
            ManeuverKind::ForcedCircle => "forced-circle",
            ManeuverKind::InterceptCw => "intercept-cw",
            ManeuverKind::InterceptLine => "intercept-line",
        }
    }

    /// The maneuver of that name.
    #[inline]
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == s)
    }

    /// Whether it circles the target (NMC or forced circle) rather than intercepting a point.
    #[inline]
    pub fn is_circumnavigation(self) -> bool {
        matches!(self, ManeuverKind::Nmc | ManeuverKind::ForcedCircle)
    }

    /// The fewest burns a revolution (circles) or burns (intercepts) the maneuver is defined for.
    /// Circles need legs shorter than half a revolution: CW targeting is singular cross-track at T/2.
    #[inline]
    pub fn min_impulses(self) -> u32 {
        if self.is_circumnavigation() { 3 } else { 1 }
    }
}

/// Where a burn sends the chaser.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Aim {
    /// Reach `rho_km` after `dt_s` (CW targeting).
    Reach {
        /// The point aimed at, Hill axes.
        rho_km: Vec3,
        /// The time to reach it.
        dt_s: f64,
    },
    /// Null the relative velocity.
    Stop,
}

/// A maneuver with its numbers: enough to give every burn's time and aim without allocating.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Plan {
    /// An NMC or forced circle: N waypoints a revolution over R revolutions.
    Circle {
        /// NMC or forced circle.
        kind: ManeuverKind,
        /// The radial semi-axis b.
        size_km: f64,
        /// The target's mean motion.
        n_rad_s: f64,
        /// Waypoints (burns) a revolution.
        impulses: u32,
        /// Revolutions flown.
        revolutions: u32,
        /// sin and cos of the first two waypoints' angles.
        steps: CircleSteps,
        /// An NMC's cross-track motion c sin(nt + φ), where it has one.
        cross_track: Option<CrossTrack>,
    },
    /// A CW or straight-line intercept of `goal_km` from `start_km` over `span_s`.
    Intercept {
        /// CW transfer or forced line.
        kind: ManeuverKind,
        /// The start, at rest in the Hill frame.
        start_km: Vec3,
        /// The goal.
        goal_km: Vec3,
        /// The time to reach it.
        span_s: f64,
        /// Re-targeting burns (one braking burn follows).
        impulses: u32,
    },
}

/// sin and cos of 2π/N and 2·2π/N, the angles of a circle of N waypoints' first two (libm's): the
/// schedule steps the rest by angle addition. A sweep computes them once for each impulse count
/// ([`CircleSteps::for_impulses`] from the last ones) rather than once a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CircleSteps {
    impulses: u32,
    sincos: [(f64, f64); 2],
}

/// An NMC's cross-track motion z(t) = c sin(nt + φ): c and the sine and cosine of φ. With φ = 0 the
/// radial and cross-track motions are a quarter period apart (the safety ellipse: the chaser never
/// crosses the along-track axis); with φ = 90° they are in phase and it crosses it twice a
/// revolution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossTrack {
    /// The amplitude c (km).
    pub amplitude_km: f64,
    /// sin φ.
    pub sin_phase: f64,
    /// cos φ.
    pub cos_phase: f64,
}

impl CrossTrack {
    /// The motion of amplitude `amplitude_km` and phase `phase_rad`; `None` where the amplitude is 0.
    #[inline]
    pub fn new(amplitude_km: f64, phase_rad: f64) -> Option<Self> {
        (amplitude_km != 0.0).then(|| {
            let (s, c) = libm::sincos(phase_rad);
            CrossTrack {
                amplitude_km,
                sin_phase: s,
                cos_phase: c,
            }
        })
    }

    /// z at the angle whose sine and cosine are `s`, `c`: c sin(θ + φ).
    #[inline(always)]
    fn z(&self, s: f64, c: f64) -> f64 {
        self.amplitude_km * (s * self.cos_phase + c * self.sin_phase)
    }
}

impl CircleSteps {
    /// The steps of a circle of `impulses` waypoints.
    #[inline]
    pub fn new(impulses: u32) -> Self {
        let d = TAU / impulses as f64;
        CircleSteps {
            impulses,
            sincos: [libm::sincos(d), libm::sincos(2.0 * d)],
        }
    }

    /// The steps of `impulses` waypoints: `last`'s where they are for that count (kept by a caller
    /// that flies many plans), else new ones, which `last` then keeps.
    #[inline(always)]
    pub fn for_impulses(last: &mut Option<CircleSteps>, impulses: u32) -> CircleSteps {
        match *last {
            Some(s) if s.impulses == impulses => s,
            _ => *last.insert(CircleSteps::new(impulses)),
        }
    }
}

impl Plan {
    /// An NMC or forced circle (`kind`) of size `size_km` about a target of mean motion `n_rad_s`,
    /// `impulses` waypoints a revolution over `revolutions`.
    #[inline]
    pub fn circle(
        kind: ManeuverKind,
        size_km: f64,
        n_rad_s: f64,
        impulses: u32,
        revolutions: u32,
    ) -> Plan {
        Plan::Circle {
            kind,
            size_km,
            n_rad_s,
            impulses,
            revolutions,
            steps: CircleSteps::new(impulses),
            cross_track: None,
        }
    }

    /// This circle with the cross-track motion `cross` (an NMC's).
    #[inline]
    pub fn with_cross_track(self, cross: Option<CrossTrack>) -> Plan {
        match self {
            Plan::Circle { .. } if cross.is_none() => self,
            Plan::Circle {
                kind,
                size_km,
                n_rad_s,
                impulses,
                revolutions,
                steps,
                ..
            } => Plan::Circle {
                kind,
                size_km,
                n_rad_s,
                impulses,
                revolutions,
                steps,
                cross_track: cross,
            },
            other => other,
        }
    }

    /// The maneuver planned.
    #[inline]
    pub fn kind(&self) -> ManeuverKind {
        match *self {
            Plan::Circle { kind, .. } | Plan::Intercept { kind, .. } => kind,
        }
    }

    /// Length of one leg (s).
    #[inline]
    pub fn leg_s(&self) -> f64 {
        match *self {
            Plan::Circle {
                n_rad_s, impulses, ..
            } => TAU / n_rad_s / impulses as f64,
            Plan::Intercept {
                span_s, impulses, ..
            } => span_s / impulses as f64,
        }
    }

    /// Burns the plan makes: N·R for circles, N + 1 for intercepts.
    #[inline]
    pub fn burn_count(&self) -> usize {
        match *self {
            Plan::Circle {
                impulses,
                revolutions,
                ..
            } => (impulses * revolutions) as usize,
            Plan::Intercept { impulses, .. } => impulses as usize + 1,
        }
    }

    /// Waypoint k of a circumnavigation (at t_k = k T / N).
    #[inline]
    pub fn waypoint_km(&self, k: usize) -> Vec3 {
        match *self {
            Plan::Circle {
                kind,
                size_km,
                impulses,
                steps,
                cross_track,
                ..
            } => {
                // The angle of waypoint k modulo a revolution: the last one is exactly the first.
                let k = k % impulses as usize;
                let (s, c) = match k {
                    0 => (0.0, 1.0), // libm's sincos(0), without the call
                    1 => steps.sincos[0],
                    _ => libm::sincos(TAU * k as f64 / impulses as f64),
                };
                let along = if kind == ManeuverKind::Nmc {
                    -2.0
                } else {
                    -1.0
                };
                let z = cross_track.map_or(0.0, |x| x.z(s, c));
                Vec3::new(size_km * c, along * size_km * s, z)
            }
            Plan::Intercept {
                start_km,
                goal_km,
                impulses,
                ..
            } => start_km + (goal_km - start_km) * (k as f64 / impulses as f64),
        }
    }

    /// The starting position, and where the initial velocity aims (`None`: at rest in the Hill frame).
    #[inline]
    pub fn start(&self) -> (Vec3, Option<Aim>) {
        match *self {
            Plan::Circle { .. } => (
                self.waypoint_km(0),
                Some(Aim::Reach {
                    rho_km: self.waypoint_km(1),
                    dt_s: self.leg_s(),
                }),
            ),
            Plan::Intercept { start_km, .. } => (start_km, None),
        }
    }

    /// Burn j (0-based): its time and aim.
    #[inline]
    pub fn burn(&self, j: usize) -> (f64, Aim) {
        self.burn_with_leg(j, self.leg_s())
    }

    /// [`Plan::burn`] given the plan's [`Plan::leg_s`].
    #[inline(always)]
    fn burn_with_leg(&self, j: usize, leg: f64) -> (f64, Aim) {
        match *self {
            Plan::Circle { .. } => {
                let k = j + 1;
                (
                    k as f64 * leg,
                    Aim::Reach {
                        rho_km: self.waypoint_km(k + 1),
                        dt_s: leg,
                    },
                )
            }
            Plan::Intercept {
                kind,
                goal_km,
                impulses,
                ..
            } => {
                let n = impulses as usize;
                let t = j as f64 * leg;
                if j == n {
                    (t, Aim::Stop)
                } else if kind == ManeuverKind::InterceptCw {
                    (
                        t,
                        Aim::Reach {
                            rho_km: goal_km,
                            dt_s: (n - j) as f64 * leg,
                        },
                    )
                } else {
                    (
                        t,
                        Aim::Reach {
                            rho_km: self.waypoint_km(j + 1),
                            dt_s: leg,
                        },
                    )
                }
            }
        }
    }

    /// Where the chaser should be at the last burn, before it: the miss is measured against it.
    #[inline]
    pub fn final_point_km(&self) -> Vec3 {
        match *self {
            Plan::Circle {
                impulses,
                revolutions,
                ..
            } => self.waypoint_km((impulses * revolutions) as usize),
            Plan::Intercept { goal_km, .. } => goal_km,
        }
    }
}

/// The burns of a plan in order, as [`Plan::burn`] gives them, but stepping a circle's waypoint angle
/// by angle addition instead of a libm call a burn.
pub struct Schedule<'a> {
    plan: &'a Plan,
    j: usize,
    burns: usize,
    /// The plan's [`Plan::leg_s`], computed once (two divisions a burn were a stall).
    leg: f64,
    /// sin and cos of one leg's angle 2 pi / N, and of the next aim's angle.
    step: (f64, f64),
    aim: (f64, f64),
}

impl Plan {
    /// The plan's burns in order, with their times and aims.
    #[inline]
    pub fn schedule(&self) -> Schedule<'_> {
        let (step, aim) = match *self {
            Plan::Circle { steps, .. } => (steps.sincos[0], steps.sincos[1]),
            Plan::Intercept { .. } => ((0.0, 1.0), (0.0, 1.0)),
        };
        Schedule {
            plan: self,
            j: 0,
            burns: self.burn_count(),
            leg: self.leg_s(),
            step,
            aim,
        }
    }
}

impl Iterator for Schedule<'_> {
    type Item = (f64, Aim);

    #[inline(always)]
    fn next(&mut self) -> Option<(f64, Aim)> {
        if self.j >= self.burns {
            return None;
        }
        let j = self.j;
        self.j += 1;
        match *self.plan {
            Plan::Circle {
                kind,
                size_km,
                cross_track,
                ..
            } => {
                let leg = self.leg;
                let (s, c) = self.aim;
                let along = if kind == ManeuverKind::Nmc {
                    -2.0
                } else {
                    -1.0
                };
                let z = match cross_track {
                    None => 0.0,
                    Some(x) => x.z(s, c),
                };
                let rho_km = Vec3::new(size_km * c, along * size_km * s, z);
                let (ss, cs) = self.step;
                self.aim = (s * cs + c * ss, c * cs - s * ss);
                Some(((j + 1) as f64 * leg, Aim::Reach { rho_km, dt_s: leg }))
            }
            Plan::Intercept { .. } => Some(self.plan.burn_with_leg(j, self.leg)),
        }
    }
}
