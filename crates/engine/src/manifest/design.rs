//! `sensitivity = true`: the Saltelli design of an error budget. A scenario's random inputs are
//! grouped by source (initial state, navigation, execution, and each drawn value under its own name),
//! each source on its own random stream. A base sample j is k + 2 consecutive runs of its cell: A
//! (every source from the A row's seed), B (every source from the B row's seed), and for each source
//! i, A with source i's stream taken from B. N base samples cost N (k + 2) runs a cell.

use super::{Param, Scenario, Spec, Value};

/// A source of randomness the error budget apportions the spread among.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Source {
    /// The initial state error.
    Initial,
    /// The navigation errors at every burn; with a navigation filter, its sensor's noise.
    Navigation,
    /// A navigation sensor's angle biases.
    SensorBias,
    /// The burns' execution errors.
    Execution,
    /// A drawn scenario value.
    Drawn(Param),
}

impl Source {
    /// Its name in the dataset and the budget: `initial`, `navigation`, `sensor-bias`,
    /// `execution`, or the drawn value's manifest name.
    pub fn name(self) -> &'static str {
        match self {
            Source::Initial => "initial",
            Source::Navigation => "navigation",
            Source::SensorBias => "sensor-bias",
            Source::Execution => "execution",
            Source::Drawn(p) => p.name(),
        }
    }
}

/// What a row of the design is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Matrix A: every source from the sample's A seed.
    A,
    /// Matrix B: every source from the sample's B seed.
    B,
    /// A with this source's stream from B.
    Swapped(Source),
}

impl Role {
    /// The `sobol_matrix` column: `A`, `B`, or the swapped source's name.
    pub fn name(self) -> &'static str {
        match self {
            Role::A => "A",
            Role::B => "B",
            Role::Swapped(s) => s.name(),
        }
    }
}

/// A scenario's Saltelli design.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    /// Base samples N a cell (the manifest's `samples`).
    pub base: u64,
    /// The sources, in the order of the design's rows.
    pub sources: Vec<Source>,
}

impl Design {
    /// Runs a base sample: k + 2.
    pub fn rows(&self) -> u64 {
        self.sources.len() as u64 + 2
    }

    /// The base sample and role of a cell's sample `sample`.
    pub fn role(&self, sample: u64) -> (u64, Role) {
        let (j, m) = (sample / self.rows(), sample % self.rows());
        let role = match m {
            0 => Role::A,
            1 => Role::B,
            i => Role::Swapped(self.sources[i as usize - 2]),
        };
        (j, role)
    }

    /// The sources in words, for `rpod check`.
    pub fn describe(&self) -> String {
        let names: Vec<&str> = self.sources.iter().map(|s| s.name()).collect();
        format!(
            "Saltelli design over {} sources ({}): {} base samples x (k + 2 = {}) = {} runs a cell",
            self.sources.len(),
            names.join(", "),
            self.base,
            self.rows(),
            self.base * self.rows()
        )
    }
}

/// Whether `p` may be non-zero in some cell of `sc` (a fixed or grid value above 0, or drawn).
fn may_be_positive(sc: &Scenario, p: Param) -> bool {
    match &sc.specs[p.index()] {
        None => false,
        Some(Spec::Drawn(_)) => true,
        Some(Spec::Fixed(v)) => v.real().is_some_and(|x| x > 0.0),
        Some(Spec::Grid(vs)) => vs.iter().any(|v: &Value| v.real().is_some_and(|x| x > 0.0)),
    }
}

/// The random sources of `sc`, in the design's order: the error kinds that may be dispersed, then
/// every drawn value in parameter order.
pub fn sources(sc: &Scenario) -> Vec<Source> {
    let any = |ps: &[Param]| ps.iter().any(|p| may_be_positive(sc, *p));
    let mut out = Vec::new();
    if any(&[Param::InitialPositionM, Param::InitialVelocityMps]) {
        out.push(Source::Initial);
    }
    if sc.navigation || any(&[Param::NavPositionM, Param::NavVelocityMps]) {
        out.push(Source::Navigation);
    }
    if sc.navigation && any(&[Param::AngleBiasDeg]) {
        out.push(Source::SensorBias);
    }
    if any(&[
        Param::BurnMagnitude,
        Param::BurnMagnitudeFixedMps,
        Param::BurnPointingDeg,
        Param::BurnPointingFixedMps,
    ]) {
        out.push(Source::Execution);
    }
    out.extend(
        Param::ALL
            .into_iter()
            .filter(|p| matches!(sc.specs[p.index()], Some(Spec::Drawn(_))))
            .map(Source::Drawn),
    );
    out
}

/// Why a scenario cannot run the error budget's design.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum DesignRefusal {
    /// Its samples are a stopping rule.
    #[error("needs a fixed sample count (the base samples N), not a stopping rule")]
    StoppingRule,
    /// Fewer than two base samples.
    #[error("needs at least 2 base samples (samples = {0}; a few hundred give useful intervals)")]
    TooFewSamples(u64),
    /// N (k + 2) overflows.
    #[error("too many runs")]
    TooManyRuns,
}

/// Sets `sc` up for the design: its `samples` base samples become N (k + 2) runs. `Err` says why the
/// scenario cannot have one; `Ok(false)`: it has no random input, and runs as it is.
pub fn attach(sc: &mut Scenario) -> Result<bool, DesignRefusal> {
    if sc.stopping.is_some() {
        return Err(DesignRefusal::StoppingRule);
    }
    let sources = sources(sc);
    if sources.is_empty() {
        return Ok(false);
    }
    if sc.samples < 2 {
        return Err(DesignRefusal::TooFewSamples(sc.samples));
    }
    let design = Design {
        base: sc.samples,
        sources,
    };
    sc.samples = design
        .base
        .checked_mul(design.rows())
        .ok_or(DesignRefusal::TooManyRuns)?;
    sc.design = Some(design);
    Ok(true)
}
