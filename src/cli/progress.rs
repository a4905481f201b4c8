//! Progress bars (indicatif) for the integrator's stages, on stderr;
//! hidden with `--quiet`.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use photon_render::integrator::{Progress, Stage};
use std::sync::Mutex;

/// A bar per stage, labelled with the image it belongs to.
pub struct Bars {
    quiet: bool,
    label: String,
    bar: Mutex<Option<ProgressBar>>,
}

impl Bars {
    /// Bars labelled `label` (the image of a sequence, or ""), or none.
    pub fn new(quiet: bool, label: &str) -> Self {
        Bars { quiet, label: label.to_string(), bar: Mutex::new(None) }
    }

    fn with(&self, f: impl FnOnce(&mut Option<ProgressBar>)) {
        // A worker that panicked while holding the lock leaves the bar as
        // it was: progress is cosmetic.
        let mut guard = self.bar.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        f(&mut guard);
    }
}

impl Progress for Bars {
    fn begin(&self, stage: Stage, len: u64) {
        let what = match stage {
            Stage::Photons => "photons",
            Stage::Image => "rendering",
            Stage::Shots => "radiosity shots",
            Stage::Elements => "radiosity elements",
        };
        let bar = progress_bar(len, &format!("{what} {}", self.label), self.quiet);
        self.with(|b| *b = Some(bar));
    }

    fn advance(&self, n: u64) {
        self.with(|b| {
            if let Some(bar) = b {
                bar.inc(n);
            }
        });
    }

    fn end(&self) {
        self.with(|b| {
            if let Some(bar) = b.take() {
                bar.finish_and_clear();
            }
        });
    }
}

fn progress_bar(len: u64, what: &str, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% {elapsed_precise} eta {eta}") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.trim().to_string());
    bar
}
