//! The lanes' kernel for every world but the point mass and J2's: the zonal terms to J6, drag, and
//! the far world's Sun, Moon and radiation pressure, with its step cap at the Earth's shadow. Each
//! term is [`crate::forces::ForceModel::pair_accelerations`]'s operations, in its order, on every
//! lane at once; what branches by lane (drag's layers, where the Sun and the Moon are at the lane's
//! time, the sunlit share) is each lane's own call of the scalar term.

// Loops over a lane index are the form in which the compiler makes one vector operation of them.
#![allow(clippy::needless_range_loop)]

use super::{Forces, L, LANES, State, drag_of, lane_of};
use crate::Vec3;
use crate::far::{FarTerms, MU_MOON_KM3_S2, MU_SUN_KM3_S2, srp_acceleration};
use crate::ode::Dynamics;
use crate::pair::Pair;

/// The constants of the lanes' forces, lane by lane, and each lane's pair.
pub(super) struct Consts {
    mu: L,
    /// The zonal terms' degree (the same in every lane; 0 for none).
    degree: usize,
    zonal_mu: L,
    radius_km: L,
    /// J_k by degree, lane by lane.
    j: [L; 7],
    drag: bool,
    /// The far world's terms (the same in every lane).
    far: Option<FarTerms>,
    t0_s: L,
    /// Cr·A/m of the target and the chaser.
    areas_m2_kg: [L; 2],
    pairs: [Pair; LANES],
}

impl Consts {
    /// Every lane `pair`'s.
    pub(super) fn new(pair: &Pair) -> Consts {
        let mut c = Consts {
            mu: [0.0; LANES],
            degree: pair.forces.zonal.map_or(0, |z| z.degree),
            zonal_mu: [0.0; LANES],
            radius_km: [0.0; LANES],
            j: [[0.0; LANES]; 7],
            drag: false,
            far: pair.forces.far.as_ref().map(|f| f.terms),
            t0_s: [0.0; LANES],
            areas_m2_kg: [[0.0; LANES]; 2],
            pairs: std::array::from_fn(|_| pair.clone()),
        };
        for l in 0..LANES {
            c.set_lane(l, pair);
        }
        c
    }

    /// Every lane's zonal acceleration added to `a`, as [`crate::forces::Zonal::acceleration_at`]
    /// gives it.
    #[inline(always)]
    fn add_zonal(&self, r: &[L; 3], inv_r: &L, a: &mut [L; 3]) {
        let [x, y, z] = r;
        match self.degree {
            2 => {
                for l in 0..LANES {
                    let inv_r2 = inv_r[l] * inv_r[l];
                    let s2 = z[l] * z[l] * inv_r2;
                    let q = self.radius_km[l] * self.radius_km[l] * inv_r2;
                    let k = -1.5 * self.j[2][l] * self.zonal_mu[l] * q * inv_r2 * inv_r[l];
                    let w = 5.0 * s2;
                    a[0][l] += k * x[l] * (1.0 - w);
                    a[1][l] += k * y[l] * (1.0 - w);
                    a[2][l] += k * z[l] * (3.0 - w);
                }
            }
            6 => {
                // The Legendre polynomials and their derivatives by recurrence, then the sum.
                const INV: [f64; 7] = [1.0, 0.5, 1.0 / 3.0, 0.25, 0.2, 1.0 / 6.0, 1.0 / 7.0];
                for l in 0..LANES {
                    let s = z[l] * inv_r[l];
                    let (mut p, mut dp) = ([0.0; 7], [0.0; 7]);
                    p[0] = 1.0;
                    p[1] = s;
                    dp[1] = 1.0;
                    for n in 1..6 {
                        let nf = n as f64;
                        p[n + 1] = ((2.0 * nf + 1.0) * s * p[n] - nf * p[n - 1]) * INV[n];
                        dp[n + 1] = dp[n - 1] + (2.0 * nf + 1.0) * p[n];
                    }
                    let q = self.radius_km[l] * inv_r[l];
                    let mut qk = q;
                    let (mut radial, mut axial) = (0.0, 0.0);
                    for k in 2..=6 {
                        qk *= q;
                        let c = self.j[k][l] * qk;
                        radial += c * ((k as f64 + 1.0) * p[k] + s * dp[k]);
                        axial += c * dp[k];
                    }
                    let scale = self.zonal_mu[l] * inv_r[l] * inv_r[l];
                    let f = scale * radial * inv_r[l];
                    let zz = z[l] * f - scale * axial;
                    a[0][l] += x[l] * f;
                    a[1][l] += y[l] * f;
                    a[2][l] += zz;
                }
            }
            _ => {}
        }
    }

