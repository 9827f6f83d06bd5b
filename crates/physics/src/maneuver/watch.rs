//! Watching a flight between its burns: the closest approach, the least radial/cross-track
//! separation and the zones a chaser must keep out of (or inside), over every instant of each coast,
//! and the free drift that follows a burn that does not happen.
//!
//! A coast is sampled no more than [`Watch::step_s`] apart (a small fraction of the target's
//! period), and between samples each watched quantity's minimum is found where its rate changes sign
//! from falling to rising (for the range, the roots of ρ·ρ̇), bracketed by the samples and refined to
//! the root; the coast's ends count too. A minimum between two samples is not stepped over: it is a
//! root of the rate, which the bracket holds.

use super::truth::KeplerMotion;
use crate::{HillState, Vec3};

/// The relative motion over a span of time, evaluated at any instant within it.
pub trait Motion {
    /// The span (s).
    fn span(&self) -> (f64, f64);
    /// The relative state at `t_s`, within the span.
    fn at(&self, t_s: f64) -> HillState;
    /// The states at `k + 1` evenly spaced instants of the span, its ends included ([`grid_time`]),
    /// given to `f` in order: what a watch samples. By default [`Motion::at`] at each; a motion that
    /// can step from one instant to the next more cheaply than it can start afresh does so.
    fn sample(&self, k: usize, f: &mut dyn FnMut(f64, &HillState)) {
        let span = self.span();
        for i in 0..=k {
            let t = grid_time(span, i, k);
            f(t, &self.at(t));
        }
    }
}

/// How many two-body drifts [`observe_beside`] samples side by side.
pub const BESIDE: usize = 4;

/// [`Watch::observe`] of each of up to [`BESIDE`] two-body motions by its own watch (`charged` each
/// its own), the motions sampled side by side: each watch sees what it would see alone, in the same
/// order, and finds the same.
pub fn observe_beside(watches: &mut [Watch], ms: &[&KeplerMotion], charged: &[bool]) {
    let n = ms.len();
    assert!(n <= BESIDE && watches.len() == n && charged.len() == n);
    let mut ks = [0; BESIDE];
    let mut obs: [Option<Observation>; BESIDE] = std::array::from_fn(|_| None);
    for l in 0..n {
        ks[l] = watches[l].samples(ms[l].span());
        obs[l] = Some(Observation::new(&watches[l], charged[l]));
    }
    KeplerMotion::sample_beside(ms, &ks[..n], &mut |l, t, s| {
        if let Some(o) = obs[l].as_mut() {
            o.push(&mut watches[l], ms[l], t, s);
        }
    });
    for (l, o) in obs.into_iter().enumerate().take(n) {
        if let Some(o) = o {
            o.end(&mut watches[l], ms[l]);
        }
    }
}

/// The `i`-th of `k + 1` evenly spaced instants of `span`, its ends exactly.
#[inline(always)]
pub fn grid_time((t0, t1): (f64, f64), i: usize, k: usize) -> f64 {
    if i == 0 {
        t0
    } else if i == k {
        t1
    } else {
        t0 + (t1 - t0) * (i as f64 / k as f64)
    }
}

/// An approach corridor: inside `range_km` of the target the chaser stays within `half_angle_rad`
/// of `axis` (a unit vector, Hill axes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corridor {
    /// The docking axis, from the target outwards (unit, Hill axes).
    pub axis: Vec3,
    /// The cone's half-angle.
    pub half_angle_rad: f64,
    /// The range inside which the corridor holds (km).
    pub range_km: f64,
}

/// A range-dependent speed limit: |ρ̇| ≤ v0 + k n |ρ|.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedLimit {
    /// The speed allowed at the target (km/s).
    pub v0_kmps: f64,
    /// The slope, in units of the mean motion.
    pub k: f64,
    /// The target's mean motion (rad/s).
    pub n_rad_s: f64,
}

/// The zones a flight is held to; `None`: not watched.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Zones {
    /// A keep-out sphere's radius (km).
    pub sphere_km: Option<f64>,
    /// A keep-out ellipsoid's semi-axes along the Hill axes (km).
    pub ellipsoid_km: Option<Vec3>,
    /// An approach corridor.
    pub corridor: Option<Corridor>,
    /// A speed limit.
    pub speed: Option<SpeedLimit>,
}

impl Zones {
    /// Whether `rho_km` lies inside the keep-out sphere and ellipsoid (each `false` where absent).
    pub fn inside(&self, rho_km: Vec3) -> (bool, bool) {
        (
            self.sphere_km.is_some_and(|r| rho_km.norm() < r),
            self.ellipsoid_km
                .is_some_and(|a| ellipsoid(rho_km, a) < 1.0),
        )
    }
}

