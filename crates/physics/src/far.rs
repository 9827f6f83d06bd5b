//! The far world: the Sun and the Moon as third bodies, solar radiation pressure with the Earth's
//! conical shadow, and where the Sun and the Moon are.
//!
//! Time is TT seconds past J2000 (2000-01-01 12:00 TT); the frame is the inertial one of
//! [`crate::forces`], taken as the ICRF (the J2000 equator and equinox). km, s, km/s.
//!
//! The Sun and the Moon come from Montenbruck & Gill's low-precision series ("Satellite Orbits",
//! 2000, sec. 3.3.2; with the Sun's perihelion advancing, against DE421 the Sun to 0.006° and the
//! Moon to 0.05° and 200 km from 2000 to 2048), referred to the J2000 ecliptic and equinox and
//! turned into the equator by the J2000 obliquity. A flight reads them through an [`Ephemeris`]
//! (or a JPL file's, [`BodyStates`]): the series at nodes an hour apart from t = 0, with the velocity
//! there, and a cubic Hermite polynomial between two nodes (about a centimetre from the series), so that a force evaluation costs a few dozen
//! multiplications, not twenty sines. A node depends only on the epoch and its index, so the value
//! at an instant is the same whichever runs or workers computed the nodes before it.

use crate::Vec3;
use crate::consts::{MU_EARTH_KM3_S2, R_EARTH_KM};
use std::f64::consts::TAU;
use std::sync::Arc;

/// The Sun's gravitational parameter (km³/s², DE440).
pub const MU_SUN_KM3_S2: f64 = 1.327_124_400_41e11;
/// The Moon's gravitational parameter (km³/s², DE440).
pub const MU_MOON_KM3_S2: f64 = 4_902.800_118;
/// The astronomical unit (km, IAU 2012).
pub const AU_KM: f64 = 149_597_870.7;
/// The Sun's radius (km), for the shadow's penumbra (IAU 2015 nominal).
pub const R_SUN_KM: f64 = 695_700.0;
/// The solar radiation pressure at 1 AU (N/m²) on an absorbing surface.
pub const P_SUN_N_M2: f64 = 4.56e-6;
/// The obliquity of the J2000 ecliptic.
const OBLIQUITY_RAD: f64 = 23.439_291_11 * std::f64::consts::PI / 180.0;
/// Seconds in a Julian century.
const CENTURY_S: f64 = 36_525.0 * 86_400.0;
/// Arc-seconds to radians.
const ARCSEC: f64 = std::f64::consts::PI / (180.0 * 3600.0);

/// Ecliptic (J2000) to equatorial (J2000): a rotation about x by the obliquity.
#[inline]
fn equatorial(lon: f64, lat: f64, r: f64) -> Vec3 {
    let (sl, cl) = lon.sin_cos();
    let (sb, cb) = lat.sin_cos();
    let (se, ce) = OBLIQUITY_RAD.sin_cos();
    let (x, y, z) = (r * cl * cb, r * sl * cb, r * sb);
    Vec3::new(x, ce * y - se * z, se * y + ce * z)
}

/// The fractional part of `x` revolutions, in radians.
#[inline]
fn rev(x: f64) -> f64 {
    TAU * (x - x.floor())
}

/// The Sun's geocentric position (km) at `t_tt_s` (TT seconds past J2000), by Montenbruck & Gill's
/// series (eq. 3.43 ff.).
pub fn sun_position_km(t_tt_s: f64) -> Vec3 {
    let t = t_tt_s / CENTURY_S;
    let m = rev(0.993_126_7 + 99.997_358_3 * t);
    // Ω + ω, the perihelion's longitude, advances 0.3222° a century against the J2000 equinox
    // (1.7195° of date less 1.3972° of precession); the book holds it at 282.94°, which leaves
    // the Sun 0.003° a year behind from 2000 on (against DE421).
    let perihelion = 0.785_944_4 + 0.3222 / 360.0 * t;
    let lon = rev(perihelion + m / TAU + (6892.0 * m.sin() + 72.0 * (2.0 * m).sin()) / 1_296e3);
    let r = 149.619e6 - 2.499e6 * m.cos() - 0.021e6 * (2.0 * m).cos();
    equatorial(lon, 0.0, r)
}

