//! Errors a real flight meets: initial offsets, navigation (knowledge) errors at every burn, and burn
//! execution errors after the Gates model (1963). Each kind draws from its own random stream, so that
//! changing one sigma leaves the others' draws, run by run, unchanged (common random numbers).

use crate::{HillState, Vec3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// 1-sigma dispersions in the manifest's units (m, m/s, fraction, deg).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sigmas {
    /// Initial position error, per Hill axis (m).
    pub initial_position_m: f64,
    /// Initial velocity error, per Hill axis (m/s).
    pub initial_velocity_mps: f64,
    /// Gates: proportional magnitude error (a fraction of the burn).
    pub burn_magnitude: f64,
    /// Gates: fixed magnitude error (m/s).
    pub burn_magnitude_fixed_mps: f64,
    /// Gates: proportional pointing error (an angle).
    pub burn_pointing_deg: f64,
    /// Gates: fixed pointing error, per perpendicular axis (m/s).
    pub burn_pointing_fixed_mps: f64,
    /// Navigation position error at each burn, per Hill axis (m).
    pub nav_position_m: f64,
    /// Navigation velocity error at each burn, per Hill axis (m/s).
    pub nav_velocity_mps: f64,
}

impl Sigmas {
    /// The sigmas in the order of the fields (and of the manifest's `[scenario.dispersion]` keys):
    /// initial position and velocity, Gates' four, navigation position and velocity.
    #[inline]
    pub fn from_array(s: [f64; 8]) -> Self {
        Sigmas {
            initial_position_m: s[0],
            initial_velocity_mps: s[1],
            burn_magnitude: s[2],
            burn_magnitude_fixed_mps: s[3],
            burn_pointing_deg: s[4],
            burn_pointing_fixed_mps: s[5],
            nav_position_m: s[6],
            nav_velocity_mps: s[7],
        }
    }

    /// Gates' covariance of the execution error of a burn commanded as `c_kmps` (km²/s²), as
    /// [`Dispersed`] draws it: σ_along along the burn, σ_perp on each axis across it (for a zero
    /// burn, x is its axis).
    pub fn gates_covariance(&self, c_kmps: Vec3) -> [[f64; 3]; 3] {
        let c2 = c_kmps.norm2();
        let (mf, mp) = (self.burn_magnitude_fixed_mps * 1e-3, self.burn_magnitude);
        let (pf, pp) = (
            self.burn_pointing_fixed_mps * 1e-3,
            self.burn_pointing_deg.to_radians(),
        );
        let along2 = mf * mf + mp * mp * c2;
        let perp2 = pf * pf + pp * pp * c2;
        let u = if c2 > 0.0 {
            c_kmps * (1.0 / c2.sqrt())
        } else {
            Vec3::new(1.0, 0.0, 0.0)
        };
        let u = u.to_array();
        std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                (if i == j { perp2 } else { 0.0 }) + (along2 - perp2) * u[i] * u[j]
            })
        })
    }

    /// Whether the initial state is dispersed.
    #[inline]
    pub fn any_initial(&self) -> bool {
        self.initial_position_m > 0.0 || self.initial_velocity_mps > 0.0
    }
    /// Whether navigation is dispersed.
    #[inline]
    pub fn any_nav(&self) -> bool {
        self.nav_position_m > 0.0 || self.nav_velocity_mps > 0.0
    }
    /// Whether burns are executed with errors.
    #[inline]
    pub fn any_execution(&self) -> bool {
        self.burn_magnitude > 0.0
            || self.burn_magnitude_fixed_mps > 0.0
            || self.burn_pointing_deg > 0.0
            || self.burn_pointing_fixed_mps > 0.0
    }
    /// Whether anything is dispersed.
    #[inline]
    pub fn any(&self) -> bool {
        self.any_initial() || self.any_nav() || self.any_execution()
    }
}

/// How errors enter a flight.
pub trait Perturb {
    /// Whether it is shown each coast before the coast is flown (a filter measures along them): a
    /// constant, so that a flight navigated otherwise pays nothing.
    const MEASURES: bool = false;
    /// The coast about to be flown: the truth's free motion over it.
    #[inline(always)]
    fn coast(&mut self, _motion: &dyn super::watch::Motion) {}
    /// The error added to the planned initial state.
    fn initial_error(&mut self) -> HillState;
    /// What guidance believes the relative state is.
    fn navigate(&mut self, truth: HillState) -> HillState;
    /// The velocity change a commanded burn really gives.
    fn execute(&mut self, commanded_kmps: Vec3) -> Vec3;
}

