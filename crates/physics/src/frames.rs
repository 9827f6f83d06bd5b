//! Inertial and Hill (LVLH) states as distinct types, and the frame that converts between them.
//!
//! Hill frame: x radial (along the target's position), z along the target's orbital angular momentum,
//! y = z × x (along-track). The relative velocity is the derivative seen in the rotating frame.

use super::consts::MU_EARTH_KM3_S2;
use super::vec3::Vec3;

/// A spacecraft's position and velocity in the Earth-centred inertial frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InertialState {
    /// Position (km).
    pub r_km: Vec3,
    /// Velocity (km/s).
    pub v_kmps: Vec3,
}

/// A chaser's position and velocity relative to the target, in the target's rotating Hill frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HillState {
    /// Position relative to the target, Hill axes (km).
    pub rho_km: Vec3,
    /// Velocity relative to the target as seen in the rotating frame (km/s).
    pub rhodot_kmps: Vec3,
}

impl InertialState {
    /// The state of position `r_km` and velocity `v_kmps`.
    #[inline]
    pub fn new(r_km: Vec3, v_kmps: Vec3) -> Self {
        InertialState { r_km, v_kmps }
    }
    /// Specific orbital energy, km^2/s^2.
    #[inline]
    pub fn energy(&self, mu: f64) -> f64 {
        0.5 * self.v_kmps.norm2() - mu / self.r_km.norm()
    }
    /// Specific angular momentum vector, km^2/s.
    #[inline]
    pub fn angular_momentum(&self) -> Vec3 {
        self.r_km.cross(self.v_kmps)
    }
}

impl HillState {
    /// The relative state of position `rho_km` and velocity `rhodot_kmps`.
    #[inline]
    pub fn new(rho_km: Vec3, rhodot_kmps: Vec3) -> Self {
        HillState {
            rho_km,
            rhodot_kmps,
        }
    }
}

/// The Hill frame of a target at one instant: its axes in inertial coordinates and its angular velocity.
#[derive(Clone, Copy, Debug)]
pub struct HillFrame {
    target: InertialState,
    /// Rows: the x, y, z Hill axes expressed in the inertial frame.
    axes: [Vec3; 3],
    omega_rad_s: Vec3,
}

impl HillFrame {
    /// The Hill frame of any target on a Keplerian orbit (its rotation rate is h / r^2).
    #[inline]
    pub fn of_target(target: InertialState) -> Self {
        let r = target.r_km;
        let h = target.angular_momentum();
        let x = r.unit();
        let z = h.unit();
        let y = z.cross(x);
        HillFrame {
            target,
            axes: [x, y, z],
            omega_rad_s: h / r.norm2(),
        }
    }

    /// The Hill frame of a target whose total acceleration is `accel_kmps2`: the frame turns at
    /// ω = (|r| (a · z) / |h|) x + (|h| / |r|²) z, where the first term is zero for a central force.
    #[inline]
    pub fn of_accelerated_target(target: InertialState, accel_kmps2: Vec3) -> Self {
        let r = target.r_km;
        let h = target.angular_momentum();
        let (rn, hn) = (r.norm(), h.norm());
        let x = r / rn;
        let z = h / hn;
        let y = z.cross(x);
        let omega = x * (rn * accel_kmps2.dot(z) / hn) + z * (hn / (rn * rn));
        HillFrame {
            target,
            axes: [x, y, z],
            omega_rad_s: omega,
        }
    }

    /// The frame's angular velocity (inertial axes, rad/s).
    #[inline]
    pub fn omega_rad_s(&self) -> Vec3 {
        self.omega_rad_s
    }

    /// The relative state of a chaser offset from the target by (`dr_km`, `dv_kmps`), inertial axes.
    #[inline]
    pub fn offset_to_hill(&self, dr_km: Vec3, dv_kmps: Vec3) -> HillState {
        HillState {
            rho_km: self.rotate_in(dr_km),
            rhodot_kmps: self.rotate_in(dv_kmps - self.omega_rad_s.cross(dr_km)),
        }
    }

    /// The chaser's offset from the target (position, velocity; inertial axes) of a relative state.
    #[inline]
    pub fn hill_to_offset(&self, hill: &HillState) -> (Vec3, Vec3) {
        let dr = self.vector_to_inertial(hill.rho_km);
        let dv = self.vector_to_inertial(hill.rhodot_kmps) + self.omega_rad_s.cross(dr);
        (dr, dv)
    }

    /// The target's inertial state.
    #[inline]
    pub fn target(&self) -> InertialState {
        self.target
    }