/// The Moon's geocentric position (km) at `t_tt_s`, by Montenbruck & Gill's series (eq. 3.47 ff.).
pub fn moon_position_km(t_tt_s: f64) -> Vec3 {
    let t = t_tt_s / CENTURY_S;
    // Mean longitude (of the J2000 equinox), the Moon's and the Sun's mean anomalies, the mean
    // elongation and the argument of latitude.
    let l0 = 0.606_433 + 1_336.851_344 * t;
    let l = rev(0.374_897 + 1_325.552_410 * t);
    let lp = rev(0.993_133 + 99.997_361 * t);
    let d = rev(0.827_361 + 1_236.853_086 * t);
    let f = rev(0.259_086 + 1_342.227_825 * t);
    let s = |x: f64| x.sin();
    let dl = 22640.0 * s(l) - 4586.0 * s(l - 2.0 * d) + 2370.0 * s(2.0 * d) + 769.0 * s(2.0 * l)
        - 668.0 * s(lp)
        - 412.0 * s(2.0 * f)
        - 212.0 * s(2.0 * l - 2.0 * d)
        - 206.0 * s(l + lp - 2.0 * d)
        + 192.0 * s(l + 2.0 * d)
        - 165.0 * s(lp - 2.0 * d)
        - 125.0 * s(d)
        - 110.0 * s(l + lp)
        + 148.0 * s(l - lp)
        - 55.0 * s(2.0 * f - 2.0 * d);
    let lon = rev(l0 + dl / 1_296e3);
    let sa = f + (dl + 412.0 * s(2.0 * f) + 541.0 * s(lp)) * ARCSEC;
    let h = f - 2.0 * d;
    let n = -526.0 * s(h) + 44.0 * s(l + h) - 31.0 * s(-l + h) - 23.0 * s(lp + h)
        + 11.0 * s(-lp + h)
        - 25.0 * s(-2.0 * l + f)
        + 21.0 * s(-l + f);
    let lat = (18520.0 * s(sa) + n) * ARCSEC;
    let c = |x: f64| x.cos();
    let r = 385_000.0
        - 20_905.0 * c(l)
        - 3699.0 * c(2.0 * d - l)
        - 2956.0 * c(2.0 * d)
        - 570.0 * c(2.0 * l)
        + 246.0 * c(2.0 * l - 2.0 * d)
        - 205.0 * c(lp - 2.0 * d)
        - 171.0 * c(l + 2.0 * d)
        - 152.0 * c(l + lp - 2.0 * d);
    equatorial(lon, lat, r)
}

/// A third body's pull on a body at `r_km` relative to the Earth's on the Earth's centre (the
/// indirect term): μ ((s − r)/|s − r|³ − s/|s|³), the body at `s_km`.
#[inline(always)]
pub fn third_body_acceleration(mu: f64, s_km: Vec3, r_km: Vec3) -> Vec3 {
    pull(mu, s_km - r_km) - pull(mu, s_km)
}

/// μ d/|d|³: a point mass's pull towards it, `d_km` away.
#[inline(always)]
fn pull(mu: f64, d_km: Vec3) -> Vec3 {
    let d2 = d_km.norm2();
    d_km * (mu / (d2 * d2.sqrt()))
}

