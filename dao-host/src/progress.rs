//! The progress bars on stderr: dao-engine's [`Watch`] drawn with indicatif (hidden when not
//! asked for, and by indicatif itself when stderr is not a terminal).

use dao_engine::watch::Watch;
use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar counting `unit`s (iterations, steps), with an optional prefix naming the run.
#[derive(Debug)]
pub struct Bar(ProgressBar);

impl Bar {
    /// A bar of `unit`s, drawn only if `shown`.
    pub fn new(shown: bool, unit: &str) -> Self {
        Self::labelled(shown, unit, "")
    }

    /// A bar of `unit`s whose lines start with `label` (for example `2/6 bumps, beta 0.1`).
    pub fn labelled(shown: bool, unit: &str, label: &str) -> Self {
        let bar = if shown { ProgressBar::new(0) } else { ProgressBar::hidden() };
        let template = format!("{{prefix}}{{elapsed_precise}} [{{bar:30}}] {unit} {{pos}}/{{len}}  {{msg}}");
        if let Ok(style) = ProgressStyle::with_template(&template) {
            bar.set_style(style.progress_chars("=> "));
        }
        if !label.is_empty() {
            bar.set_prefix(format!("{label} "));
        }
        Self(bar)
    }

    /// Adds `words` to the end of the label (for example when a run moves on to another part).
    pub fn extend_label(&self, words: &str) {
        let label = self.0.prefix();
        self.0.set_prefix(format!("{} {words} ", label.trim_end()));
    }

    /// Prints `line` above the bar on a terminal, or as a plain line on stderr when the bar is
    /// hidden (not asked for, or stderr not a terminal).
    pub fn println(&self, line: &str) {
        if self.0.is_hidden() { eprintln!("{line}") } else { self.0.println(line) }
    }
}

impl Watch for Bar {
    fn begin(&self, total: u64, note: &str) {
        self.0.set_length(total);
        self.0.set_position(0);
        self.0.set_message(note.to_string());
    }

    fn reach(&self, done: u64, note: &str) {
        self.0.set_position(done);
        self.0.set_message(note.to_string());
    }

    fn tick(&self) {
        self.0.inc(1);
    }

    fn end(&self) {
        self.0.finish_and_clear();
    }
}