    #[inline]
    fn rotate_in(&self, v: Vec3) -> Vec3 {
        Vec3::new(
            self.axes[0].dot(v),
            self.axes[1].dot(v),
            self.axes[2].dot(v),
        )
    }

    /// Hill-frame components of an inertial vector difference (no transport term).
    #[inline]
    pub fn vector_to_hill(&self, v: Vec3) -> Vec3 {
        self.rotate_in(v)
    }

    /// Inertial components of a Hill-frame vector (a velocity change, say: no transport term).
    #[inline]
    pub fn vector_to_inertial(&self, v: Vec3) -> Vec3 {
        self.axes[0] * v.x + self.axes[1] * v.y + self.axes[2] * v.z
    }

    /// A chaser's inertial state as a relative state in this frame.
    #[inline]
    pub fn to_hill(&self, chaser: &InertialState) -> HillState {
        let dr = chaser.r_km - self.target.r_km;
        let dv = chaser.v_kmps - self.target.v_kmps - self.omega_rad_s.cross(dr);
        HillState {
            rho_km: self.rotate_in(dr),
            rhodot_kmps: self.rotate_in(dv),
        }
    }

    /// A relative state in this frame as the chaser's inertial state.
    #[inline]
    pub fn to_inertial(&self, hill: &HillState) -> InertialState {
        let dr = self.vector_to_inertial(hill.rho_km);
        let dv = self.vector_to_inertial(hill.rhodot_kmps) + self.omega_rad_s.cross(dr);
        InertialState {
            r_km: self.target.r_km + dr,
            v_kmps: self.target.v_kmps + dv,
        }
    }
}

/// A target on a circular orbit in any plane: its Hill frame (and state) at any phase is that at t = 0
/// turned in the orbit's plane, the exact two-body solution given the phase's sine and cosine.
#[derive(Clone, Copy, Debug)]
pub struct CircularOrbit {
    radius_km: f64,
    speed_kmps: f64,
    /// The radial and along-track axes at phase zero and the orbit's normal, inertial.
    x0: Vec3,
    y0: Vec3,
    z: Vec3,
    omega_rad_s: Vec3,
}

impl CircularOrbit {
    /// The orbit of `s` about a body of `mu` if it is circular to rounding (eccentricity below 1e-13:
    /// the turned frame then stays within 2e-13 of the radius of Kepler's solution at any phase),
    /// else `None`.
    #[inline]
    pub fn of(s: &InertialState, mu: f64) -> Option<Self> {
        let (r, v) = (s.r_km.norm(), s.v_kmps.norm());
        let e_vec = (s.r_km * (v * v - mu / r) - s.v_kmps * s.r_km.dot(s.v_kmps)) * (1.0 / mu);
        if !(e_vec.norm() < 1e-13) {
            return None;
        }
        let x0 = s.r_km / r;
        let z = s.angular_momentum().unit();
        Some(CircularOrbit {
            radius_km: r,
            speed_kmps: v,
            x0,
            y0: z.cross(x0),
            z,
            omega_rad_s: z * (v / r),
        })
    }

    /// The target's Hill frame at the phase of sine `s` and cosine `c` (the phase from t = 0).
    #[inline(always)]
    pub fn frame(&self, s: f64, c: f64) -> HillFrame {
        let x = self.x0 * c + self.y0 * s;
        let y = self.y0 * c - self.x0 * s;
        HillFrame {
            target: InertialState::new(x * self.radius_km, y * self.speed_kmps),
            axes: [x, y, self.z],
            omega_rad_s: self.omega_rad_s,
        }
    }
}

/// A target on a circular orbit in the inertial x-y plane, at phase zero at t = 0.
/// Its state and Hill frame at any time are closed forms: the exact two-body solution.
#[derive(Clone, Copy, Debug)]
pub struct CircularTarget {
    /// The orbit's radius.
    pub radius_km: f64,
    /// Its mean motion.
    pub mean_motion_rad_s: f64,
}

impl CircularTarget {
    /// The circular orbit of radius `radius_km` about the Earth.
    #[inline]
    pub fn new(radius_km: f64) -> Self {
        CircularTarget {
            radius_km,
            mean_motion_rad_s: (MU_EARTH_KM3_S2 / radius_km.powi(3)).sqrt(),
        }
    }

    /// The orbit's period.
    #[inline]
    pub fn period_s(&self) -> f64 {
        std::f64::consts::TAU / self.mean_motion_rad_s
    }