/// The share of the Sun's disc seen from `r_km` past the Earth (1 in sunlight, 0 in the umbra), the
/// Sun at `sun_km`: Montenbruck & Gill's conical shadow (sec. 3.4.2), from the apparent radii of the
/// Sun (a) and the Earth (b) and their apparent separation (c).
#[inline(always)]
pub fn sunlit_fraction(r_km: Vec3, sun_km: Vec3) -> f64 {
    let d = sun_km - r_km;
    let rd = r_km.dot(d);
    // The Earth's centre behind the body as it faces the Sun (r·d ≥ 0: c ≥ 90°) and the body a
    // hundredth of a radius up or more (b < 82°, and a a quarter of a degree from the Earth's
    // distances): the first test below holds, without its roots.
    if rd >= 0.0 && r_km.norm2() > (1.01 * R_EARTH_KM) * (1.01 * R_EARTH_KM) {
        return 1.0;
    }
    let (rn, dn) = (r_km.norm(), d.norm());
    let cos_c = -rd / (rn * dn);
    let (sin_a, sin_b) = (R_SUN_KM / dn, (R_EARTH_KM / rn).min(1.0));
    let (cos_a, cos_b) = ((1.0 - sin_a * sin_a).sqrt(), (1.0 - sin_b * sin_b).sqrt());
    // c ≥ a + b and c < b − a, compared by cosines: in full sunlight and in the umbra (all but the
    // minutes of the penumbra) no arc is taken.
    if cos_c <= cos_a * cos_b - sin_a * sin_b {
        return 1.0;
    }
    if sin_b > sin_a && cos_c > cos_a * cos_b + sin_a * sin_b {
        return 0.0;
    }
    let (a, b, c) = (sin_a.asin(), sin_b.asin(), cos_c.clamp(-1.0, 1.0).acos());
    if c < b - a {
        return 0.0;
    }
    if c < a - b {
        // The Earth inside the Sun's disc (never so near the Earth): an annulus.
        return 1.0 - (b * b) / (a * a);
    }
    let x = (c * c + a * a - b * b) / (2.0 * c);
    let y = (a * a - x * x).max(0.0).sqrt();
    let area = a * a * (x / a).clamp(-1.0, 1.0).acos()
        + b * b * ((c - x) / b).clamp(-1.0, 1.0).acos()
        - c * y;
    (1.0 - area / (std::f64::consts::PI * a * a)).clamp(0.0, 1.0)
}

/// A penumbra's crossing time over this is `through`, the scale of the steps about an edge.
const PENUMBRA_STEPS: f64 = 2.0;

