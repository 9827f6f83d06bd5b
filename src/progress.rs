//! The sweep's progress as a bar on the terminal (indicatif), drawn to standard error.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rpod_engine::sweep::Progress;

/// A bar over the runs of a sweep.
pub struct Bar(ProgressBar);

impl Bar {
    /// A bar on standard error, or none where `quiet`.
    pub fn new(quiet: bool) -> Bar {
        if quiet {
            return Bar(ProgressBar::hidden());
        }
        let pb = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
        pb.set_style(
            ProgressStyle::with_template(
                "{spinner} {bar:30} {human_pos}/{human_len} runs  {rate}  elapsed {elapsed}  left {eta}",
            )
            .expect("valid template")
            .with_key("rate", |st: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.0} runs/s", st.per_sec());
            }),
        );
        Bar(pb)
    }
}

impl Progress for Bar {
    fn start(&self, runs: u64) {
        self.0.set_length(runs);
        self.0.reset_eta();
    }
    fn advance(&self, runs: u64) {
        self.0.inc(runs);
    }
    fn skip(&self, runs: u64) {
        if let Some(len) = self.0.length() {
            self.0.set_length(len.saturating_sub(runs));
        }
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}