/// No errors at all.
#[derive(Clone, Copy, Debug)]
pub struct Nominal;

impl Perturb for Nominal {
    #[inline]
    fn initial_error(&mut self) -> HillState {
        HillState::default()
    }
    #[inline]
    fn navigate(&mut self, truth: HillState) -> HillState {
        truth
    }
    #[inline]
    fn execute(&mut self, commanded_kmps: Vec3) -> Vec3 {
        commanded_kmps
    }
}

/// Drawn errors, with the tallies a dataset row records.
pub struct Dispersed<R: Rng> {
    // Internal units: km and km/s, radians.
    init_pos_km: f64,
    init_vel_kmps: f64,
    nav_pos_km: f64,
    nav_vel_kmps: f64,
    mag_prop: f64,
    mag_fixed_kmps: f64,
    point_prop_rad: f64,
    point_fixed_kmps: f64,
    exec: bool,
    rng_initial: R,
    rng_nav: R,
    rng_exec: R,
    /// The initial state error drawn (km, km/s).
    pub drawn_initial: HillState,
    /// Sum over burns of |executed - commanded| (km/s), but for the last burn's (see
    /// [`Dispersed::execution_error_kmps`]).
    execution_error_sum_kmps: f64,
    /// The last burn's |executed - commanded|^2, not yet in the sum.
    last_error_norm2: f64,
    /// Sum over burns of the squared navigation position error (km^2).
    pub nav_pos_sq_km2: f64,
    /// Sum over burns of the squared navigation velocity error (km^2/s^2).
    pub nav_vel_sq_km2s2: f64,
    /// Burns seen so far.
    pub burns_seen: u32,
}

/// Three standard normal deviates times `sigma`: the three `rand_distr`'s `StandardNormal` draws one
/// after another, bit for bit. The ziggurat's fast path (about 99 % of draws: one number, a
/// multiplication and a comparison) is taken for all three as straight-line code; when any of the
/// three leaves it (about 3.5 % of the time), `StandardNormal` draws the three from where the
/// generator was. One branch for three draws rather than one for each: 3 % faster end to end (six at a
/// time, for navigation, measured slower again).
#[inline(always)]
fn normal3<R: Rng + Clone>(rng: &mut R, sigma: f64) -> Vec3 {
    // Drawn from a copy, kept only if all three stay on the fast path: the copy can live in
    // registers, where a saved state to set back went through memory.
    let mut r = rng.clone();
    let mut fast = true;
    let mut d = || {
        let bits = r.next_u64();
        let i = (bits & 0xff) as usize;
        // rand_distr: the upper 52 bits as a float in [2, 4), less 3: a uniform in [-1, 1).
        let u = f64::from_bits((bits >> 12) | (1024u64 << 52)) - 3.0;
        let x = u * ZIG_NORM_X[i];
        fast &= x.abs() < ZIG_NORM_X[i + 1];
        x
    };
    let v = Vec3::new(d(), d(), d());
    if fast {
        *rng = r;
        v * sigma
    } else {
        off_the_fast_path(rng) * sigma
    }
}

#[cold]
#[inline(never)]
fn off_the_fast_path<R: Rng>(rng: &mut R) -> Vec3 {
    let mut d = || -> f64 { StandardNormal.sample(rng) };
    Vec3::new(d(), d(), d())
}

impl<R: Rng + Clone> Dispersed<R> {
    /// The errors of `s`, each kind drawn from its own stream.
    #[inline]
    pub fn new(s: &Sigmas, rng_initial: R, rng_nav: R, rng_exec: R) -> Self {
        Dispersed {
            init_pos_km: s.initial_position_m * 1e-3,
            init_vel_kmps: s.initial_velocity_mps * 1e-3,
            nav_pos_km: s.nav_position_m * 1e-3,
            nav_vel_kmps: s.nav_velocity_mps * 1e-3,
            mag_prop: s.burn_magnitude,
            mag_fixed_kmps: s.burn_magnitude_fixed_mps * 1e-3,
            point_prop_rad: s.burn_pointing_deg.to_radians(),
            point_fixed_kmps: s.burn_pointing_fixed_mps * 1e-3,
            exec: s.any_execution(),
            rng_initial,
            rng_nav,
            rng_exec,
            drawn_initial: HillState::default(),
            execution_error_sum_kmps: 0.0,
            last_error_norm2: 0.0,
            nav_pos_sq_km2: 0.0,
            nav_vel_sq_km2s2: 0.0,
            burns_seen: 0,
        }
    }
}

