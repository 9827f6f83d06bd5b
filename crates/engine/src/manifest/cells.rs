//! A manifest's cells and runs: how they are numbered, and the value of each parameter in a cell.
//!
//! A scenario's cells are the product of its grid axes, the last axis varying fastest; cells are
//! numbered across scenarios, and so are runs (a cell's samples are consecutive runs).

use super::{CellValue, Manifest, Param, Scenario, Spec, Value};
use crate::error::InputError;

/// Where a scenario's cells and runs sit among the manifest's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScenarioSpan {
    /// The global index of the scenario's first cell.
    pub first_cell: u64,
    /// How many cells the scenario has.
    pub cells: u64,
    /// The global index of the scenario's first run.
    pub first_run: u64,
    /// Runs a cell.
    pub samples: u64,
}

/// Where one run sits: its scenario, its cell (within the scenario and overall) and its sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunLocation {
    /// The scenario's index in the manifest.
    pub scenario: usize,
    /// The cell, counted within its scenario.
    pub local_cell: u64,
    /// The cell, counted across the manifest.
    pub cell: u64,
    /// The run's sample within its cell.
    pub sample: u64,
}

impl RunLocation {
    /// Locates global run `run` among the scenarios' `spans`.
    pub fn of(spans: &[ScenarioSpan], run: u64) -> RunLocation {
        let scenario = spans.partition_point(|sp| sp.first_run <= run) - 1;
        let sp = &spans[scenario];
        let local_cell = (run - sp.first_run) / sp.samples;
        RunLocation {
            scenario,
            local_cell,
            cell: sp.first_cell + local_cell,
            sample: (run - sp.first_run) % sp.samples,
        }
    }
}

impl Manifest {
    /// The cells and runs of each scenario, in order: cells are numbered across scenarios, runs too.
    pub fn spans(&self) -> Vec<ScenarioSpan> {
        let (mut first_cell, mut first_run) = (0u64, 0u64);
        self.scenarios
            .iter()
            .map(|sc| {
                let span = ScenarioSpan {
                    first_cell,
                    cells: sc.cell_count(),
                    first_run,
                    samples: sc.samples,
                };
                first_cell += span.cells;
                first_run += span.cells * span.samples;
                span
            })
            .collect()
    }

    /// Where global run `run` sits.
    pub fn locate(&self, run: u64) -> RunLocation {
        RunLocation::of(&self.spans(), run)
    }

    /// Cells across all scenarios.
    pub fn cell_count(&self) -> u64 {
        self.scenarios.iter().map(|s| s.cell_count()).sum()
    }

    /// The run count, refused where the cells or runs are more than the engine numbers.
    pub(super) fn cells_checked(&self) -> Result<u64, InputError> {
        let mut cells: u128 = 0;
        let mut runs: u128 = 0;
        for sc in &self.scenarios {
            let n: u128 = sc
                .specs
                .iter()
                .zip(Param::ALL)
                .map(|(s, p)| match s {
                    Some(Spec::Grid(v)) if p.is_axis() => v.len() as u128,
                    _ => 1,
                })
                .product();
            cells += n;
            runs += n * sc.samples as u128;
        }
        if cells > u32::MAX as u128 || runs > (1u128 << 48) {
            return Err(InputError::new(format!(
                "{cells} cells and {runs} runs are more than rpod handles (2^32 cells, 2^48 runs)"
            ))
            .in_file(&self.path));
        }
        Ok(runs as u64)
    }

    /// Runs across all scenarios.
    pub fn run_count(&self) -> u64 {
        self.cells_checked().unwrap_or(0)
    }
}

impl Scenario {
    /// The grid axes in their order (the last varies fastest), with their lengths.
    pub fn axes(&self) -> Vec<(Param, usize)> {
        Param::ALL
            .into_iter()
            .filter_map(|p| match &self.specs[p.index()] {
                Some(Spec::Grid(v)) if p.is_axis() => Some((p, v.len())),
                _ => None,
            })
            .collect()
    }

    /// The scenario's cells: the product of its axes' lengths.
    pub fn cell_count(&self) -> u64 {
        self.axes().iter().map(|(_, n)| *n as u64).product()
    }

    /// The value of `p` in the scenario's `local_cell`-th cell (`None`: not set, not applicable).
    #[inline]
    pub fn value(&self, p: Param, local_cell: u64) -> Option<CellValue<'_>> {
        match self.specs[p.index()].as_ref()? {
            Spec::Fixed(v) => Some(CellValue::Known(v)),
            Spec::Drawn(d) => Some(CellValue::Drawn(d)),
            // Several budgets are held against every cell's runs: no one value a cell (a list of
            // one is that one).
            Spec::Grid(v) if !p.is_axis() => (v.len() == 1).then(|| CellValue::Known(&v[0])),
            Spec::Grid(values) => {
                let stride = self.strides[p.index()];
                Some(CellValue::Known(
                    &values[((local_cell / stride) % values.len() as u64) as usize],
                ))
            }
        }
    }

    /// The Δv budgets every cell's runs are held against (`dv_budget_mps`, one or a list), m/s.
    pub fn budgets_mps(&self) -> Vec<f64> {
        self.specs[Param::DvBudgetMps.index()]
            .as_ref()
            .map(spec_values)
            .unwrap_or_default()
            .iter()
            .filter_map(Value::real)
            .collect()
    }

    /// The value of `p` where it is the same for every run of the cell.
    pub fn known(&self, p: Param, local_cell: u64) -> Option<&Value> {
        match self.value(p, local_cell)? {
            CellValue::Known(v) => Some(v),
            CellValue::Drawn(_) => None,
        }
    }
}

/// The values a fixed, grid or choice spec can take (empty for continuous draws).
pub fn spec_values(spec: &Spec) -> Vec<Value> {
    match spec {
        Spec::Fixed(v) => vec![*v],
        Spec::Grid(v) => v.clone(),
        Spec::Drawn(super::Draw::Choice(v)) => v.clone(),
        Spec::Drawn(_) => vec![],
    }
}
