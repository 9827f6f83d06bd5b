//! The choices a run is made of: where the target flies ([`TargetOrbit`]), the world the plan is
//! flown in ([`TruthModel`]) and how each burn is aimed ([`GuidanceModel`]). Each has the name the
//! manifest and the dataset give it, and is parsed from it once.

use crate::InertialState;
use crate::consts::{MU_EARTH_KM3_S2, mean_motion_rad_s, orbit_radius_km};
use crate::elements::Elements;
use crate::far::FarTerms;
use crate::forces::GravityModel;

/// The world a run's plan is flown in (`truth`).
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum TruthModel {
    /// Point-mass gravity on target and chaser, each propagated exactly (Kepler).
    TwoBody,
    /// CW dynamics themselves: the control with no model mismatch.
    Cw,
    /// Target and chaser integrated numerically through a force model.
    Numerical {
        /// The gravity field.
        gravity: GravityModel,
        /// Whether drag acts.
        drag: bool,
        /// The Sun, the Moon and radiation pressure, where they act.
        far: FarTerms,
    },
}

/// Written as derived before the far world's terms were, so that a manifest without them keeps its
/// fingerprint (which hashes this text).
impl std::fmt::Debug for TruthModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TruthModel::TwoBody => f.write_str("TwoBody"),
            TruthModel::Cw => f.write_str("Cw"),
            TruthModel::Numerical { gravity, drag, far } => {
                let mut d = f.debug_struct("Numerical");
                d.field("gravity", gravity).field("drag", drag);
                if far.any() {
                    d.field("far", far);
                }
                d.finish()
            }
        }
    }
}

/// The terms a truth's name may add to its gravity, in the order its name gives them.
const TERMS: [&str; 4] = ["drag", "sun", "moon", "srp"];

/// Every numerical truth's name, by [`TruthModel::index`]: `gravity[+drag][+sun][+moon][+srp]`.
static NAMES: std::sync::LazyLock<Vec<String>> = std::sync::LazyLock::new(|| {
    let mut names = Vec::with_capacity(48);
    for g in TruthModel::GRAVITY_TERMS {
        for bits in 0..16 {
            let mut name = g.to_string();
            for (k, term) in TERMS.iter().enumerate() {
                if bits & (8 >> k) != 0 {
                    name.push('+');
                    name.push_str(term);
                }
            }
            names.push(name);
        }
    }
    names
});

impl TruthModel {
    /// The numerical truth of `gravity` with its terms, no far term.
    #[inline]
    pub const fn numerical(gravity: GravityModel, drag: bool) -> TruthModel {
        TruthModel::Numerical {
            gravity,
            drag,
            far: FarTerms {
                sun: false,
                moon: false,
                srp: false,
            },
        }
    }

    /// The manifest's and the dataset's name of the model.
    #[inline]
    pub fn name(self) -> &'static str {
        match self {
            TruthModel::TwoBody => "two-body",
            TruthModel::Cw => "cw",
            TruthModel::Numerical { gravity, drag, far } => {
                let g = match gravity {
                    GravityModel::PointMass => 0,
                    GravityModel::J2 => 1,
                    GravityModel::Zonal => 2,
                };
                let bits = (drag as usize) << 3
                    | (far.sun as usize) << 2
                    | (far.moon as usize) << 1
                    | far.srp as usize;
                NAMES[16 * g + bits].as_str()
            }
        }
    }

    /// The far world's terms it includes (none but for a numerical truth).
    #[inline]
    pub fn far(self) -> FarTerms {
        match self {
            TruthModel::Numerical { far, .. } => far,
            _ => FarTerms::default(),
        }
    }

    /// The models the manifest's messages list: each gravity term alone and with drag, then CW's
    /// (the far world's terms combine with any of them).
    pub const ALL: [TruthModel; 7] = [
        TruthModel::TwoBody,
        TruthModel::numerical(GravityModel::PointMass, true),
        TruthModel::numerical(GravityModel::J2, false),
        TruthModel::numerical(GravityModel::J2, true),
        TruthModel::numerical(GravityModel::Zonal, false),
        TruthModel::numerical(GravityModel::Zonal, true),
        TruthModel::Cw,
    ];

    /// The gravity terms a truth's name starts with.
    pub const GRAVITY_TERMS: [&'static str; 3] = ["two-body", "j2", "zonal"];

    /// The terms that may follow the gravity term, each at most once, in any order.
    pub const ADDED_TERMS: [&'static str; 4] = TERMS;

    /// The model of that name (`two-body` is the exact Kepler truth).
    #[inline]
    pub fn parse(name: &str) -> Option<TruthModel> {
        let mut terms = name.split('+');
        let gravity = match terms.next()? {
            "cw" if !name.contains('+') => return Some(TruthModel::Cw),
            "two-body" if !name.contains('+') => return Some(TruthModel::TwoBody),
            "two-body" => GravityModel::PointMass,
            "j2" => GravityModel::J2,
            "zonal" => GravityModel::Zonal,
            _ => return None,
        };
        let (mut drag, mut far) = (false, FarTerms::default());
        for t in terms {
            let on = match t {
                "drag" => &mut drag,
                "sun" => &mut far.sun,
                "moon" => &mut far.moon,
                "srp" => &mut far.srp,
                _ => return None,
            };
            if *on {
                return None;
            }
            *on = true;
        }
        Some(TruthModel::Numerical { gravity, drag, far })
    }
}

/// How each burn is aimed (`guidance`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GuidanceModel {
    /// Clohessy–Wiltshire's state-transition matrix.
    Cw,
    /// Schweighart–Sedwick's J2-linearized model.
    Ss,
    /// Yamanaka–Ankersen's eccentric-target model.
    Ya,
    /// The truth itself: Lambert under two-body, shooting through the numerical truths.
    Exact,
}

