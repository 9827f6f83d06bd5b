//! The `rpod` command line: a thin layer over the library crates. It parses the options, picks the
//! default paths, draws the progress bar, turns Ctrl-C into a stop the sweep honours, prints what the
//! library returns, and exits with the status docs/conventions.md lists ("Exit status").

#![warn(clippy::too_many_lines)]

mod commands;
mod progress;
mod replay;

use clap::{Args, Parser, Subcommand};
use rpod_analysis::messages;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "rpod",
    version,
    about = "The Δv cost of CW guidance in the real world: sweeps of guided rendezvous runs over two-body, J2, zonal and drag truth, Parquet datasets, figures, error budgets and regressions"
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
        /// Also draw its flight (and its abort drifts) in the Hill frame into DIR/plots.
        #[arg(long)]
        plot: bool,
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
    /// The columns of a dataset's tables: name, type, unit and meaning.
    Schema {
        /// As the markdown tables of docs/conventions.md.
        #[arg(long)]
        markdown: bool,
    },
    /// Micro-benchmarks of the hot paths (build with --release).
    Bench {
        /// Seconds per benchmark.
        #[arg(long, default_value_t = 0.5)]
        seconds: f64,
    },
    /// Compare two datasets' statistical Δv trends; exit 1 when something moved.
    Regress(RegressArgs),
    /// One self-contained HTML report of a dataset (DIR/report.html): what ran, the cells, trends,
    /// figures and budgets; with --baseline, the regression's verdict first and its exit status.
    Report {
        /// The dataset folder.
        dir: PathBuf,
        /// A dataset to compare against, as `rpod regress BASELINE DIR`.
        #[arg(long)]
        baseline: Option<PathBuf>,
        /// Where to write the report (default DIR/report.html).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        tol: TolArgs,
    },
    /// Check every part of a dataset against the check it was written with; name each missing,
    /// truncated, corrupt, duplicated, foreign or extra file and what to do; exit 1 unless whole.
    Verify {
        /// The dataset folder.
        dir: PathBuf,
    },
}

/// `rpod run`'s options.
#[derive(Args, Default)]
pub struct RunArgs {
    /// The manifest (TOML). With --resume and no manifest, the dataset's own copy.
    pub manifest: Option<PathBuf>,
    /// Dataset folder (default data/runs/<name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Overwrite an existing dataset.
    #[arg(long)]
    pub force: bool,
    /// No progress bar, no report.
    #[arg(long)]
    pub quiet: bool,
    /// Compute threads (default: one a core and one more where there are several, one on a single core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run only the I-th of N disjoint slices of the runs (for a job array).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Complete an interrupted dataset: run only the parts not yet written.
    #[arg(long)]
    pub resume: bool,
}

/// `rpod regress`'s options.
#[derive(Args)]
pub struct RegressArgs {
    /// The dataset compared against.
    pub baseline: PathBuf,
    /// The dataset that may have moved.
    pub candidate: PathBuf,
    #[command(flatten)]
    pub tol: TolArgs,
}

/// How much must move, and how surely, to count (`rpod regress`, `rpod report --baseline`).
#[derive(Args)]
pub struct TolArgs {
    /// Family-wise significance level (Holm-adjusted).
    #[arg(long, default_value_t = 0.01)]
    pub alpha: f64,
    /// Relative change of a mean Δv or miss that matters.
    #[arg(long, default_value_t = 0.01)]
    pub tolerance: f64,
    /// Relative change of the Δv spread that matters.
    #[arg(long, default_value_t = 0.05)]
    pub spread_tolerance: f64,
    /// Change of a power-law exponent that matters.
    #[arg(long, default_value_t = 0.01)]
    pub exponent_tolerance: f64,
}

/// A command that failed: what to print and the exit status.
#[derive(Debug)]
pub struct Failed {
    message: String,
    code: u8,
}

impl Failed {
    fn new(message: String, code: u8) -> Self {
        Failed { message, code }
    }
}

impl From<rpod_engine::Error> for Failed {
    fn from(e: rpod_engine::Error) -> Self {
        Failed::new(messages::render(&e, Default::default()), e.exit_code())
    }
}

impl From<rpod_analysis::Error> for Failed {
    fn from(e: rpod_analysis::Error) -> Self {
        Failed::new(
            messages::render_analysis(&e, Default::default()),
            e.exit_code(),
        )
    }
}

impl From<rpod_engine::InputError> for Failed {
    fn from(e: rpod_engine::InputError) -> Self {
        rpod_engine::Error::from(e).into()
    }
}

/// A command's outcome.
pub type Outcome = Result<ExitCode, Failed>;

fn main() -> ExitCode {
    commands::keep_freed_memory();
    commands::fail_writes_past_a_size_limit();
    let cli = Cli::parse();
    let result = match cli.command {
        None => commands::run(RunArgs::default()),
        Some(Command::Run(args)) => commands::run(args),
        Some(Command::Summarize { dir }) => commands::summarize(&dir),
        Some(Command::Check { manifest }) => commands::check(&manifest),
        Some(Command::Plot { dir }) => commands::plot(&dir),
        Some(Command::Replay { dir, run, plot }) => replay::replay(&dir, run, plot),
        Some(Command::Sensitivity { dir }) => commands::sensitivity(&dir),
        Some(Command::Lincov { manifest, out }) => commands::lincov(&manifest, out),
        Some(Command::Schema { markdown }) => commands::schema(markdown),
        Some(Command::Bench { seconds }) => commands::bench(seconds),
        Some(Command::Regress(args)) => commands::regress(&args),
        Some(Command::Verify { dir }) => commands::verify(&dir),
        Some(Command::Report {
            dir,
            baseline,
            out,
            tol,
        }) => commands::report(&dir, baseline.as_deref(), out.as_deref(), &tol),
    };
    match result {
        Ok(code) => code,
        Err(f) => {
            eprintln!("rpod: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

/// `println!` that ignores a closed stdout (`rpod summarize DIR | head` must not panic).
#[macro_export]
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// Prints `text` (already ending in a newline) to stdout, ignoring a closed stdout.
pub fn out(text: &str) {
    use std::io::Write as _;
    let _ = write!(std::io::stdout(), "{text}");
}