    /// The target's inertial state at `t_s`.
    #[inline]
    pub fn state_at(&self, t_s: f64) -> InertialState {
        let (s, c) = libm::sincos(self.mean_motion_rad_s * t_s);
        let r = self.radius_km;
        let v = r * self.mean_motion_rad_s;
        InertialState::new(Vec3::new(r * c, r * s, 0.0), Vec3::new(-v * s, v * c, 0.0))
    }

    /// The target's Hill frame at `t_s`.
    #[inline]
    pub fn frame_at(&self, t_s: f64) -> HillFrame {
        let (s, c) = libm::sincos(self.mean_motion_rad_s * t_s);
        let r = self.radius_km;
        let v = r * self.mean_motion_rad_s;
        HillFrame {
            target: InertialState::new(Vec3::new(r * c, r * s, 0.0), Vec3::new(-v * s, v * c, 0.0)),
            axes: [
                Vec3::new(c, s, 0.0),
                Vec3::new(-s, c, 0.0),
                Vec3::new(0.0, 0.0, 1.0),
            ],
            omega_rad_s: Vec3::new(0.0, 0.0, self.mean_motion_rad_s),
        }
    }

    /// The Hill frame where the target's phase n t has sine `s` and cosine `c`, in closed form.
    #[inline]
    pub fn circular_frame(&self, s: f64, c: f64) -> CircularFrame {
        CircularFrame {
            sin: s,
            cos: c,
            radius_km: self.radius_km,
            speed_kmps: self.radius_km * self.mean_motion_rad_s,
            n_rad_s: self.mean_motion_rad_s,
        }
    }
}

/// The Hill frame of a [`CircularTarget`] at one phase: the axes are the inertial ones turned about z
/// by the phase and the rate is the constant n about z, so each conversion is a plane rotation (what
/// [`HillFrame`] gives, without its products with zeros).
#[derive(Clone, Copy, Debug)]
pub struct CircularFrame {
    sin: f64,
    cos: f64,
    radius_km: f64,
    speed_kmps: f64,
    n_rad_s: f64,
}

impl CircularFrame {
    /// The frame after the target's phase advances by an angle of sine `ds` and cosine `dc` (angle
    /// addition: no libm call).
    #[inline(always)]
    pub fn advanced(&self, ds: f64, dc: f64) -> CircularFrame {
        let (s, c) = (self.sin, self.cos);
        CircularFrame {
            sin: s * dc + c * ds,
            cos: c * dc - s * ds,
            ..*self
        }
    }

    /// A chaser's inertial state as a relative state in this frame.
    #[inline(always)]
    pub fn to_hill(&self, chaser: &InertialState) -> HillState {
        let (s, c, n) = (self.sin, self.cos, self.n_rad_s);
        let (r, v) = (chaser.r_km, chaser.v_kmps);
        let dx = r.x - self.radius_km * c;
        let dy = r.y - self.radius_km * s;
        // Velocity relative to the target, less the frame's rotation n z x dr.
        let ux = v.x + self.speed_kmps * s + n * dy;
        let uy = v.y - self.speed_kmps * c - n * dx;
        HillState {
            rho_km: Vec3::new(c * dx + s * dy, c * dy - s * dx, r.z),
            rhodot_kmps: Vec3::new(c * ux + s * uy, c * uy - s * ux, v.z),
        }
    }

    /// Inertial components of a Hill-frame vector (no transport term).
    #[inline(always)]
    pub fn vector_to_inertial(&self, h: Vec3) -> Vec3 {
        let (s, c) = (self.sin, self.cos);
        Vec3::new(c * h.x - s * h.y, s * h.x + c * h.y, h.z)
    }

    /// Hill-frame components of an inertial vector (no transport term).
    #[inline(always)]
    pub fn vector_to_hill(&self, v: Vec3) -> Vec3 {
        let (s, c) = (self.sin, self.cos);
        Vec3::new(c * v.x + s * v.y, c * v.y - s * v.x, v.z)
    }

    /// A relative state in this frame as the chaser's inertial state.
    #[inline]
    pub fn to_inertial(&self, hill: &HillState) -> InertialState {
        let (s, c, n) = (self.sin, self.cos, self.n_rad_s);
        let dr = self.vector_to_inertial(hill.rho_km);
        let u = self.vector_to_inertial(hill.rhodot_kmps);
        InertialState {
            r_km: Vec3::new(self.radius_km * c + dr.x, self.radius_km * s + dr.y, dr.z),
            v_kmps: Vec3::new(
                -self.speed_kmps * s + (u.x - n * dr.y),
                self.speed_kmps * c + (u.y + n * dr.x),
                u.z,
            ),
        }
    }
}