/// The longest step a body at `r_km` moving at `v_kmps` may take from here without stepping over
/// the next edge of the Earth's shadow ahead of it (the Sun at `sun_km`), from the time t its
/// apparent separation from the Earth, c, takes to reach the edge it moves towards: the step ends
/// just past the edge (a sixteenth of `through` past it) rather than holding it, where t is known
/// well enough (near the edge, or from a secant on the body's motion within a twelfth of a
/// revolution), and lands short at nine tenths of t elsewhere. The sunlit share's second derivative
/// is infinite at an edge: a step holding one loses its order. Moving away from both edges (deep in
/// the umbra, or in sunlight), the time to the next crossing after c turns back bounds the step,
/// not the edge just passed, so that steps grow again once it is behind.
#[inline]
pub fn shadow_step_limit_s(r_km: Vec3, v_kmps: Vec3, sun_km: Vec3) -> f64 {
    let d = sun_km - r_km;
    let (rn, dn) = (r_km.norm(), d.norm());
    let (up, to_sun) = (r_km * (1.0 / rn), d * (1.0 / dn));
    let cos_c = -up.dot(to_sun);
    let (a, sin_b) = ((R_SUN_KM / dn).asin(), (R_EARTH_KM / rn).min(1.0));
    let (b, c) = (sin_b.asin(), cos_c.clamp(-1.0, 1.0).acos());
    // The rates of c (both directions turning as the body moves; the Sun's own motion is a degree a
    // day) and of the Earth's apparent radius b (as the body climbs or falls).
    let radial = up.dot(v_kmps);
    let down_rate = (v_kmps - up * radial) * (-1.0 / rn);
    let sun_rate = (v_kmps - to_sun * to_sun.dot(v_kmps)) * (-1.0 / dn);
    let sin_c = up.cross(to_sun).norm();
    let c_rate = -(down_rate.dot(to_sun) - up.dot(sun_rate)) / sin_c;
    let b_rate = -sin_b * radial / (rn * (1.0 - sin_b * sin_b).sqrt());
    let closing = c_rate - b_rate;
    let rate = r_km.cross(v_kmps).norm() / (rn * rn);
    let through = 2.0 * a / rate / PENUMBRA_STEPS;
    let (outer, inner) = (c - (a + b), c - (b - a));
    // The edge ahead (the penumbra's outer one or the umbra's) and how far off it is, as an angle.
    let edge = if closing < 0.0 {
        // Towards the shadow's axis: the penumbra's outer edge, else the umbra's.
        [(outer, true), (inner, false)]
            .into_iter()
            .find(|(g, _)| *g > 0.0)
    } else if closing > 0.0 {
        [(inner, false), (outer, true)]
            .into_iter()
            .find(|(g, _)| *g < 0.0)
    } else {
        None
    };
    let Some((g0, is_outer)) = edge else {
        // No edge ahead while c still moves away from both (in the umbra towards the shadow's
        // axis, in sunlight away from it): c turns back, and the next edge comes after its
        // extreme. On a circle about a still Sun the body's direction runs along a great circle
        // at `rate`, cos c = k cos φ (φ from c's minimum), so the time to each edge's crossing
        // is closed; nine tenths of the nearest, and past the extreme the edge is ahead.
        let (x, y) = (cos_c, sin_c * c_rate / rate);
        let (k, phi) = (x.hypot(y), y.atan2(x));
        let crossing = |edge: f64| {
            let q = edge.cos() / k;
            if !(q.abs() <= 1.0) {
                return f64::INFINITY;
            }
            let pe = q.acos();
            let ahead = |p: f64| (p - phi).rem_euclid(TAU);
            ahead(pe).min(ahead(-pe)) / rate
        };
        let t = crossing(b - a).min(crossing(a + b));
        return if t.is_finite() {
            (0.9 * t).max(through)
        } else {
            t
        };
    };
    let t = -g0 / closing;
    let past = through / 16.0;
    // Within four `through` of the edge the first-order time is good to well under `past` (its
    // error is about half the square of the time and the orbit's rate).
    if t <= 4.0 * through {
        return t + past;
    }
    // Farther, on a near-circular orbit within a twelfth of a revolution of the edge, two secant
    // steps on the body's motion to second order (and the Sun's along the ecliptic) find the time
    // to a fraction of `past`, and the step lands just past the edge at once.
    let transverse = v_kmps - up * radial;
    if t < TAU / rate / 12.0 && radial.abs() < 0.01 * transverse.norm() {
        let across = transverse.unit();
        let radial_accel = rn * rate * rate - MU_EARTH_KM3_S2 / (rn * rn);
        let (se, ce) = OBLIQUITY_RAD.sin_cos();
        let pole = Vec3::new(0.0, -se, ce);
        let g = |tau: f64| {
            let th = rate * tau - radial * rate / rn * tau * tau;
            let (sn, cs) = th.sin_cos();
            let r = (up * cs + across * sn) * (rn + radial * tau + 0.5 * radial_accel * tau * tau);
            let (sp, cp) = (SUN_RATE_RAD_S * tau).sin_cos();
            let sun =
                sun_km * cp + pole.cross(sun_km) * sp + pole * (pole.dot(sun_km) * (1.0 - cp));
            let d = sun - r;
            let (rn, dn) = (r.norm(), d.norm());
            let c = (-r.dot(d) / (rn * dn)).clamp(-1.0, 1.0).acos();
            let (a, b) = ((R_SUN_KM / dn).asin(), (R_EARTH_KM / rn).min(1.0).asin());
            if is_outer { c - (a + b) } else { c - (b - a) }
        };
        let g1 = g(t);
        let t2 = t * g0 / (g0 - g1);
        let g2 = g(t2);
        let t3 = t2 - g2 * (t2 - t) / (g2 - g1);
        if t3 > 0.0 && (t3 - t2).abs() < 0.25 * past {
            return t3 + past;
        }
    }
    0.9 * t
}

/// The Sun's mean apparent motion along the ecliptic (rad/s): a revolution a tropical year.
const SUN_RATE_RAD_S: f64 = TAU / (365.242_19 * 86_400.0);

