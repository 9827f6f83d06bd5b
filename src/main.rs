//! The `rpod` command line: a thin layer over the library.

#![warn(clippy::too_many_lines)]

use clap::{Args, Parser, Subcommand};
use rpod_engine::error::{Error, InputError};
use rpod_engine::manifest::Manifest;
use rpod_engine::record::Status;
use rpod_engine::sweep::run::Replay;
use rpod_engine::sweep::{Report, RunOptions, Shard};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The default experiment, built in so that `rpod run` works from any folder.
const PAPER_TOML: &str = include_str!("../experiments/paper.toml");
const PAPER_PATH: &str = "experiments/paper.toml";

#[derive(Parser)]
#[command(
    name = "rpod",
    version,
    about = "What CW guidance under two-body truth costs in Δv: sweeps, datasets, figures, regressions"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run an experiment (default: experiments/paper.toml) and write its dataset.
    Run(RunArgs),
    /// Print the per-cell table and (re)build summary.parquet from the parts present.
    Summarize {
        /// The dataset folder.
        dir: PathBuf,
    },
    /// Validate a manifest; print its cells and run count; run nothing.
    Check {
        /// The manifest (TOML).
        manifest: PathBuf,
    },
    /// Figures as PNG and SVG into DIR/plots.
    Plot {
        /// The dataset folder.
        dir: PathBuf,
    },
    /// Fly one run of a dataset again from its seed and print every burn (its draws included).
    Replay {
        /// The dataset folder.
        dir: PathBuf,
        /// The run's global index (the `run` column).
        run: u64,
    },
    /// The error budget of a dataset run with `sensitivity = true`: Sobol indices per random
    /// source, written to DIR/sensitivity.parquet and printed ranked.
    Sensitivity {
        /// The dataset folder.
        dir: PathBuf,
    },
    /// Linear covariance of every CW-guided cell of a manifest, in CW dynamics, written to
    /// DIR/lincov.parquet (DIR: the manifest's dataset folder by default).
    Lincov {
        /// The manifest (TOML).
        manifest: PathBuf,
        /// The folder to write lincov.parquet into (default data/runs/<name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Micro-benchmarks of the hot paths (build with --release).
    Bench {
        /// Seconds per benchmark.
        #[arg(long, default_value_t = 0.5)]
        seconds: f64,
    },
    /// Compare two datasets' statistical Δv trends; exit 1 when something moved.
    Regress(RegressArgs),
}

#[derive(Args, Default)]
struct RunArgs {
    /// The manifest (TOML). With --resume and no manifest, the dataset's own copy.
    manifest: Option<PathBuf>,
    /// Dataset folder (default data/runs/<name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Overwrite an existing dataset.
    #[arg(long)]
    force: bool,
    /// No progress bar, no report.
    #[arg(long)]
    quiet: bool,
    /// Compute threads (default: one a core and one more where there are several, one on a single core).
    #[arg(long)]
    threads: Option<usize>,
    /// Run only the I-th of N disjoint slices of the runs (for a job array).
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Complete an interrupted dataset: run only the parts not yet written.
    #[arg(long)]
    resume: bool,
}

#[derive(Args)]
struct RegressArgs {
    /// The dataset compared against.
    baseline: PathBuf,
    /// The dataset that may have moved.
    candidate: PathBuf,
    /// Family-wise significance level (Holm-adjusted).
    #[arg(long, default_value_t = 0.01)]
    alpha: f64,
    /// Relative change of a mean Δv or miss that matters.
    #[arg(long, default_value_t = 0.01)]
    tolerance: f64,
    /// Relative change of the Δv spread that matters.
    #[arg(long, default_value_t = 0.05)]
    spread_tolerance: f64,
    /// Change of a power-law exponent that matters.
    #[arg(long, default_value_t = 0.01)]
    exponent_tolerance: f64,
}

