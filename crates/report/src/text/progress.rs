//! The progress bar every long command shows on stderr.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A bar over `total` items named `items` ("instances", "candidates"); hidden unless `visible`.
pub fn progress_bar(total: usize, items: &str, visible: bool) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(
        Some(total as u64),
        if visible {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    );
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{spinner}} [{{elapsed_precise}}] {{bar:40}} {{human_pos}}/{{human_len}} {items}, {{per_sec}}, {{eta}} left"
        ))
        .expect("a valid template"),
    );
    bar
}
