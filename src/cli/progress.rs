//! Progress on standard error for the long commands (`sweep`, `eval-masks`): a bar on a
//! terminal; otherwise a line every few steps (and at the last); nothing with `-q`. Standard
//! output is left to the results.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

pub struct Progress {
    bar: Option<ProgressBar>,
    quiet: bool,
    /// What a line says before "k/n", e.g. "analysing the clip: frame".
    what: String,
    total: u64,
    /// A line every this many steps (without a terminal).
    every: u64,
    last: u64,
}

impl Progress {
    /// Progress over `total` steps of `what` (a unit for the bar, e.g. "frames").
    pub fn new(total: u64, what: &str, unit: &str, every: u64, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::new(total);
            let template = format!(
                "{{spinner}} {what} {{bar:40}} {{pos}}/{{len}} {unit}  {{msg}}  eta {{eta}}"
            );
            b.set_style(
                ProgressStyle::with_template(&template)
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b
        });
        Self {
            bar,
            quiet,
            what: what.to_string(),
            total,
            every: every.max(1),
            last: 0,
        }
    }

    /// `done` steps of the total are done; `detail` follows the count (e.g. " (c = 2.5)").
    pub fn set(&mut self, done: u64, detail: &str) {
        if done == self.last {
            return;
        }
        let before = std::mem::replace(&mut self.last, done);
        match &self.bar {
            Some(b) => {
                b.set_position(done);
                b.set_message(detail.trim().to_string());
            }
            // A line when the count has passed a multiple of `every` since the last call (it
            // may jump, results come in bursts: the line names the multiple), and at the end.
            None if !self.quiet && done == self.total => {
                eprintln!("{} {done}/{}{detail}", self.what, self.total)
            }
            None if !self.quiet && done / self.every > before / self.every => {
                let mark = done / self.every * self.every;
                eprintln!("{} {mark}/{}{detail}", self.what, self.total)
            }
            None => {}
        }
    }

    /// Clears the bar (the lines stay).
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
