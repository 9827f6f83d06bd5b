//! A JPL ephemeris file (SPK: DE440s, DE421, …) as the far world's Sun and Moon, read by ANISE.
//!
//! A file is read once a process: its path is kept with what was read from it, so that a run's
//! values stay `Copy` and every run of every scenario that names the file shares one reader.

use anise::almanac::Almanac;
use anise::constants::frames::{EARTH_J2000, MOON_J2000, SUN_J2000};
use rpod_physics::Vec3;
use rpod_physics::far::{BodyStates, SunMoon};
use std::sync::{Arc, Mutex};

/// An ephemeris file and what was read from it.
pub struct SpkFile {
    /// The path as the manifest resolves it.
    pub path: &'static str,
    almanac: Almanac,
    /// The span (TT seconds past J2000) over which the file has the Sun, the Moon and the Earth.
    pub covers_tt_s: (f64, f64),
    /// The file as the physics reads it.
    states: std::sync::OnceLock<Arc<dyn BodyStates>>,
}

impl SpkFile {
    /// The file as the far world's source of the Sun and the Moon.
    pub fn states(&'static self) -> Arc<dyn BodyStates> {
        self.states.get_or_init(|| Arc::new(Shared(self))).clone()
    }
}

impl std::fmt::Debug for SpkFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SpkFile({})", self.path)
    }
}

impl PartialEq for SpkFile {
    fn eq(&self, o: &SpkFile) -> bool {
        self.path == o.path
    }
}

/// A state as rpod's vectors.
fn state(s: &anise::math::cartesian::CartesianState) -> (Vec3, Vec3) {
    let (r, v) = (&s.radius_km, &s.velocity_km_s);
    (Vec3::new(r.x, r.y, r.z), Vec3::new(v.x, v.y, v.z))
}

impl BodyStates for SpkFile {
    /// TT is taken for TDB, the file's time (they differ by under 2 ms: the Moon moves 2 m).
    fn sun_moon(&self, t_tt_s: f64) -> SunMoon {
        let at = hifitime::Epoch::from_tdb_seconds(t_tt_s);
        let of = |body| {
            self.almanac
                .translate_geometric(body, EARTH_J2000, at)
                .map(|s| state(&s))
                .unwrap_or_else(|e| {
                    // The manifest's check keeps flights inside the file's span.
                    panic!("{}: no state at TDB {t_tt_s} s past J2000: {e}", self.path)
                })
        };
        (of(SUN_J2000), of(MOON_J2000))
    }
}

/// The files read so far.
static FILES: Mutex<Vec<&'static SpkFile>> = Mutex::new(Vec::new());

/// The file at `path`, read once a process, or why it cannot be.
pub fn open(path: &str) -> Result<&'static SpkFile, String> {
    let mut files = FILES.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(f) = files.iter().find(|f| f.path == path) {
        return Ok(f);
    }
    if !std::path::Path::new(path).is_file() {
        return Err(format!("no ephemeris file at {path}"));
    }
    let almanac = Almanac::default().load(path).map_err(|e| {
        format!("{path} is not an ephemeris file ANISE reads (an SPK such as de440s.bsp): {e}")
    })?;
    let mut covers = (f64::NEG_INFINITY, f64::INFINITY);
    for id in [10, 301, 399] {
        let (a, b) = almanac
            .spk_domain(id)
            .map_err(|e| format!("{path} lacks the Sun, the Moon or the Earth: {e}"))?;
        covers.0 = covers.0.max(a.to_tdb_seconds());
        covers.1 = covers.1.min(b.to_tdb_seconds());
    }
    let file: &'static SpkFile = Box::leak(Box::new(SpkFile {
        path: Box::leak(path.to_string().into_boxed_str()),
        almanac,
        covers_tt_s: covers,
        states: std::sync::OnceLock::new(),
    }));
    files.push(file);
    Ok(file)
}

/// A file read once, as the physics sees a source.
#[derive(Debug)]
struct Shared(&'static SpkFile);

impl BodyStates for Shared {
    fn sun_moon(&self, t_tt_s: f64) -> SunMoon {
        self.0.sun_moon(t_tt_s)
    }
}
