//! Progress reporting and cancellation, shared by every stage and every front end.

use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The steps of a run, in order: what a progress bar names and what `timings_ms` times. The
/// front ends time reading and writing, the pipeline the rest.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    Read,
    /// A scan above the point budget: the even sample the stages segment.
    Sample,
    /// Preprocessing: the shared k-nearest-neighbour pass, statistical outlier removal and normals.
    Preprocess,
    Frame,
    Hull,
    Hopper,
    Webframes,
    Stringers,
    Labels,
    /// The inspection findings: deviation map, deformations, coverage.
    Findings,
    /// A sampled scan: every point labelled from the structures the sample gave.
    LabelAll,
    Write,
}

impl Stage {
    pub const ALL: [Stage; 12] = [
        Stage::Read,
        Stage::Sample,
        Stage::Preprocess,
        Stage::Frame,
        Stage::Hull,
        Stage::Hopper,
        Stage::Webframes,
        Stage::Stringers,
        Stage::Labels,
        Stage::Findings,
        Stage::LabelAll,
        Stage::Write,
    ];

    /// Position in [`Stage::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The key in report.json's `timings_ms`.
    pub fn key(self) -> &'static str {
        match self {
            Stage::Read => "read",
            Stage::Sample => "sample",
            Stage::Preprocess => "preprocess",
            Stage::Frame => "frame",
            Stage::Hull => "hull",
            Stage::Hopper => "hopper",
            Stage::Webframes => "webframes",
            Stage::Stringers => "stringers",
            Stage::Labels => "labels",
            Stage::Findings => "findings",
            Stage::LabelAll => "label_all",
            Stage::Write => "write",
        }
    }

    /// What a progress bar says while the stage runs.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Read => "reading",
            Stage::Sample => "sampling",
            Stage::Preprocess => "outliers + normals",
            Stage::Frame => "tank frame",
            Stage::Hull => "hull surfaces",
            Stage::Hopper => "hopper plate",
            Stage::Webframes => "webframes",
            Stage::Stringers => "stringer decks",
            Stage::Labels => "labels",
            Stage::Findings => "deformations + coverage",
            Stage::LabelAll => "labelling every point",
            Stage::Write => "writing",
        }
    }

    /// The table the page names stages and timings from (JSON through the wasm modules).
    pub fn table() -> Vec<StageInfo> {
        Stage::ALL
            .iter()
            .map(|s| StageInfo {
                key: s.key(),
                name: s.name(),
            })
            .collect()
    }
}

/// One row of [`Stage::table`].
#[derive(Clone, Debug, Serialize)]
pub struct StageInfo {
    pub key: &'static str,
    pub name: &'static str,
}

/// Receives progress; returning `false` asks the pipeline to stop (the browser's Cancel).
pub trait Progress: Sync {
    fn update(&self, stage: Stage, fraction: f32) -> bool;
}

impl<F: Fn(Stage, f32) -> bool + Sync> Progress for F {
    fn update(&self, stage: Stage, fraction: f32) -> bool {
        self(stage, fraction)
    }
}

/// Progress that goes nowhere, for tests and library callers that do not care.
pub struct Silent;

impl Progress for Silent {
    fn update(&self, _: Stage, _: f32) -> bool {
        true
    }
}

/// Counts work done from many rayon threads and forwards it to a [`Progress`] about every percent.
pub struct WorkCounter<'a> {
    progress: &'a dyn Progress,
    stage: Stage,
    total: usize,
    done: AtomicUsize,
    step: usize,
    cancelled: std::sync::atomic::AtomicBool,
}

impl<'a> WorkCounter<'a> {
    pub fn new(progress: &'a dyn Progress, stage: Stage, total: usize) -> Self {
        WorkCounter {
            progress,
            stage,
            total: total.max(1),
            done: AtomicUsize::new(0),
            step: (total / 100).max(1),
            cancelled: Default::default(),
        }
    }

    /// Adds `amount` units of work; returns `false` once the user has cancelled.
    pub fn add(&self, amount: usize) -> bool {
        let before = self.done.fetch_add(amount, Ordering::Relaxed);
        let after = before + amount;
        if before / self.step != after / self.step {
            let keep_going = self
                .progress
                .update(self.stage, (after as f32 / self.total as f32).min(1.0));
            if !keep_going {
                self.cancelled.store(true, Ordering::Relaxed);
            }
        }
        !self.cancelled.load(Ordering::Relaxed)
    }

    pub fn cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }
}