/// √`x2` where it is below `bound`: the root taken only where the squares say it may be (a watch's
/// samples mostly lie farther than its record and its zones), and then compared as a length.
#[inline(always)]
fn root_below(x2: f64, bound: f64) -> Option<f64> {
    if x2 > bound * bound * (1.0 + 1e-12) {
        return None;
    }
    let x = x2.sqrt();
    (x < bound).then_some(x)
}

fn ellipsoid(r: Vec3, a: Vec3) -> f64 {
    (r.x / a.x).powi(2) + (r.y / a.y).powi(2) + (r.z / a.z).powi(2)
}

/// What a watch found: the least range and radial/cross-track separation with their times, and
/// which zones were broken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    /// The least range (km).
    pub range_km: f64,
    /// When (s).
    pub range_t_s: f64,
    /// The least radial/cross-track separation sqrt(x² + z²) (km).
    pub rc_km: f64,
    /// When (s).
    pub rc_t_s: f64,
    /// The chaser entered the keep-out sphere.
    pub sphere: bool,
    /// It entered the keep-out ellipsoid.
    pub ellipsoid: bool,
    /// It was inside the corridor's range outside its cone.
    pub corridor: bool,
    /// It broke the speed limit.
    pub speed: bool,
}

impl Default for Closest {
    fn default() -> Self {
        Closest {
            range_km: f64::INFINITY,
            range_t_s: f64::NAN,
            rc_km: f64::INFINITY,
            rc_t_s: f64::NAN,
            sphere: false,
            ellipsoid: false,
            corridor: false,
            speed: false,
        }
    }
}

impl Closest {
    /// Whether any zone was broken.
    pub fn violated(&self) -> bool {
        self.sphere || self.ellipsoid || self.corridor || self.speed
    }

    /// What one watch finds that saw, after what this one saw, what `later` saw: each least value
    /// the first instant it was reached (a tie keeps the earlier), each zone broken where either was.
    pub fn then(&mut self, later: &Closest) {
        if later.range_km < self.range_km {
            (self.range_km, self.range_t_s) = (later.range_km, later.range_t_s);
        }
        if later.rc_km < self.rc_km {
            (self.rc_km, self.rc_t_s) = (later.rc_km, later.rc_t_s);
        }
        self.sphere |= later.sphere;
        self.ellipsoid |= later.ellipsoid;
        self.corridor |= later.corridor;
        self.speed |= later.speed;
    }
}

/// The quantities a watch minimizes, by the sign changes of their rates.
#[derive(Clone, Copy, Debug)]
enum Quantity {
    /// |ρ|², rate 2 ρ·ρ̇.
    Range,
    /// x² + z², rate 2 (x ẋ + z ż).
    RadialCrossTrack,
    /// Σ (ρᵢ / aᵢ)², below 1 inside the ellipsoid.
    Ellipsoid(Vec3),
    /// The cosine of the angle between ρ and the corridor's axis.
    CorridorCosine(Vec3),
}

impl Quantity {
    fn value(self, s: &HillState) -> f64 {
        let r = s.rho_km;
        match self {
            Quantity::Range => r.norm2(),
            Quantity::RadialCrossTrack => r.x * r.x + r.z * r.z,
            Quantity::Ellipsoid(a) => {
                (r.x / a.x).powi(2) + (r.y / a.y).powi(2) + (r.z / a.z).powi(2)
            }
            Quantity::CorridorCosine(axis) => r.dot(axis) / r.norm(),
        }
    }

    fn rate(self, s: &HillState) -> f64 {
        let (r, v) = (s.rho_km, s.rhodot_kmps);
        match self {
            Quantity::Range => 2.0 * r.dot(v),
            Quantity::RadialCrossTrack => 2.0 * (r.x * v.x + r.z * v.z),
            Quantity::Ellipsoid(a) => {
                2.0 * (r.x * v.x / (a.x * a.x) + r.y * v.y / (a.y * a.y) + r.z * v.z / (a.z * a.z))
            }
            Quantity::CorridorCosine(axis) => {
                let n = r.norm();
                v.dot(axis) / n - r.dot(axis) * r.dot(v) / (n * n * n)
            }
        }
    }
}

/// Refinements of a bracketed root before it is taken: far more than the bracket's width needs.
const ROOT_ITERATIONS: usize = 60;

