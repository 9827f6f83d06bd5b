//! The commands but `replay`: each reads its options, calls the library, prints what it returns.

use crate::{Failed, Outcome, RegressArgs, RunArgs, TolArgs, out, outln};
use rpod_analysis::messages::{self, Doing};
use rpod_engine::InputError;
use rpod_engine::dataset::Dataset;
use rpod_engine::error::{Conflict, exit};
use rpod_engine::manifest::Manifest;
use rpod_engine::sweep::{Report, RunOptions, Shard};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The default experiment, built in so that `rpod run` works from any folder.
const PAPER_TOML: &str = include_str!("../experiments/paper.toml");
const PAPER_PATH: &str = "experiments/paper.toml";

/// Where a dataset goes when `--out` is not given.
fn default_out(m: &Manifest) -> PathBuf {
    PathBuf::from("data/runs").join(&m.name)
}

pub fn bench(seconds: f64) -> Outcome {
    for m in rpod_engine::bench::run_all(seconds.clamp(0.01, 60.0)) {
        outln!(
            "{:<22} {:>10.1} ns  {:>9.3} M legs/s  {}",
            m.name,
            m.ns,
            1e3 / m.ns * m.legs,
            m.unit
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn load_manifest(path: Option<&Path>) -> Result<Manifest, Failed> {
    Ok(match path {
        Some(p) => Manifest::load(p)?,
        None if Path::new(PAPER_PATH).exists() => Manifest::load(Path::new(PAPER_PATH))?,
        None => Manifest::parse(Path::new("experiments/paper.toml (built in)"), PAPER_TOML)?,
    })
}

pub fn run(args: RunArgs) -> Outcome {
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
        Some(s) => Shard::parse(s).map_err(|e| e.for_key("--shard"))?,
        None => Shard::WHOLE,
    };
    let doing = Doing {
        resume: args.resume,
        sharded: shard.count > 1,
        lincov: false,
        python: false,
    };
    let failed =
        |e: rpod_analysis::Error| Failed::new(messages::render_analysis(&e, doing), e.exit_code());
    let m = match (&args.manifest, &args.out, args.resume) {
        (None, Some(dir), true) => match Dataset::new(dir).stored_manifest()? {
            Some((m, _)) => m,
            None => {
                let e = rpod_engine::Error::from(Conflict::NothingToResume { dir: dir.clone() });
                return Err(failed(e.into()));
            }
        },
        _ => load_manifest(args.manifest.as_deref())?,
    };
    let opts = RunOptions {
        out: args.out.unwrap_or_else(|| default_out(&m)),
        force: args.force,
        resume: args.resume,
        threads: args.threads,
        shard,
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                eprintln!("\nrpod: stopped at once; finished parts are kept");
                std::process::exit(exit::INTERRUPTED as i32);
            }
            eprintln!("\nrpod: stopping after the part in flight (Ctrl-C again to stop at once)");
        });
    }
    let bar = crate::progress::Bar::new(args.quiet);
    let report = rpod_analysis::pipeline::run(&m, &opts, &stop, &bar).map_err(failed)?;
    for h in &report.healed {
        eprintln!("rpod: {h}");
    }
    if !args.quiet {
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

/// The dataset at `dir` and its manifest.
pub fn open_dataset(dir: &Path) -> Result<(Dataset, Manifest), Failed> {
    Ok(Dataset::open_sound(dir)?)
}

pub fn summarize(dir: &Path) -> Outcome {
    let (ds, m) = open_dataset(dir)?;
    let (summary, trends, complete) = rpod_analysis::finalize(&m, &ds)?;
    out(&rpod_analysis::summary::table_text(&summary));
    if m.scenarios.iter().any(|sc| sc.budgets_mps().len() > 1) && ds.budgets_path().exists() {
        let budgets = rpod_analysis::table::read_parquet(&ds.budgets_path())?;
        outln!(
            "\nBudgets, each held against the cell's same runs (p_over_budget with its 95 % interval):"
        );
        out(&rpod_analysis::summary::columns_text(
            &budgets,
            &rpod_engine::schema::BUDGET_COLUMNS.map(|c| c.name),
            usize::MAX,
        ));
    }
    out(&rpod_analysis::trends::trends_text(&trends));
    if !complete {
        let c = rpod_engine::dataset::completeness(&ds, &rpod_engine::dataset::Layout::of(&m))?;
        outln!("(partial dataset: {})", c.describe());
    }
    Ok(ExitCode::SUCCESS)
}

pub fn sensitivity(dir: &Path) -> Outcome {
    let (ds, m) = open_dataset(dir)?;
    let budget = rpod_analysis::sensitivity::write_budget(&m, &ds)?;
    out(&rpod_analysis::sensitivity::ranked_text(&budget)?);
    outln!("written: {}", ds.sensitivity_path().display());
    Ok(ExitCode::SUCCESS)
}

pub fn lincov(manifest: &Path, out_dir: Option<PathBuf>) -> Outcome {
    let m = Manifest::load(manifest)?;
    let dir = out_dir.unwrap_or_else(|| default_out(&m));
    let doing = Doing {
        lincov: true,
        ..Default::default()
    };
    let df = rpod_engine::lincov::write(&m, &dir)
        .map_err(|e| Failed::new(messages::render(&e, doing), e.exit_code()))?;
    out(&rpod_analysis::summary::columns_text(
        &df,
        rpod_engine::lincov::SHOWN,
        60,
    ));
    outln!("written: {}", dir.join("lincov.parquet").display());
    Ok(ExitCode::SUCCESS)
}

pub fn schema(markdown: bool) -> Outcome {
    for (name, columns) in rpod_engine::schema::doc_tables() {
        if markdown {
            outln!("<!-- schema:{name} -->");
            out(&rpod_engine::schema::markdown_table(&columns));
            outln!("<!-- /schema:{name} -->\n");
            continue;
        }
        outln!("{name}:");
        for c in columns {
            let unit = if c.unit.is_empty() {
                String::new()
            } else {
                format!(" ({})", c.unit)
            };
            outln!(
                "  {:<28} {:<11} {}{unit}",
                c.name,
                c.dtype.name(),
                c.meaning
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

pub fn plot(dir: &Path) -> Outcome {
    let (ds, m) = open_dataset(dir)?;
    let summary = rpod_analysis::summary::summary_frame(&m, &ds)?;
    let trends = rpod_analysis::trends::trends(&summary)?;
    let figures = rpod_analysis::plot::plot_dataset(&m, &ds, &summary, &trends)?;
    for note in &figures.notes {
        outln!("({note})");
    }
    for f in &figures.files {
        outln!("{}", f.display());
    }
    if figures.files.is_empty() {
        outln!("(no figure applies to this dataset)");
    }
    Ok(ExitCode::SUCCESS)
}

/// The tolerances the options give, checked.
fn tolerances(t: &TolArgs) -> Result<rpod_analysis::regress::Tolerances, Failed> {
    let tol = rpod_analysis::regress::Tolerances {
        alpha: t.alpha,
        mean: t.tolerance,
        spread: t.spread_tolerance,
        exponent: t.exponent_tolerance,
        ..Default::default()
    };
    tol.check([
        "--alpha",
        "--tolerance",
        "--spread-tolerance",
        "--exponent-tolerance",
    ])?;
    Ok(tol)
}

pub fn regress(args: &RegressArgs) -> Outcome {
    let tol = &tolerances(&args.tol)?;
    let b = rpod_analysis::regress::load(&args.baseline)?;
    let c = rpod_analysis::regress::load(&args.candidate)?;
    if let Some(note) = rpod_analysis::regress::version_note(&args.baseline, &args.candidate) {
        outln!("{note}");
    }
    let outcome = rpod_analysis::regress::compare(&b, &c, tol)?;
    out(&rpod_analysis::regress::report(&outcome, tol));
    Ok(if outcome.findings.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(exit::FINDING)
    })
}

pub fn check(path: &Path) -> Outcome {
    let m = Manifest::load(path)?;
    outln!(
        "{}: valid; dataset `{}`, seed {}",
        path.display(),
        m.name,
        m.seed
    );
    let df = rpod_analysis::summary::cells_frame(&m)?;
    outln!(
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
    out(&rpod_analysis::summary::cells_text(&m, &df));
    Ok(ExitCode::SUCCESS)
}

/// glibc hands large blocks to the system and back (mmap, and trimming the heap) past thresholds that
/// start low and rise only once such a block is freed; until they do, or when they fall, each
/// part's rows and columns come from fresh pages, faulted in one by one. Keeping freed memory for
/// reuse measured 2 to 4 % faster end to end, for about 10 MiB more at the peak.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets the allocator's parameters, here before any other thread starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 256 << 20);
    }
}

/// Lets a write past a file-size limit (`ulimit -f`) fail with its error, named and resumable,
/// instead of the signal (SIGXFSZ) killing the process mid-part.
pub fn fail_writes_past_a_size_limit() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to ignore, before any other thread starts.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
}

/// `rpod report DIR [--baseline B] [--out FILE]`: exit as `rpod regress` where there is a baseline.
pub fn report(dir: &Path, baseline: Option<&Path>, file: Option<&Path>, t: &TolArgs) -> Outcome {
    let tol = tolerances(t)?;
    let w = rpod_analysis::report::write(dir, baseline, file, &tol)?;
    if let (Some(o), Some(b)) = (&w.outcome, baseline) {
        if let Some(note) = rpod_analysis::regress::version_note(b, dir) {
            outln!("{note}");
        }
        out(&rpod_analysis::regress::report(o, &tol));
    }
    outln!(
        "written: {} ({:.1} MB)",
        w.path.display(),
        w.bytes as f64 / 1e6
    );
    Ok(match &w.outcome {
        Some(o) if !o.findings.is_empty() => ExitCode::from(exit::FINDING),
        _ => ExitCode::SUCCESS,
    })
}

/// `rpod verify DIR`: every file of the dataset judged; exit 0 when whole, 1 when not.
pub fn verify(dir: &Path) -> Outcome {
    let (ds, _) = Dataset::open(dir)?;
    let v = rpod_engine::dataset::verify(&ds)?;
    for p in &v.problems {
        outln!("{p}");
    }
    let c = &v.completeness;
    let missing = c.fixed_total - c.fixed_present;
    for p in v.missing.iter().take(10) {
        outln!("{}: missing", p.display());
    }
    if v.missing.len() > 10 {
        outln!("… and {} more parts missing", v.missing.len() - 10);
    }
    if missing > 0 || c.cells_finished < c.cells_total {
        outln!("{}: incomplete: {}", ds.root.display(), c.describe());
    }
    if v.whole() {
        outln!(
            "{}: whole: {} part{} verified against the checks {} written with",
            ds.root.display(),
            v.sound.len(),
            if v.sound.len() == 1 { "" } else { "s" },
            if v.sound.len() == 1 {
                "it was"
            } else {
                "they were"
            }
        );
        return Ok(ExitCode::SUCCESS);
    }
    if v.problems.is_empty() {
        outln!(
            "`rpod run --resume --out {}` flies what is missing",
            ds.root.display()
        );
    } else {
        outln!("{}", messages::repair(&ds.root, Doing::default()));
    }
    Ok(ExitCode::from(rpod_engine::error::exit::FINDING))
}

/// Peak resident memory of this process so far (MiB), from /proc (Linux).
fn peak_rss_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}