impl<R: Rng> Dispersed<R> {
    /// Sum over burns of |executed - commanded| (km/s).
    #[inline]
    pub fn execution_error_kmps(&self) -> f64 {
        self.execution_error_sum_kmps + self.last_error_norm2.sqrt()
    }
}

impl<R: Rng + Clone> Perturb for Dispersed<R> {
    #[inline]
    fn initial_error(&mut self) -> HillState {
        // Position then velocity, always both, so the velocity draws do not depend on the position sigma.
        let p = normal3(&mut self.rng_initial, self.init_pos_km);
        let v = normal3(&mut self.rng_initial, self.init_vel_kmps);
        self.drawn_initial = HillState::new(p, v);
        self.drawn_initial
    }

    #[inline(always)]
    fn navigate(&mut self, truth: HillState) -> HillState {
        self.burns_seen += 1;
        if self.nav_pos_km == 0.0 && self.nav_vel_kmps == 0.0 {
            return truth;
        }
        let dp = normal3(&mut self.rng_nav, self.nav_pos_km);
        let dv = normal3(&mut self.rng_nav, self.nav_vel_kmps);
        self.nav_pos_sq_km2 += dp.norm2();
        self.nav_vel_sq_km2s2 += dv.norm2();
        HillState::new(truth.rho_km + dp, truth.rhodot_kmps + dv)
    }

    #[inline(always)]
    fn execute(&mut self, commanded_kmps: Vec3) -> Vec3 {
        if !self.exec {
            return commanded_kmps;
        }
        // Gates: sigma_along along the burn, sigma_perp on each perpendicular axis. The projections of
        // one isotropic standard normal z give all three independent components without building a
        // basis: err = u (z.u) s_along + (z - u (z.u)) s_perp = z s_perp + c (z.c / c.c) (s_along - s_perp),
        // for the commanded burn c and its unit vector u. Written with c.c, it takes no |c| and one
        // division: square roots and divisions were what a burn waited on (3 % end to end).
        let z = normal3(&mut self.rng_exec, 1.0);
        let c2 = commanded_kmps.norm2();
        let s_along =
            (self.mag_fixed_kmps * self.mag_fixed_kmps + self.mag_prop * self.mag_prop * c2).sqrt();
        let s_perp = (self.point_fixed_kmps * self.point_fixed_kmps
            + self.point_prop_rad * self.point_prop_rad * c2)
            .sqrt();
        // A zero burn has no direction of its own: any axis is its axis.
        let (c, along) = if c2 > 0.0 {
            (commanded_kmps, z.dot(commanded_kmps) / c2)
        } else {
            (Vec3::new(1.0, 0.0, 0.0), z.x)
        };
        let err = z * s_perp + c * (along * (s_along - s_perp));
        // The square root of the last burn's error, not this one's: it has long been computed, and
        // its root no longer waits at the end of this burn's chain (with the flights' |Δv| likewise,
        // 1 to 2 % end to end). The sum is the same, in the same order.
        self.execution_error_sum_kmps += self.last_error_norm2.sqrt();
        self.last_error_norm2 = err.norm2();
        commanded_kmps + err
    }
}

/// One burn as a [`Log`] saw it (Hill axes, km and km/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BurnLog {
    /// The true relative state at the burn.
    pub truth: HillState,
    /// The navigated (estimated) relative state.
    pub estimate: HillState,
    /// The Δv guidance commanded.
    pub commanded_kmps: Vec3,
    /// The Δv executed.
    pub executed_kmps: Vec3,
}