/// A root of `rate` between `a` and `b` (`rate(a)` and `rate(b)` of opposite signs), by the
/// Illinois method with bisection where it stalls, to a relative width of 1e-12 of the span: the
/// time and the state there.
fn root<M: Motion + ?Sized>(
    m: &M,
    q: Quantity,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
) -> (f64, HillState) {
    let tol = 1e-12 * (b - a).abs().max(1e-9);
    let mut best = if fa.abs() < fb.abs() { a } else { b };
    let mut side = 0i8;
    for _ in 0..ROOT_ITERATIONS {
        if (b - a).abs() <= tol {
            break;
        }
        let mut t = b - fb * (b - a) / (fb - fa);
        if !(t > a.min(b) && t < a.max(b)) {
            t = 0.5 * (a + b);
        }
        let s = m.at(t);
        let ft = q.rate(&s);
        best = t;
        // Near its minimum a quantity stands above it by rate² / (2 q''), q'' about the bracket's
        // slope of the rate: once that is below 1e-14 of the quantity, the time may still move but
        // the minimum no longer does.
        let curvature = (fb - fa) / (b - a);
        if ft == 0.0 || ft * ft <= 2e-14 * (curvature * q.value(&s)).abs() {
            return (t, s);
        }
        if (ft > 0.0) == (fb > 0.0) {
            (b, fb) = (t, ft);
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            (a, fa) = (t, ft);
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    (best, m.at(best))
}

/// The golden-section maximum of `f` on [a, b], to a relative width of 1e-10.
fn golden_max<M: Motion + ?Sized>(
    m: &M,
    f: impl Fn(&HillState) -> f64,
    mut a: f64,
    mut b: f64,
) -> f64 {
    const R: f64 = 0.618_033_988_749_894_8;
    let tol = 1e-10 * (b - a).abs().max(1e-9);
    let (mut c, mut d) = (b - R * (b - a), a + R * (b - a));
    let (mut fc, mut fd) = (f(&m.at(c)), f(&m.at(d)));
    while (b - a).abs() > tol {
        if fc > fd {
            (b, d, fd) = (d, c, fc);
            c = b - R * (b - a);
            fc = f(&m.at(c));
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + R * (b - a);
            fd = f(&m.at(d));
        }
    }
    fc.max(fd)
}

/// Watches coasts and drifts, keeping what it found.
#[derive(Clone, Debug)]
pub struct Watch {
    /// The zones it holds the flight to.
    pub zones: Zones,
    /// The longest time between two samples of a coast (s): a small fraction of the target's period.
    pub step_s: f64,
    /// What it has found so far.
    pub closest: Closest,
}

/// Samples a revolution of the target at the least: CW-like relative motion turns at the orbital
/// rate, so that a rate's sign changes lie at least about a sixteenth of a period apart; a
/// thirty-second keeps every one in a bracket of its own.
pub const SAMPLES_PER_REVOLUTION: f64 = 32.0;

impl Watch {
    /// A watch of `zones` about a target of period `period_s`.
    pub fn new(zones: Zones, period_s: f64) -> Self {
        Watch {
            zones,
            step_s: period_s / SAMPLES_PER_REVOLUTION,
            closest: Closest::default(),
        }
    }

    /// Watches every instant of `m`. `charged`: whether its time counts against the keep-out
    /// sphere and ellipsoid (a final approach to a goal inside them does not).
    pub fn observe<M: Motion + ?Sized>(&mut self, m: &M, charged: bool) {
        let mut o = Observation::new(self, charged);
        m.sample(self.samples(m.span()), &mut |t, s| o.push(self, m, t, s));
        o.end(self, m);
    }

    /// How many steps a watch samples `span` in: none where it is empty.
    #[inline]
    pub(crate) fn samples(&self, (t0, t1): (f64, f64)) -> usize {
        if t1 > t0 {
            ((t1 - t0) / self.step_s).ceil().max(1.0) as usize
        } else {
            0
        }
    }

    /// What one instant shows.
    fn point(&mut self, t: f64, s: &HillState, charged: bool) {
        let r = s.rho_km;
        let r2 = r.norm2();
        let c = &mut self.closest;
        if let Some(range) = root_below(r2, c.range_km) {
            (c.range_km, c.range_t_s) = (range, t);
        }
        if let Some(rc) = root_below(r.x * r.x + r.z * r.z, c.rc_km) {
            (c.rc_km, c.rc_t_s) = (rc, t);
        }
        if charged {
            c.sphere |= self
                .zones
                .sphere_km
                .is_some_and(|k| root_below(r2, k).is_some());
            c.ellipsoid |= self
                .zones
                .ellipsoid_km
                .is_some_and(|a| ellipsoid(r, a) < 1.0);
        }
        if self.zones.corridor.is_none() && self.zones.speed.is_none() {
            return;
        }
        let range = r2.sqrt();
        if let Some(k) = self.zones.corridor {
            // Inside the range and off the cone; at the target itself the angle means nothing.
            if range < k.range_km && range > 1e-9 * k.range_km {
                c.corridor |= r.dot(k.axis) / range < k.half_angle_rad.cos();
            }
        }
        if let Some(l) = self.zones.speed {
            c.speed |= s.rhodot_kmps.norm() > l.v0_kmps + l.k * l.n_rad_s * range;
        }
    }

    /// Where the chaser crosses into the corridor's range between two samples, the angle there.
    fn corridor_entry<M: Motion + ?Sized>(
        &mut self,
        m: &M,
        c: Corridor,
        (ta, sa): (f64, &HillState),
        (tb, sb): (f64, &HillState),
    ) {
        let inside = |s: &HillState| s.rho_km.norm() < c.range_km;
        if inside(sa) == inside(sb) {
            return;
        }
        // The range's square less the range's: a root where it crosses, by the same bracket.
        let g = |s: &HillState| s.rho_km.norm2() - c.range_km * c.range_km;
        let (mut a, mut b) = (ta, tb);
        let ga = g(sa);
        for _ in 0..ROOT_ITERATIONS {
            let t = 0.5 * (a + b);
            if (b - a).abs() <= 1e-12 * (tb - ta) {
                break;
            }
            if (g(&m.at(t)) > 0.0) == (ga > 0.0) {
                a = t;
            } else {
                b = t;
            }
        }
        let s = m.at(0.5 * (a + b));
        let r = s.rho_km;
        if r.norm() > 0.0 {
            self.closest.corridor |= r.dot(c.axis) / r.norm() < c.half_angle_rad.cos();
        }
    }
}

/// One motion being watched, sample by sample: what [`Watch::observe`] keeps between two samples,
/// so that several motions can be sampled side by side, each fed its own samples in order.
pub(crate) struct Observation {
    charged: bool,
    quantities: [Option<Quantity>; 4],
    /// The speed limit's excess at the last two samples: where the middle one of three is the
    /// largest, its maximum lies between its neighbours.
    speeds: Option<[(f64, f64); 2]>,
    prev: Option<(f64, HillState)>,
    /// Each quantity's rate at the latest sample, for the bracket that starts there.
    rates: [f64; 4],
}

fn excess(s: &HillState, l: &SpeedLimit) -> f64 {
    s.rhodot_kmps.norm() - (l.v0_kmps + l.k * l.n_rad_s * s.rho_km.norm())
}

impl Observation {
    /// The start of a watch of a motion by `w`.
    #[inline]
    pub(crate) fn new(w: &Watch, charged: bool) -> Self {
        let mut quantities: [Option<Quantity>; 4] = [
            Some(Quantity::Range),
            Some(Quantity::RadialCrossTrack),
            None,
            None,
        ];
        if charged {
            quantities[2] = w.zones.ellipsoid_km.map(Quantity::Ellipsoid);
        }
        quantities[3] = w.zones.corridor.map(|c| Quantity::CorridorCosine(c.axis));
        Observation {
            charged,
            quantities,
            speeds: None,
            prev: None,
            rates: [0.0; 4],
        }
    }

    /// The next sample of `m`, at `t`, into `w`.
    #[inline]
    pub(crate) fn push<M: Motion + ?Sized>(&mut self, w: &mut Watch, m: &M, t: f64, s: &HillState) {
        let charged = self.charged;
        w.point(t, s, charged);
        let Some((tp, sp)) = self.prev else {
            self.speeds = w
                .zones
                .speed
                .map(|l| [(f64::NAN, f64::NEG_INFINITY), (t, excess(s, &l))]);
            for (r, q) in self.rates.iter_mut().zip(&self.quantities) {
                *r = q.map_or(0.0, |q| q.rate(s));
            }
            self.prev = Some((t, *s));
            return;
        };
        for (ra, q) in self.rates.iter_mut().zip(&self.quantities) {
            let Some(q) = q else { continue };
            let rb = q.rate(s);
            if *ra < 0.0 && rb > 0.0 {
                let (tr, sr) = root(m, *q, (tp, *ra), (t, rb));
                w.point(tr, &sr, charged);
            }
            *ra = rb;
        }
        if let Some(c) = w.zones.corridor {
            w.corridor_entry(m, c, (tp, &sp), (t, s));
        }
        if let (Some(l), Some([a, b])) = (w.zones.speed, self.speeds.as_mut()) {
            let e = excess(s, &l);
            if b.1 >= a.1 && b.1 >= e && !w.closest.speed {
                let from = if a.0.is_nan() { b.0 } else { a.0 };
                w.closest.speed |= golden_max(m, |s| excess(s, &l), from, t) > 0.0;
            }
            (*a, *b) = (*b, (t, e));
        }
        self.prev = Some((t, *s));
    }

    /// The end of `m`, every sample pushed.
    #[inline]
    pub(crate) fn end<M: Motion + ?Sized>(self, w: &mut Watch, m: &M) {
        if let (Some(l), Some([a, b])) = (w.zones.speed, self.speeds) {
            // The coast's end, where the excess was still rising.
            if b.1 > a.1 && !w.closest.speed && !a.0.is_nan() {
                w.closest.speed |= golden_max(m, |s| excess(s, &l), a.0, b.0) > 0.0;
            }
        }
    }
}

/// What the drifts that follow burns that do not happen found, over all of a flight's burns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aborts {
    /// The least range over every drift (km).
    pub range_km: f64,
    /// The burn (0-based) whose drift came closest.
    pub worst_burn: Option<usize>,
    /// The least radial/cross-track separation over every drift (km).
    pub rc_km: f64,
    /// Whether any drift broke a zone.
    pub violated: bool,
}

impl Default for Aborts {
    fn default() -> Self {
        Aborts {
            range_km: f64::INFINITY,
            worst_burn: None,
            rc_km: f64::INFINITY,
            violated: false,
        }
    }
}

impl Aborts {
    /// Adds burn `burn`'s drift.
    pub fn add(&mut self, burn: usize, drift: &Closest) {
        if drift.range_km < self.range_km {
            self.range_km = drift.range_km;
            self.worst_burn = Some(burn);
        }
        self.rc_km = self.rc_km.min(drift.rc_km);
        self.violated |= drift.violated();
    }
}

/// A flight's path for a picture: its coasts sampled in the Hill frame, the chaser at each burn, and
/// where `abort_s` is set the drift from each burn as if it did not happen.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// How long each abort drift lasts (s); `None`: no drifts.
    pub abort_s: Option<f64>,
    /// The target's period (s): a coast is sampled at least [`TRACE_PER_REVOLUTION`] times in one.
    pub period_s: f64,
    /// The flight: time (s) and position (km, Hill axes), coast after coast.
    pub flight: Vec<(f64, Vec3)>,
    /// The chaser at each burn, before it (km, Hill axes).
    pub burns: Vec<Vec3>,
    /// Each burn's abort drift (km, Hill axes).
    pub drifts: Vec<Vec<Vec3>>,
}