/// Cannonball solar radiation pressure on a body at `r_km` with Cr·A/m `area_m2_kg`, the Sun at
/// `sun_km`: −P☉ (AU/d)² Cr (A/m) ν û (km/s²), û towards the Sun, d its distance, ν the sunlit share.
#[inline(always)]
pub fn srp_acceleration(r_km: Vec3, sun_km: Vec3, area_m2_kg: f64) -> Vec3 {
    if area_m2_kg == 0.0 {
        return Vec3::ZERO;
    }
    let nu = sunlit_fraction(r_km, sun_km);
    if nu == 0.0 {
        return Vec3::ZERO;
    }
    let d = sun_km - r_km;
    let d2 = d.norm2();
    // P (AU/d)² Cr A/m is m/s²; km/s² is a thousandth of it. û = d/|d|.
    let k = P_SUN_N_M2 * AU_KM * AU_KM / d2 * area_m2_kg * 1e-3 * nu;
    d * (-k / d2.sqrt())
}

/// The far world's terms a truth includes (`+sun`, `+moon`, `+srp`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct FarTerms {
    /// The Sun's third-body pull.
    pub sun: bool,
    /// The Moon's.
    pub moon: bool,
    /// Solar radiation pressure.
    pub srp: bool,
}

impl FarTerms {
    /// Whether any term is on.
    #[inline]
    pub fn any(self) -> bool {
        self.sun || self.moon || self.srp
    }
}

/// The spacing of an ephemeris's nodes (s).
pub const NODE_S: f64 = 3600.0;
/// The step of the central difference that gives a node's velocity (s).
const VELOCITY_STEP_S: f64 = 30.0;

/// The Sun's and the Moon's geocentric states, position (km) and velocity (km/s), at an instant.
pub type SunMoon = ((Vec3, Vec3), (Vec3, Vec3));

/// Where a source other than the series puts the Sun and the Moon (a JPL ephemeris file).
pub trait BodyStates: Send + Sync + std::fmt::Debug {
    /// The Sun's and the Moon's geocentric states at `t_tt_s` (TT seconds past J2000), in the
    /// J2000 equator and equinox.
    fn sun_moon(&self, t_tt_s: f64) -> SunMoon;
}

/// The Sun and the Moon at one node: positions (km) and velocities (km/s).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Node {
    sun: (Vec3, Vec3),
    moon: (Vec3, Vec3),
}

/// Where the Sun and the Moon are, from an epoch: the series (or a file) at nodes [`NODE_S`]
/// apart, kept for a span, and interpolated between them.
#[derive(Clone, Debug)]
pub struct Ephemeris {
    /// t = 0, TT seconds past J2000.
    pub epoch_tt_s: f64,
    nodes: Vec<Node>,
    /// The file the nodes come from; the series where `None`.
    source: Option<Arc<dyn BodyStates>>,
}

impl PartialEq for Ephemeris {
    fn eq(&self, o: &Ephemeris) -> bool {
        self.is_of(o.source.as_ref()) && self.epoch_tt_s == o.epoch_tt_s && self.nodes == o.nodes
    }
}

impl Ephemeris {
    /// The series' Sun and Moon from `epoch_tt_s`, nodes kept for `span_s` (a time past it reads
    /// the same values, computing its two nodes).
    pub fn analytic(epoch_tt_s: f64, span_s: f64) -> Ephemeris {
        Self::of(None, epoch_tt_s, span_s)
    }

    /// The Sun and Moon of `source` (the series where `None`) from `epoch_tt_s`, nodes kept for
    /// `span_s`.
    pub fn of(source: Option<Arc<dyn BodyStates>>, epoch_tt_s: f64, span_s: f64) -> Ephemeris {
        let count = (span_s.max(0.0) / NODE_S).ceil() as usize + 2;
        let nodes = (0..count)
            .map(|k| Self::node(source.as_deref(), epoch_tt_s, k))
            .collect();
        Ephemeris {
            epoch_tt_s,
            nodes,
            source,
        }
    }