/// Wraps a [`Perturb`] and records every burn's draws: what `rpod replay` prints.
pub struct Log<P: Perturb> {
    /// The perturbation logged.
    pub inner: P,
    /// Every burn, in order.
    pub burns: Vec<BurnLog>,
    /// The initial state error drawn.
    pub initial_error: HillState,
}

impl<P: Perturb> Log<P> {
    /// Logs `inner`'s draws.
    #[inline]
    pub fn new(inner: P) -> Self {
        Log {
            inner,
            burns: Vec::new(),
            initial_error: HillState::default(),
        }
    }
}

impl<P: Perturb> Perturb for Log<P> {
    const MEASURES: bool = P::MEASURES;
    #[inline]
    fn coast(&mut self, motion: &dyn super::watch::Motion) {
        self.inner.coast(motion);
    }
    #[inline]
    fn initial_error(&mut self) -> HillState {
        self.initial_error = self.inner.initial_error();
        self.initial_error
    }
    #[inline]
    fn navigate(&mut self, truth: HillState) -> HillState {
        let estimate = self.inner.navigate(truth);
        self.burns.push(BurnLog {
            truth,
            estimate,
            ..Default::default()
        });
        estimate
    }
    #[inline]
    fn execute(&mut self, commanded_kmps: Vec3) -> Vec3 {
        let executed = self.inner.execute(commanded_kmps);
        if let Some(b) = self.burns.last_mut() {
            b.commanded_kmps = commanded_kmps;
            b.executed_kmps = executed;
        }
        executed
    }
}