/// Points a revolution of a traced coast.
pub const TRACE_PER_REVOLUTION: f64 = 96.0;

impl Trace {
    /// A trace of a flight about a target of period `period_s`, drifting `abort_s` from each burn.
    pub fn new(period_s: f64, abort_s: Option<f64>) -> Self {
        Trace {
            abort_s: abort_s.filter(|s| *s > 0.0),
            period_s,
            ..Default::default()
        }
    }

    fn sample(&self, m: &dyn Motion) -> Vec<(f64, Vec3)> {
        let (t0, t1) = m.span();
        let k = ((t1 - t0) / self.period_s * TRACE_PER_REVOLUTION)
            .ceil()
            .max(8.0) as usize;
        (0..=k)
            .map(|i| {
                let t = t0 + (t1 - t0) * i as f64 / k as f64;
                (t, m.at(t).rho_km)
            })
            .collect()
    }
}

impl super::Observer for Trace {
    const WATCHES: bool = true;
    fn coast<T: super::Truth>(
        &mut self,
        truth: &mut T,
        t_s: f64,
        leg: usize,
        _legs: usize,
    ) -> Result<(), super::Failure> {
        let m = truth
            .motion(t_s - truth.now_s())
            .map_err(|e| e.on_leg(leg))?;
        let points = self.sample(&*m);
        self.flight.extend(points);
        truth.coast_to(t_s, leg)
    }

    fn before_burn<T: super::Truth>(
        &mut self,
        truth: &T,
        _burn: usize,
        _burns: usize,
    ) -> Result<(), super::Failure> {
        self.burns.push(truth.hill().rho_km);
        if let Some(span) = self.abort_s {
            let m = truth.motion(span)?;
            let points = self.sample(&*m);
            self.drifts
                .push(points.into_iter().map(|(_, p)| p).collect());
        }
        Ok(())
    }
}
