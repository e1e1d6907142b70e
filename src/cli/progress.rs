//! Progress bars for long work, on stderr (hidden when it is not a terminal,
//! so logs and pipes stay clean).

use indicatif::{ProgressBar, ProgressStyle};

/// A bar over simulated seconds.
pub struct SimulationBar {
    bar: ProgressBar,
    total: f64,
}

/// A bar for a simulation of `total_s` simulated seconds.
pub fn progress_bar(total_s: f64) -> SimulationBar {
    let bar = ProgressBar::new((total_s * 10.0).ceil().max(1.0) as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} simulated {msg} [{bar:40}] {percent}% eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    SimulationBar {
        bar,
        total: total_s,
    }
}

impl SimulationBar {
    /// Sets the done fraction.
    pub fn update(&self, fraction: f64) {
        let len = self.bar.length().unwrap_or(1);
        self.bar
            .set_position((fraction.clamp(0.0, 1.0) * len as f64) as u64);
        self.bar.set_message(format!(
            "{:.1} / {:.1} s",
            fraction * self.total,
            self.total
        ));
    }

    /// Clears the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// A bar over `n` cases.
pub fn cases_bar(n: usize) -> ProgressBar {
    let bar = ProgressBar::new(n as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} cases {pos}/{len} [{bar:40}] {elapsed} eta {eta} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar
}
