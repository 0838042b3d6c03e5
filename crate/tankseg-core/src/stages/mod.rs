//! The pipeline's stages, in the paper's order (Sec. II-A to II-F), then the per-point labels.
//!
//! Every stage has the same shape: `run(ctx, input…) -> output`, where the [`Context`] carries
//! what all of them share (the configuration, the tank side, progress and cancellation, the
//! warnings), and the inputs are what earlier stages produced. [`crate::pipeline::segment`] calls
//! them in order.

pub mod findings;
pub mod frame;
pub mod hopper;
pub mod hull;
pub mod labels;
pub mod preprocess;
pub mod sample;
pub mod stringers;
pub mod units;
pub mod up;
pub mod webframes;

use crate::confidence::Unconfirmed;
use crate::config::Config;
use crate::error::{Result, TanksegError};
use crate::progress::{Progress, Stage};
use crate::tank::Side;
use crate::Class;

/// Points by index with one coordinate each, gathered once in their order: a stage that takes
/// window after window of the same points along an axis then reads them in a run, not by index
/// all over the cloud.
pub struct Along<'a> {
    indices: &'a [u32],
    at: Vec<f32>,
}

impl<'a> Along<'a> {
    /// `coordinate(i)` for each of `indices` (NaN: in no window).
    pub fn new(indices: &'a [u32], coordinate: impl Fn(usize) -> f32 + Sync) -> Along<'a> {
        use rayon::prelude::*;
        let at = indices
            .par_iter()
            .map(|&i| coordinate(i as usize))
            .collect();
        Along { indices, at }
    }

    /// Each index's coordinate, in their order.
    pub fn values(&self) -> &[f32] {
        &self.at
    }

    /// The indices within `half` of `centre`, in their order.
    pub fn window(&self, centre: f32, half: f32) -> Vec<u32> {
        use rayon::prelude::*;
        (self.indices.par_iter().zip(&self.at))
            .filter(|&(_, &a)| (a - centre).abs() <= half)
            .map(|(&i, _)| i)
            .collect()
    }
}

/// What every stage gets besides its input.
pub struct Context<'a> {
    pub cfg: &'a Config,
    /// The tank's side (it decides where the hopper and the outer side shell are).
    pub side: Side,
    progress: &'a dyn Progress,
    warnings: Vec<String>,
    /// (warning index, member id): the members a warning is about.
    about: Vec<(usize, String)>,
    unconfirmed: Vec<Unconfirmed>,
}

impl<'a> Context<'a> {
    pub fn new(cfg: &'a Config, side: Side, progress: &'a dyn Progress) -> Context<'a> {
        Context {
            cfg,
            side,
            progress,
            warnings: Vec::new(),
            about: Vec::new(),
            unconfirmed: Vec::new(),
        }
    }

    /// Something the user should know about the result (a surface not found, an assumption made).
    pub fn warn(&mut self, message: impl Into<String>) {
        self.warnings.push(message.into());
    }

    /// A warning about the members `ids` (`inner_side`, `webframe:3`).
    pub fn warn_about<S: Into<String>>(
        &mut self,
        ids: impl IntoIterator<Item = S>,
        message: String,
    ) {
        let k = self.warnings.len();
        self.about.extend(ids.into_iter().map(|id| (k, id.into())));
        self.warnings.push(message);
    }

    /// Reports how far `stage` has got; an error once the user has cancelled.
    pub fn progress(&self, stage: Stage, fraction: f32) -> Result<()> {
        if self.progress.update(stage, fraction) {
            Ok(())
        } else {
            Err(TanksegError::Cancelled)
        }
    }

    /// The progress sink itself, for work counted from many threads
    /// ([`crate::progress::WorkCounter`]).
    pub fn progress_sink(&self) -> &'a dyn Progress {
        self.progress
    }

    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Says a member was considered and not confirmed (a peak that did not verify).
    pub fn unconfirmed(&mut self, kind: Class, at_m: f32, why: String) {
        self.unconfirmed.push(Unconfirmed { kind, at_m, why });
    }

    /// The members not confirmed so far, taken out.
    pub fn take_unconfirmed(&mut self) -> Vec<Unconfirmed> {
        std::mem::take(&mut self.unconfirmed)
    }

    /// Where its warnings and doubts stand, to [`Context::rewind`] to.
    pub fn mark(&self) -> usize {
        debug_assert!(self.unconfirmed.is_empty(), "marked after a stage's doubts");
        self.warnings.len()
    }

    /// Forgets what was said since `mark`.
    pub fn rewind(&mut self, mark: usize) {
        self.warnings.truncate(mark);
        self.about.retain(|(k, _)| *k < mark);
        self.unconfirmed.clear();
    }

    pub fn into_warnings(self) -> Vec<String> {
        self.warnings
    }

    /// The warnings, and which members each is about (by its index).
    pub fn into_warnings_about(self) -> (Vec<String>, Vec<(usize, String)>) {
        (self.warnings, self.about)
    }
}