impl GuidanceModel {
    /// Every model, in the manifest's order.
    pub const ALL: [GuidanceModel; 4] = [
        GuidanceModel::Cw,
        GuidanceModel::Ss,
        GuidanceModel::Ya,
        GuidanceModel::Exact,
    ];

    /// The manifest's and the dataset's name of the model.
    #[inline]
    pub fn name(self) -> &'static str {
        match self {
            GuidanceModel::Cw => "cw",
            GuidanceModel::Ss => "ss",
            GuidanceModel::Ya => "ya",
            GuidanceModel::Exact => "exact",
        }
    }

    /// The model of that name.
    #[inline]
    pub fn parse(name: &str) -> Option<GuidanceModel> {
        Self::ALL.into_iter().find(|g| g.name() == name)
    }
}

/// The target's orbit at t = 0: osculating elements in the Earth-centred inertial frame whose z axis
/// is the Earth's rotation axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TargetOrbit {
    /// The altitude of periapsis (for a circle, its altitude).
    pub altitude_km: f64,
    /// Eccentricity, 0 ≤ e < 1.
    pub eccentricity: f64,
    /// Inclination.
    pub inclination_deg: f64,
    /// Right ascension of the ascending node.
    pub raan_deg: f64,
    /// Argument of periapsis.
    pub arg_periapsis_deg: f64,
    /// Argument of latitude u = ω + ν.
    pub arg_latitude_deg: f64,
}

impl TargetOrbit {
    /// The circular equatorial orbit at `altitude_km`, at phase zero.
    #[inline]
    pub fn circular(altitude_km: f64) -> TargetOrbit {
        TargetOrbit {
            altitude_km,
            eccentricity: 0.0,
            inclination_deg: 0.0,
            raan_deg: 0.0,
            arg_periapsis_deg: 0.0,
            arg_latitude_deg: 0.0,
        }
    }

    /// a = (R + altitude) / (1 − e).
    #[inline]
    pub fn semi_major_axis_km(&self) -> f64 {
        orbit_radius_km(self.altitude_km) / (1.0 - self.eccentricity)
    }

    /// n = sqrt(μ / a³): the mean motion every plan and guidance model uses.
    #[inline]
    pub fn mean_motion_rad_s(&self) -> f64 {
        mean_motion_rad_s(self.semi_major_axis_km())
    }

    /// Whether it is the circular equatorial orbit at phase zero, which two-body truth flies in
    /// closed form.
    #[inline]
    pub fn is_circular_equatorial(&self) -> bool {
        self.eccentricity == 0.0
            && self.inclination_deg == 0.0
            && self.raan_deg == 0.0
            && self.arg_latitude_deg == 0.0
    }

    /// The osculating elements.
    #[inline]
    pub fn elements(&self) -> Elements {
        let rad = |d: f64| d.to_radians();
        Elements {
            a_km: self.semi_major_axis_km(),
            e: self.eccentricity,
            i_rad: rad(self.inclination_deg),
            raan_rad: rad(self.raan_deg),
            arg_periapsis_rad: rad(self.arg_periapsis_deg),
            true_anomaly_rad: rad(self.arg_latitude_deg - self.arg_periapsis_deg),
        }
    }

    /// The target's inertial state at t = 0.
    #[inline]
    pub fn initial_state(&self) -> InertialState {
        self.elements().state(MU_EARTH_KM3_S2)
    }
}