fn main() -> ExitCode {
    keep_freed_memory();
    let cli = Cli::parse();
    let result = match cli.command {
        None => run_command(RunArgs::default()),
        Some(Command::Run(args)) => run_command(args),
        Some(Command::Summarize { dir }) => summarize(&dir),
        Some(Command::Check { manifest }) => check(&manifest),
        Some(Command::Plot { dir }) => plot(&dir),
        Some(Command::Replay { dir, run }) => replay(&dir, run),
        Some(Command::Sensitivity { dir }) => sensitivity(&dir),
        Some(Command::Lincov { manifest, out }) => lincov(&manifest, out),
        Some(Command::Bench { seconds }) => bench(seconds),
        Some(Command::Regress(args)) => regress(&args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("rpod: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn bench(seconds: f64) -> Result<ExitCode, Error> {
    for m in rpod_engine::bench::run_all(seconds.clamp(0.01, 60.0)) {
        rpod_engine::outln!(
            "{:<22} {:>10.1} ns  {:>9.3} M legs/s  {}",
            m.name,
            m.ns,
            1e3 / m.ns * m.legs,
            m.unit
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn load_manifest(path: Option<&Path>) -> Result<Manifest, Error> {
    match path {
        Some(p) => Ok(Manifest::load(p)?),
        None if Path::new(PAPER_PATH).exists() => Ok(Manifest::load(Path::new(PAPER_PATH))?),
        None => Ok(Manifest::parse(
            Path::new("experiments/paper.toml (built in)"),
            PAPER_TOML,
        )?),
    }
}

fn run_command(args: RunArgs) -> Result<ExitCode, Error> {
    if args.resume && args.force {
        return Err(InputError::new(
            "--resume completes a dataset and --force starts it over: choose one",
        )
        .into());
    }
    if args.threads == Some(0) {
        return Err(InputError::new("must be at least 1")
            .for_key("--threads")
            .into());
    }
    let shard = match &args.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::WHOLE,
    };
    let m = match (&args.manifest, &args.out, args.resume) {
        (None, Some(dir), true) => {
            match rpod_engine::dataset::Dataset::new(dir).stored_manifest()? {
                Some((m, _)) => m,
                None => {
                    return Err(InputError::new(format!(
                        "{} holds no dataset to resume",
                        dir.display()
                    ))
                    .for_key("--out")
                    .into());
                }
            }
        }
        _ => load_manifest(args.manifest.as_deref())?,
    };
    let opts = RunOptions {
        out: args
            .out
            .unwrap_or_else(|| PathBuf::from("data/runs").join(&m.name)),
        force: args.force,
        resume: args.resume,
        threads: args.threads,
        shard,
        quiet: args.quiet,
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                eprintln!("\nrpod: stopped at once; finished parts are kept");
                std::process::exit(130);
            }
            eprintln!("\nrpod: stopping after the part in flight (Ctrl-C again to stop at once)");
        });
    }
    let report = rpod_analysis::pipeline::run(&m, &opts, &stop)?;
    if !opts.quiet {
        print_report(&report, &opts.out);
    }
    Ok(ExitCode::SUCCESS)
}

fn print_report(report: &Report, out: &Path) {
    let secs = report.elapsed.as_secs_f64();
    eprintln!(
        "rpod: {} runs ({} failed) of {}{} written to {} in {:.2} s ({:.0} runs/s, {:.2} M legs/s){}",
        report.runs_done,
        report.failed,
        if report.runs_bounded { "at most " } else { "" },
        report.runs_total,
        out.display(),
        secs,
        report.runs_done as f64 / secs.max(1e-9),
        report.legs as f64 / secs.max(1e-9) / 1e6,
        if report.runs_skipped > 0 {
            format!("; {} already there", report.runs_skipped)
        } else {
            String::new()
        }
    );
    if let Some(mib) = peak_rss_mib() {
        eprintln!("rpod: peak memory {mib:.0} MiB");
    }
    if report.complete {
        eprintln!(
            "rpod: complete; `rpod summarize {}` prints the per-cell table",
            out.display()
        );
    } else {
        eprintln!("rpod: this shard is done; the dataset is complete when every shard is");
    }
}

fn summarize(dir: &Path) -> Result<ExitCode, Error> {
    let (ds, m) = open_dataset(dir)?;
    let (summary, trends, complete) = rpod_analysis::finalize(&m, &ds)?;
    rpod_analysis::summary::print_table(&summary)?;
    rpod_analysis::trends::print_trends(&trends);
    if !complete {
        let layout = rpod_engine::dataset::Layout::of(&m);
        let c = rpod_engine::dataset::completeness(&ds, &layout)?;
        rpod_engine::outln!("(partial dataset: {})", c.describe());
    }
    Ok(ExitCode::SUCCESS)
}

fn sensitivity(dir: &Path) -> Result<ExitCode, Error> {
    let (ds, m) = open_dataset(dir)?;
    let budget = rpod_analysis::sensitivity::write_budget(&m, &ds)?;
    rpod_analysis::sensitivity::print_ranked(&budget)?;
    rpod_engine::outln!("written: {}", ds.sensitivity_path().display());
    Ok(ExitCode::SUCCESS)
}

fn lincov(manifest: &Path, out: Option<PathBuf>) -> Result<ExitCode, Error> {
    let m = Manifest::load(manifest)?;
    let dir = out.unwrap_or_else(|| PathBuf::from("data/runs").join(&m.name));
    let df = rpod_engine::lincov::write(&m, &dir)?;
    rpod_analysis::summary::print_columns(&df, rpod_engine::lincov::SHOWN, 60)?;
    rpod_engine::outln!("written: {}", dir.join("lincov.parquet").display());
    Ok(ExitCode::SUCCESS)
}

fn open_dataset(dir: &Path) -> Result<(rpod_engine::dataset::Dataset, Manifest), Error> {
    let ds = rpod_engine::dataset::Dataset::new(dir);
    let (m, _) = ds.stored_manifest()?.ok_or_else(|| {
        InputError::new(format!(
            "{} is not an rpod dataset (no manifest.toml)",
            dir.display()
        ))
    })?;
    Ok((ds, m))
}

fn plot(dir: &Path) -> Result<ExitCode, Error> {
    let (ds, m) = open_dataset(dir)?;
    let summary = rpod_analysis::summary::summary_frame(&m, &ds)?;
    let trends = rpod_analysis::trends::trends(&summary)?;
    let files = rpod_analysis::plot::plot_dataset(&ds, &summary, &trends)?;
    for f in &files {
        rpod_engine::outln!("{}", f.display());
    }
    if files.is_empty() {
        rpod_engine::outln!("(no figure applies to this dataset)");
    }
    Ok(ExitCode::SUCCESS)
}

fn regress(args: &RegressArgs) -> Result<ExitCode, Error> {
    let tol = &rpod_analysis::regress::Tolerances {
        alpha: args.alpha,
        mean: args.tolerance,
        spread: args.spread_tolerance,
        exponent: args.exponent_tolerance,
        ..Default::default()
    };
    for (name, v) in [
        ("--alpha", tol.alpha),
        ("--tolerance", tol.mean),
        ("--spread-tolerance", tol.spread),
        ("--exponent-tolerance", tol.exponent),
    ] {
        if !(v.is_finite() && v >= 0.0) || (name == "--alpha" && !(v > 0.0 && v < 1.0)) {
            return Err(InputError::new(format!("`{v}` is out of range"))
                .for_key(name)
                .into());
        }
    }
    let b = rpod_analysis::regress::load(&args.baseline)?;
    let c = rpod_analysis::regress::load(&args.candidate)?;
    let outcome = rpod_analysis::regress::compare(&b, &c, tol)?;
    rpod_analysis::regress::print(&outcome, tol);
    Ok(if outcome.findings.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn replay(dir: &Path, run: u64) -> Result<ExitCode, Error> {
    let (ds, m) = open_dataset(dir)?;
    if run >= m.run_count() {
        return Err(InputError::new(format!(
            "the dataset has runs 0 to {}",
            m.run_count().saturating_sub(1)
        ))
        .for_key("RUN")
        .into());
    }
    let at = m.locate(run);
    let Replay {
        spec,
        burns,
        outcome,
    } = rpod_engine::sweep::run::replay(&m.scenarios[at.scenario], &at, run, m.seed)
        .map_err(|e| Error::Data(format!("run {run}: {e}")))?;
    rpod_engine::outln!(
        "run {run}: cell {}, scenario {}, {} {} burns at {} km altitude",
        at.cell,
        at.scenario,
        spec.maneuver.name(),
        spec.impulses,
        spec.orbit.altitude_km
    );
    rpod_engine::outln!(
        "{:>5} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}",
        "burn",
        "range_km",
        "nav_pos_m",
        "nav_vel_mps",
        "cmd_mps",
        "exec_mps",
        "exec_err_mps",
        "x_km"
    );
    let mut total = 0.0;
    for (k, b) in burns.iter().enumerate() {
        let e = b.executed_kmps.norm();
        total += e;
        rpod_engine::outln!(
            "{:>5} {:>12.4} {:>12.4} {:>12.6} {:>12.6} {:>12.6} {:>12.6} {:>12.4}",
            k + 1,
            b.truth.rho_km.norm(),
            (b.estimate.rho_km - b.truth.rho_km).norm() * 1e3,
            (b.estimate.rhodot_kmps - b.truth.rhodot_kmps).norm() * 1e3,
            b.commanded_kmps.norm() * 1e3,
            e * 1e3,
            (b.executed_kmps - b.commanded_kmps).norm() * 1e3,
            b.truth.rho_km.x
        );
    }
    match outcome {
        Ok(f) => rpod_engine::outln!(
            "dv_total {:.9} m/s, miss {:.6} m",
            f.dv_total_kmps * 1e3,
            f.miss_km * 1e3
        ),
        Err(f) => rpod_engine::outln!("failed: {} ({f})", Status::of(&f)),
    }
    if let Some(v) = ds.run_value(run, "dv_total_mps")? {
        let same = (v - total * 1e3).abs() <= 1e-9 * v.abs().max(1e-12);
        rpod_engine::outln!(
            "dataset row: dv_total {v:.9} m/s ({})",
            if same {
                "the same flight"
            } else {
                "DIFFERENT: was the dataset written by another rpod?"
            }
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn check(path: &Path) -> Result<ExitCode, Error> {
    let m = Manifest::load(path)?;
    rpod_engine::outln!(
        "{}: valid; dataset `{}`, seed {}",
        path.display(),
        m.name,
        m.seed
    );
    let df = rpod_analysis::summary::cells_frame(&m)?;
    rpod_engine::outln!(
        "{} scenarios, {} cells, {}{} runs",
        m.scenarios.len(),
        m.cell_count(),
        if m.scenarios.iter().any(|s| s.stopping.is_some()) {
            "at most "
        } else {
            ""
        },
        m.run_count()
    );
    rpod_analysis::summary::print_cells(&m, &df)?;
    Ok(ExitCode::SUCCESS)
}

/// glibc hands large blocks to the system and back (mmap, and trimming the heap) past thresholds that
/// start low and rise only once such a block is freed; until they do, or when they fall, each
/// part's rows and columns come from fresh pages, faulted in one by one. Keeping freed memory for
/// reuse measured 2 to 4 % faster end to end, for about 10 MiB more at the peak.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets the allocator's parameters, here before any other thread starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 256 << 20);
    }
}

/// Peak resident memory of this process so far (MiB), from /proc (Linux).
fn peak_rss_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}
