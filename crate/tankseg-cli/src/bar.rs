//! The progress bar on stderr.

use indicatif::{ProgressBar, ProgressStyle};
use std::sync::Mutex;
use tankseg_core::{Progress, Stage};

/// A progress bar on stderr naming the current stage (hidden when stderr is not a terminal).
pub struct Bar {
    bar: ProgressBar,
    stage: Mutex<Option<Stage>>,
}

impl Bar {
    pub fn new() -> Bar {
        let bar = ProgressBar::new(1000);
        bar.set_style(
            ProgressStyle::with_template("{spinner} {msg:>20} [{bar:40}] {percent:>3}% {elapsed}")
                .unwrap()
                .progress_chars("=> "),
        );
        Bar {
            bar,
            stage: Mutex::new(None),
        }
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Progress for Bar {
    fn update(&self, stage: Stage, fraction: f32) -> bool {
        let mut current = self.stage.lock().unwrap();
        if *current != Some(stage) {
            *current = Some(stage);
            self.bar.set_message(stage.name());
        }
        self.bar
            .set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
        true
    }
}
