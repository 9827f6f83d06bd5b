//! The statistics the engine and the analysis share: Welford's tally of moments, Student-t
//! quantiles and the mean's interval (the stopping rule and the summary), Clopper–Pearson intervals
//! of a proportion and the distribution-free intervals of a quantile from order statistics (the
//! summary), Welch's test, z tests, Holm's correction (the regression) and least-squares fits by faer
//! with their confidence intervals (the trends).

use statrs::distribution::{Beta, Binomial, ContinuousCDF, DiscreteCDF, Normal, StudentsT};

/// The `p` quantile of Student's t with `dof` degrees of freedom.
pub fn t_quantile(p: f64, dof: f64) -> f64 {
    if !(dof > 0.0) {
        return f64::NAN;
    }
    if dof > 1e7 {
        return Normal::new(0.0, 1.0).expect("unit normal").inverse_cdf(p);
    }
    StudentsT::new(0.0, 1.0, dof)
        .expect("valid t")
        .inverse_cdf(p)
}

/// Half-width of the 95 % confidence interval of a mean from `n` samples of standard deviation `std`.
pub fn mean_ci95(std: f64, n: f64) -> f64 {
    if n < 2.0 {
        return f64::NAN;
    }
    t_quantile(0.975, n - 1.0) * std / n.sqrt()
}

/// Count, mean and sum of squared deviations, by Welford's update (free of cancellation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    /// Values added.
    pub n: u64,
    mean: f64,
    m2: f64,
}

impl Moments {
    /// Adds one value.
    pub fn add(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }
    /// The mean so far: 0 before any value.
    pub fn running_mean(&self) -> f64 {
        self.mean
    }
    /// The mean, where there is a value.
    pub fn mean(&self) -> Option<f64> {
        (self.n > 0).then_some(self.mean)
    }
    /// The sample standard deviation, where there are two values.
    pub fn std(&self) -> Option<f64> {
        (self.n > 1).then(|| (self.m2 / (self.n - 1) as f64).sqrt())
    }
}

/// The Clopper–Pearson (exact, equal-tailed) 95 % interval of a proportion from `k` successes in `n`
/// trials: the Beta quantiles B(0.025; k, n − k + 1) and B(0.975; k + 1, n − k), 0 at k = 0 and 1 at
/// k = n. `None` without trials.
pub fn clopper_pearson(k: u64, n: u64) -> Option<(f64, f64)> {
    if n == 0 || k > n {
        return None;
    }
    let (k, n) = (k as f64, n as f64);
    let low = if k == 0.0 {
        0.0
    } else {
        Beta::new(k, n - k + 1.0).ok()?.inverse_cdf(0.025)
    };
    let high = if k == n {
        1.0
    } else {
        Beta::new(k + 1.0, n - k).ok()?.inverse_cdf(0.975)
    };
    Some((low, high))
}

/// The ranks (1-based) of the order statistics that bound the `q` quantile of `n` samples with at
/// least 95 % confidence, whatever the distribution (equal-tailed: with B ~ Binomial(n, q), the lower
/// rank r has P(B ≤ r − 1) ≤ 0.025 and the upper rank s has P(B ≥ s) ≤ 0.025). `None` on a side
/// where even the extreme sample does not reach that confidence (too few samples).
pub fn quantile_ci_ranks(n: u64, q: f64) -> (Option<u64>, Option<u64>) {
    let Ok(b) = Binomial::new(q, n) else {
        return (None, None);
    };
    // The largest j with F(j) <= 0.025, and the smallest j with F(j) >= 0.975 (F increases in j).
    let (mut lo, mut hi) = (0u64, n);
    let low = if b.cdf(0) > 0.025 {
        None
    } else {
        while lo < hi {
            let mid = lo + (hi - lo).div_ceil(2);
            if b.cdf(mid) <= 0.025 {
                lo = mid
            } else {
                hi = mid - 1
            }
        }
        Some(lo + 1)
    };
    let (mut lo, mut hi) = (0u64, n);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if b.cdf(mid) >= 0.975 {
            hi = mid
        } else {
            lo = mid + 1
        }
    }
    let high = (lo < n).then_some(lo + 1);
    (low, high)
}

/// The distribution-free 95 % interval of the `q` quantile of `sorted` (ascending) samples:
/// [X(r), X(s)] of [`quantile_ci_ranks`], `None` on an unbounded side.
pub fn quantile_ci95(sorted: &[f64], q: f64) -> (Option<f64>, Option<f64>) {
    let (r, s) = quantile_ci_ranks(sorted.len() as u64, q);
    let at = |rank: Option<u64>| rank.map(|k| sorted[k as usize - 1]);
    (at(r), at(s))
}

