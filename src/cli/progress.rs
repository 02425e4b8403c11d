//! Progress bars on a terminal, silence when piped.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar over `total` points drawn on stderr, hidden unless stderr is a terminal.
fn points_bar(total: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "{msg} [{bar:40}] {percent:>3}% {human_pos}/{human_len} points, {eta} left",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// Runs `run` with a progress callback `(done, total)` drawing a bar labelled `what`,
/// cleared when `run` returns.
pub fn with_progress<T>(what: &str, run: impl FnOnce(&(dyn Fn(u64, u64) + Sync)) -> T) -> T {
    let bar = points_bar(0, what);
    let out = run(&|done, total| {
        bar.set_length(total);
        bar.set_position(done)
    });
    bar.finish_and_clear();
    out
}