// rand_distr 0.6's table of the normal ziggurat's layer edges (src/ziggurat_tables.rs, generated by
// its ziggurat_tables.py; MIT or Apache-2.0, Copyright the Rand project developers), which rand_distr
// keeps private: the fast path above must use the very same numbers.
#[rustfmt::skip]
#[allow(clippy::excessive_precision)] // verbatim
static ZIG_NORM_X: [f64; 257] =
    [3.910757959537090045, 3.654152885361008796, 3.449278298560964462, 3.320244733839166074,
     3.224575052047029100, 3.147889289517149969, 3.083526132001233044, 3.027837791768635434,
     2.978603279880844834, 2.934366867207854224, 2.894121053612348060, 2.857138730872132548,
     2.822877396825325125, 2.790921174000785765, 2.760944005278822555, 2.732685359042827056,
     2.705933656121858100, 2.680514643284522158, 2.656283037575502437, 2.633116393630324570,
     2.610910518487548515, 2.589575986706995181, 2.569035452680536569, 2.549221550323460761,
     2.530075232158516929, 2.511544441625342294, 2.493583041269680667, 2.476149939669143318,
     2.459208374333311298, 2.442725318198956774, 2.426670984935725972, 2.411018413899685520,
     2.395743119780480601, 2.380822795170626005, 2.366237056715818632, 2.351967227377659952,
     2.337996148795031370, 2.324308018869623016, 2.310888250599850036, 2.297723348901329565,
     2.284800802722946056, 2.272108990226823888, 2.259637095172217780, 2.247375032945807760,
     2.235313384928327984, 2.223443340090905718, 2.211756642882544366, 2.200245546609647995,
     2.188902771624720689, 2.177721467738641614, 2.166695180352645966, 2.155817819875063268,
     2.145083634046203613, 2.134487182844320152, 2.124023315687815661, 2.113687150684933957,
     2.103474055713146829, 2.093379631137050279, 2.083399693996551783, 2.073530263516978778,
     2.063767547809956415, 2.054107931648864849, 2.044547965215732788, 2.035084353727808715,
     2.025713947862032960, 2.016433734904371722, 2.007240830558684852, 1.998132471356564244,
     1.989106007615571325, 1.980158896898598364, 1.971288697931769640, 1.962493064942461896,
     1.953769742382734043, 1.945116560006753925, 1.936531428273758904, 1.928012334050718257,
     1.919557336591228847, 1.911164563769282232, 1.902832208548446369, 1.894558525668710081,
     1.886341828534776388, 1.878180486290977669, 1.870072921069236838, 1.862017605397632281,
     1.854013059758148119, 1.846057850283119750, 1.838150586580728607, 1.830289919680666566,
     1.822474540091783224, 1.814703175964167636, 1.806974591348693426, 1.799287584547580199,
     1.791640986550010028, 1.784033659547276329, 1.776464495522344977, 1.768932414909077933,
     1.761436365316706665, 1.753975320315455111, 1.746548278279492994, 1.739154261283669012,
     1.731792314050707216, 1.724461502945775715, 1.717160915015540690, 1.709889657069006086,
     1.702646854797613907, 1.695431651932238548, 1.688243209434858727, 1.681080704722823338,
     1.673943330923760353, 1.666830296159286684, 1.659740822855789499, 1.652674147080648526,
     1.645629517902360339, 1.638606196773111146, 1.631603456932422036, 1.624620582830568427,
     1.617656869570534228, 1.610711622367333673, 1.603784156023583041, 1.596873794420261339,
     1.589979870021648534, 1.583101723393471438, 1.576238702733332886, 1.569390163412534456,
     1.562555467528439657, 1.555733983466554893, 1.548925085471535512, 1.542128153226347553,
     1.535342571438843118, 1.528567729435024614, 1.521803020758293101, 1.515047842773992404,
     1.508301596278571965, 1.501563685112706548, 1.494833515777718391, 1.488110497054654369,
     1.481394039625375747, 1.474683555695025516, 1.467978458615230908, 1.461278162507407830,
     1.454582081885523293, 1.447889631277669675, 1.441200224845798017, 1.434513276002946425,
     1.427828197027290358, 1.421144398672323117, 1.414461289772464658, 1.407778276843371534,
     1.401094763676202559, 1.394410150925071257, 1.387723835686884621, 1.381035211072741964,
     1.374343665770030531, 1.367648583594317957, 1.360949343030101844, 1.354245316759430606,
     1.347535871177359290, 1.340820365893152122, 1.334098153216083604, 1.327368577624624679,
     1.320630975217730096, 1.313884673146868964, 1.307128989027353860, 1.300363230327433728,
     1.293586693733517645, 1.286798664489786415, 1.279998415710333237, 1.273185207661843732,
     1.266358287014688333, 1.259516886060144225, 1.252660221891297887, 1.245787495544997903,
     1.238897891102027415, 1.231990574742445110, 1.225064693752808020, 1.218119375481726552,
     1.211153726239911244, 1.204166830140560140, 1.197157747875585931, 1.190125515422801650,
     1.183069142678760732, 1.175987612011489825, 1.168879876726833800, 1.161744859441574240,
     1.154581450355851802, 1.147388505416733873, 1.140164844363995789, 1.132909248648336975,
     1.125620459211294389, 1.118297174115062909, 1.110938046009249502, 1.103541679420268151,
     1.096106627847603487, 1.088631390649514197, 1.081114409698889389, 1.073554065787871714,
     1.065948674757506653, 1.058296483326006454, 1.050595664586207123, 1.042844313139370538,
     1.035040439828605274, 1.027181966030751292, 1.019266717460529215, 1.011292417434978441,
     1.003256679539591412, 0.995156999629943084, 0.986990747093846266, 0.978755155288937750,
     0.970447311058864615, 0.962064143217605250, 0.953602409875572654, 0.945058684462571130,
     0.936429340280896860, 0.927710533396234771, 0.918898183643734989, 0.909987953490768997,
     0.900975224455174528, 0.891855070726792376, 0.882622229578910122, 0.873271068082494550,
     0.863795545546826915, 0.854189171001560554, 0.844444954902423661, 0.834555354079518752,
     0.824512208745288633, 0.814306670128064347, 0.803929116982664893, 0.793369058833152785,
     0.782615023299588763, 0.771654424216739354, 0.760473406422083165, 0.749056662009581653,
     0.737387211425838629, 0.725446140901303549, 0.713212285182022732, 0.700661841097584448,
     0.687767892786257717, 0.674499822827436479, 0.660822574234205984, 0.646695714884388928,
     0.632072236375024632, 0.616896989996235545, 0.601104617743940417, 0.584616766093722262,
     0.567338257040473026, 0.549151702313026790, 0.529909720646495108, 0.509423329585933393,
     0.487443966121754335, 0.463634336771763245, 0.437518402186662658, 0.408389134588000746,
     0.375121332850465727, 0.335737519180459465, 0.286174591747260509, 0.215241895913273806,
     0.000000000000000000];