/// Welch's two-sample t test on means: (t statistic, two-sided p value).
pub fn welch(m1: f64, s1: f64, n1: f64, m2: f64, s2: f64, n2: f64) -> (f64, f64) {
    let v1 = s1 * s1 / n1;
    let v2 = s2 * s2 / n2;
    let se = (v1 + v2).sqrt();
    if !(se > 0.0) || n1 < 2.0 || n2 < 2.0 {
        return (f64::NAN, f64::NAN);
    }
    let t = (m2 - m1) / se;
    let dof = (v1 + v2).powi(2) / (v1 * v1 / (n1 - 1.0) + v2 * v2 / (n2 - 1.0));
    let dist = StudentsT::new(0.0, 1.0, dof).expect("valid t");
    (t, 2.0 * dist.cdf(-t.abs()))
}

/// Holm's step-down adjustment of p values (NaN stays NaN and does not count).
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..p.len()).filter(|&i| p[i].is_finite()).collect();
    idx.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let m = idx.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running: f64 = 0.0;
    for (rank, &i) in idx.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

/// An ordinary least-squares fit y = X beta, with the covariance of beta.
#[derive(Clone, Debug)]
pub struct LinearFit {
    /// The coefficients.
    pub beta: Vec<f64>,
    /// Their standard errors.
    pub std_err: Vec<f64>,
    /// Degrees of freedom of the residuals.
    pub dof: f64,
    /// The residuals' standard deviation.
    pub residual_std: f64,
}

impl LinearFit {
    /// The 95 % confidence half-width of coefficient `i`.
    pub fn ci95(&self, i: usize) -> f64 {
        if self.dof < 1.0 {
            return f64::NAN;
        }
        t_quantile(0.975, self.dof) * self.std_err[i]
    }
}

/// Least squares by a QR decomposition (faer), for any number of predictors. `rows` holds the
/// predictor rows (include a 1 for an intercept).
pub fn least_squares(rows: &[Vec<f64>], y: &[f64]) -> Option<LinearFit> {
    use faer::Mat;
    use faer::linalg::solvers::{DenseSolveCore, SolveLstsq};
    let n = y.len();
    let p = rows.first()?.len();
    if n < p || p == 0 {
        return None;
    }
    let x = Mat::<f64>::from_fn(n, p, |i, j| rows[i][j]);
    let yv = Mat::<f64>::from_fn(n, 1, |i, _| y[i]);
    let qr = x.qr();
    let beta = qr.solve_lstsq(&yv);
    let resid: Vec<f64> = (0..n)
        .map(|i| y[i] - (0..p).map(|j| rows[i][j] * beta[(j, 0)]).sum::<f64>())
        .collect();
    let dof = (n - p) as f64;
    let s2 = if dof > 0.0 {
        resid.iter().map(|r| r * r).sum::<f64>() / dof
    } else {
        f64::NAN
    };
    // cov = s2 (X^T X)^-1 = s2 R^-1 R^-T
    let xtx = x.transpose() * &x;
    let inv = xtx.partial_piv_lu().inverse();
    let std_err = (0..p).map(|j| (s2 * inv[(j, j)]).max(0.0).sqrt()).collect();
    Some(LinearFit {
        beta: (0..p).map(|j| beta[(j, 0)]).collect(),
        std_err,
        dof,
        residual_std: s2.sqrt(),
    })
}

/// The two-sided p value of a change `diff` of standard error `se` (a normal z test); without any
/// spread, 1 for no change and 0 for any.
pub fn two_sided_z(diff: f64, se: f64) -> f64 {
    if se > 0.0 {
        2.0 * Normal::new(0.0, 1.0)
            .expect("unit normal")
            .cdf(-(diff / se).abs())
    } else if diff == 0.0 {
        1.0
    } else {
        0.0
    }
}

/// The pooled two-proportion z test of `ka` in `na` against `kb` in `nb`: the two-sided p value.
pub fn two_proportions(ka: f64, na: f64, kb: f64, nb: f64) -> f64 {
    let pooled = (ka + kb) / (na + nb);
    let se = (pooled * (1.0 - pooled) * (1.0 / na + 1.0 / nb)).sqrt();
    two_sided_z(kb / nb - ka / na, se)
}