    /// Every lane's far-world acceleration added to `a`, as [`FarWorld::accelerations`] gives it.
    #[inline(always)]
    fn add_far(&self, terms: FarTerms, t: &L, r: &[[L; 3]; 2], a: &mut [[L; 3]; 2]) {
        let (mut sun, mut moon) = ([[0.0; LANES]; 3], [[0.0; LANES]; 3]);
        for l in 0..LANES {
            let world = self.pairs[l].forces.far.as_ref();
            let (s, m) = world
                .expect("a far world in every lane")
                .ephemeris
                .at(self.t0_s[l] + t[l]);
            (sun[0][l], sun[1][l], sun[2][l]) = (s.x, s.y, s.z);
            (moon[0][l], moon[1][l], moon[2][l]) = (m.x, m.y, m.z);
        }
        let mut f = [[[0.0; LANES]; 3]; 2];
        for (on, mu, body) in [
            (terms.sun, MU_SUN_KM3_S2, &sun),
            (terms.moon, MU_MOON_KM3_S2, &moon),
        ] {
            if !on {
                continue;
            }
            // The indirect term, the body's pull on the Earth's centre.
            let on_earth = pull(mu, body);
            for b in 0..2 {
                let d: [L; 3] =
                    std::array::from_fn(|i| std::array::from_fn(|l| body[i][l] - r[b][i][l]));
                let p = pull(mu, &d);
                for i in 0..3 {
                    for l in 0..LANES {
                        f[b][i][l] += p[i][l] - on_earth[i][l];
                    }
                }
            }
        }
        if terms.srp {
            for b in 0..2 {
                for l in 0..LANES {
                    let v3 = |w: &[L; 3]| Vec3::new(w[0][l], w[1][l], w[2][l]);
                    let s = srp_acceleration(v3(&r[b]), v3(&sun), self.areas_m2_kg[b][l]);
                    f[b][0][l] += s.x;
                    f[b][1][l] += s.y;
                    f[b][2][l] += s.z;
                }
            }
        }
        for b in 0..2 {
            for i in 0..3 {
                for l in 0..LANES {
                    a[b][i][l] += f[b][i][l];
                }
            }
        }
    }
}

/// μ d/|d|³ in every lane, as [`crate::far`]'s point mass pulls.
#[inline(always)]
fn pull(mu: f64, d: &[L; 3]) -> [L; 3] {
    let k: L = std::array::from_fn(|l| {
        let d2 = d[0][l] * d[0][l] + d[1][l] * d[1][l] + d[2][l] * d[2][l];
        mu / (d2 * d2.sqrt())
    });
    std::array::from_fn(|i| std::array::from_fn(|l| d[i][l] * k[l]))
}

impl Forces for Consts {
    #[inline(always)]
    fn rate(&self, t: &L, y: &State) -> State {
        let mut out = [[0.0; LANES]; 12];
        out[..3].copy_from_slice(&y[3..6]);
        out[6..9].copy_from_slice(&y[9..12]);
        // The target's position and velocity, then the chaser's (the target's plus the offset).
        let (mut r, mut v) = ([[[0.0; LANES]; 3]; 2], [[[0.0; LANES]; 3]; 2]);
        for i in 0..3 {
            for l in 0..LANES {
                r[0][i][l] = y[i][l];
                r[1][i][l] = y[i][l] + y[6 + i][l];
                v[0][i][l] = y[3 + i][l];
                v[1][i][l] = y[3 + i][l] + y[9 + i][l];
            }
        }
        let mut a = [[[0.0; LANES]; 3]; 2];
        let mut norms = [[0.0; LANES]; 2];
        for b in 0..2 {
            let [x, yy, z] = r[b];
            let mut inv_r = [0.0; LANES];
            for l in 0..LANES {
                let n = (x[l] * x[l] + yy[l] * yy[l] + z[l] * z[l]).sqrt();
                norms[b][l] = n;
                inv_r[l] = 1.0 / n;
                let s = -self.mu[l] * inv_r[l] * inv_r[l] * inv_r[l];
                a[b][0][l] = x[l] * s;
                a[b][1][l] = yy[l] * s;
                a[b][2][l] = z[l] * s;
            }
            self.add_zonal(&r[b], &inv_r, &mut a[b]);
        }
        if self.drag {
            for l in 0..LANES {
                drag_of(&self.pairs[l], &r, &v, &norms, &mut a, l);
            }
        }
        if let Some(terms) = self.far {
            self.add_far(terms, t, &r, &mut a);
        }
        for i in 0..3 {
            for l in 0..LANES {
                out[3 + i][l] = a[0][i][l];
                out[9 + i][l] = a[1][i][l] - a[0][i][l];
            }
        }
        out
    }

    #[inline(always)]
    fn pair(&self, l: usize) -> &Pair {
        &self.pairs[l]
    }

    #[inline]
    fn set_lane(&mut self, l: usize, pair: &Pair) {
        // The kernel's degree and terms are its first pair's: a pair of another kind would fly
        // with the wrong forces.
        assert_eq!(
            pair.lane_kind(),
            self.pairs[0].lane_kind(),
            "one kind of world"
        );
        let z = pair.forces.zonal;
        self.mu[l] = pair.forces.point_mass.mu;
        self.zonal_mu[l] = z.map_or(0.0, |z| z.mu);
        self.radius_km[l] = z.map_or(0.0, |z| z.radius_km);
        for k in 0..7 {
            self.j[k][l] = z.map_or(0.0, |z| z.j[k]);
        }
        self.t0_s[l] = pair.t0_s;
        self.areas_m2_kg[0][l] = pair.target.srp_m2_kg;
        self.areas_m2_kg[1][l] = pair.chaser.srp_m2_kg;
        self.pairs[l].clone_from(pair);
        self.drag = self.pairs.iter().any(|p| p.forces.drag.is_some());
    }

    #[inline(always)]
    fn max_step(&self, l: usize, t: f64, y: &State) -> f64 {
        match self.far {
            Some(terms) if terms.srp => self.pairs[l].max_step(t, &lane_of(y, l)),
            _ => f64::INFINITY,
        }
    }
}