    /// Whether its nodes come from `source` (the series where `None`).
    pub fn is_of(&self, source: Option<&Arc<dyn BodyStates>>) -> bool {
        match (&self.source, source) {
            (None, None) => true,
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }

    /// Node `k`: the source's states at t = k·[`NODE_S`]; for the series, the velocity by a
    /// central difference.
    fn node(source: Option<&dyn BodyStates>, epoch_tt_s: f64, k: usize) -> Node {
        let t = epoch_tt_s + k as f64 * NODE_S;
        if let Some(s) = source {
            let (sun, moon) = s.sun_moon(t);
            return Node { sun, moon };
        }
        let body = |f: fn(f64) -> Vec3| {
            let v = (f(t + VELOCITY_STEP_S) - f(t - VELOCITY_STEP_S)) / (2.0 * VELOCITY_STEP_S);
            (f(t), v)
        };
        Node {
            sun: body(sun_position_km),
            moon: body(moon_position_km),
        }
    }

    /// The span (s from t = 0) its kept nodes cover.
    #[inline]
    pub fn span_s(&self) -> f64 {
        (self.nodes.len().saturating_sub(1)) as f64 * NODE_S
    }

    /// The Sun's and the Moon's positions (km) at `t_s` past t = 0.
    #[inline(always)]
    pub fn at(&self, t_s: f64) -> (Vec3, Vec3) {
        let x = (t_s / NODE_S).max(0.0);
        let k = x as usize;
        let u = x - k as f64;
        let (n0, n1) = match (self.nodes.get(k), self.nodes.get(k + 1)) {
            (Some(a), Some(b)) => (*a, *b),
            _ => {
                let source = self.source.as_deref();
                (
                    Self::node(source, self.epoch_tt_s, k),
                    Self::node(source, self.epoch_tt_s, k + 1),
                )
            }
        };
        // The cubic Hermite basis on [0, 1], velocities scaled by the node spacing.
        let (u2, u3) = (u * u, u * u * u);
        let (h00, h10, h01, h11) = (
            2.0 * u3 - 3.0 * u2 + 1.0,
            (u3 - 2.0 * u2 + u) * NODE_S,
            -2.0 * u3 + 3.0 * u2,
            (u3 - u2) * NODE_S,
        );
        let hermite =
            |a: (Vec3, Vec3), b: (Vec3, Vec3)| a.0 * h00 + a.1 * h10 + b.0 * h01 + b.1 * h11;
        (hermite(n0.sun, n1.sun), hermite(n0.moon, n1.moon))
    }
}

/// The far world of a flight: its terms and where the Sun and the Moon are.
#[derive(Clone, Debug, PartialEq)]
pub struct FarWorld {
    /// The terms on.
    pub terms: FarTerms,
    /// The Sun and the Moon, from the flight's epoch.
    pub ephemeris: Arc<Ephemeris>,
}

impl FarWorld {
    /// The longest step bodies in states `states` may take from `t_s`: [`shadow_step_limit_s`]'s
    /// least where radiation pressure acts, no limit where it does not.
    #[inline]
    pub fn max_step_s<const K: usize>(&self, t_s: f64, states: [(Vec3, Vec3); K]) -> f64 {
        if !self.terms.srp {
            return f64::INFINITY;
        }
        let (sun, _) = self.ephemeris.at(t_s);
        states
            .iter()
            .map(|(r, v)| shadow_step_limit_s(*r, *v, sun))
            .fold(f64::INFINITY, f64::min)
    }

    /// The far terms' accelerations (km/s²) of bodies at `r_km` with Cr·A/m `areas_m2_kg`, all at
    /// `t_s` past t = 0 (the Sun and the Moon read once for all of them).
    #[inline(always)]
    pub fn accelerations<const K: usize>(
        &self,
        t_s: f64,
        r_km: [Vec3; K],
        areas_m2_kg: [f64; K],
    ) -> [Vec3; K] {
        let (sun, moon) = self.ephemeris.at(t_s);
        // The indirect term is the same for every body ([`third_body_acceleration`]).
        let (sun_on_earth, moon_on_earth) = (
            self.terms.sun.then(|| pull(MU_SUN_KM3_S2, sun)),
            self.terms.moon.then(|| pull(MU_MOON_KM3_S2, moon)),
        );
        let mut a = [Vec3::ZERO; K];
        for k in 0..K {
            if let Some(e) = sun_on_earth {
                a[k] += pull(MU_SUN_KM3_S2, sun - r_km[k]) - e;
            }
            if let Some(e) = moon_on_earth {
                a[k] += pull(MU_MOON_KM3_S2, moon - r_km[k]) - e;
            }
            if self.terms.srp {
                a[k] += srp_acceleration(r_km[k], sun, areas_m2_kg[k]);
            }
        }
        a
    }
}
