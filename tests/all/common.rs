#![allow(dead_code)]

use rpod_physics::maneuver::watch::Motion;
use rpod_physics::maneuver::{Failure, Truth};
use rpod_physics::{HillState, InertialState, Vec3};

pub fn assert_close(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} (tolerance {tol}, off by {:e})",
        (got - want).abs()
    );
}

pub fn assert_vec_close(got: Vec3, want: Vec3, tol: f64, what: &str) {
    for i in 0..3 {
        assert_close(got[i], want[i], tol, &format!("{what}[{i}]"));
    }
}

pub fn state(r: [f64; 3], v: [f64; 3]) -> InertialState {
    InertialState::new(Vec3::from_array(r), Vec3::from_array(v))
}

/// The state of a conic from its elements (a km, e, i, raan, argp, true anomaly; radians).
pub fn from_elements(
    mu: f64,
    a: f64,
    e: f64,
    i: f64,
    raan: f64,
    argp: f64,
    nu: f64,
) -> InertialState {
    let p = a * (1.0 - e * e);
    let r = p / (1.0 + e * nu.cos());
    let rp = Vec3::new(r * nu.cos(), r * nu.sin(), 0.0);
    let vp = Vec3::new(
        -(mu / p).sqrt() * nu.sin(),
        (mu / p).sqrt() * (e + nu.cos()),
        0.0,
    );
    let rot = |v: Vec3| {
        let (so, co) = raan.sin_cos();
        let (ci, si) = (i.cos(), i.sin());
        let (cw, sw) = (argp.cos(), argp.sin());
        let m = [
            [co * cw - so * sw * ci, -co * sw - so * cw * ci, so * si],
            [so * cw + co * sw * ci, -so * sw + co * cw * ci, -co * si],
            [sw * si, cw * si, ci],
        ];
        Vec3::new(
            m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z,
        )
    };
    InertialState::new(rot(rp), rot(vp))
}

/// A small deterministic generator for test inputs (SplitMix64), independent of the engine's.
pub struct TestRng(pub u64);

impl TestRng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

pub fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (
        m,
        (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt(),
    )
}

/// Keeps a refused manifest and what the command line said of it, for python/tests.
pub fn keep_case(name: &str, text: &str, line: Option<usize>, key: &str, what: &str, said: &str) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("bad-manifests")
        .join(name);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("bad.toml"), text).unwrap();
    let message = said
        .trim_end()
        .strip_prefix("rpod: ")
        .unwrap_or(said.trim_end());
    let line = line.map_or("null".to_string(), |l| l.to_string());
    let json = format!(
        "{{\"line\": {line}, \"key\": {}, \"what\": {}, \"message\": {}}}\n",
        json_string(key),
        json_string(what),
        json_string(message)
    );
    std::fs::write(dir.join("expect.json"), json).unwrap();
}

fn json_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out + "\""
}

/// A world that records the state a flight starts from and otherwise passes everything to the one it
/// wraps, saying nothing more of it: a two-body world wrapped is not known as one, so that its coasts
/// and drifts are watched one at a time.
pub struct Recorder<T: Truth> {
    pub inner: T,
    pub initial: Option<HillState>,
}

impl<T: Truth> Recorder<T> {
    pub fn new(inner: T) -> Self {
        Recorder {
            inner,
            initial: None,
        }
    }
}

impl<T: Truth> Truth for Recorder<T> {
    fn reset(&mut self, initial: HillState) {
        self.initial = Some(initial);
        self.inner.reset(initial);
    }
    fn coast_to(&mut self, t_s: f64, leg: usize) -> Result<(), Failure> {
        self.inner.coast_to(t_s, leg)
    }
    fn hill(&self) -> HillState {
        self.inner.hill()
    }
    fn apply_dv(&mut self, dv: Vec3) {
        self.inner.apply_dv(dv)
    }
    fn exact_velocity(&self, rho: Vec3, aim: Vec3, dt: f64, leg: usize) -> Result<Vec3, Failure> {
        self.inner.exact_velocity(rho, aim, dt, leg)
    }
    fn motion(&self, dt: f64) -> Result<Box<dyn Motion>, Failure> {
        self.inner.motion(dt)
    }
    fn now_s(&self) -> f64 {
        self.inner.now_s()
    }
}
