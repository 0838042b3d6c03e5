//! tankseg-core: geometry-driven semantic segmentation of LiDAR scans of cargo tanks, after
//! "Semantic segmentation of cargo tank point clouds" (the paper in ../shared/seeds). No I/O, no
//! browser, no rendering: the CLI and the web app both run this crate.
//!
//! The pipeline ([`pipeline::segment`]) is a list of stages, one file each under [`stages`], each
//! with its paper section in its doc comment. All tunables are in [`config::Config`].

pub mod class;
pub mod config;
pub mod dbscan;
pub mod error;
pub mod footprint;
pub mod geometry;
pub mod histogram;
pub mod neighbours;
pub mod outline;
pub mod pipeline;
pub mod progress;
pub mod ransac;
pub mod report;
pub mod stages;
pub mod tank;
#[cfg(test)]
pub(crate) mod testing;

/// Peak memory of a run per input point, bytes: what a memory budget allows (measured: 0.93 GB for
/// 10 M points natively, 780 MiB in the page; rounded up).
pub const PEAK_BYTES_PER_POINT: u64 = 100;

/// Memory per point beyond the sample on the sampled path (`sampling.max_points`), bytes: its
/// position (12), label and instance (3), deviation (4) and a colour (3), rounded up. A file's
/// intensities and normals add 4 and 12.
pub const HELD_BYTES_PER_POINT: u64 = 24;

/// The memory a run on `points` points needs, bytes, when at most `max_segmented` of them are
/// segmented (the rest labelled from the sample's structures).
pub fn bytes_needed(points: u64, max_segmented: u64) -> u64 {
    if points <= max_segmented {
        points * PEAK_BYTES_PER_POINT
    } else {
        max_segmented * PEAK_BYTES_PER_POINT + points * HELD_BYTES_PER_POINT
    }
}

/// The most points `bytes` of memory take on when at most `max_segmented` are segmented: the
/// inverse of [`bytes_needed`].
pub fn points_within(bytes: u64, max_segmented: u64) -> u64 {
    let sampled = bytes.saturating_sub(max_segmented * PEAK_BYTES_PER_POINT) / HELD_BYTES_PER_POINT;
    if sampled > max_segmented {
        sampled
    } else {
        (bytes / PEAK_BYTES_PER_POINT).min(max_segmented)
    }
}

pub use class::Class;
pub use config::Config;
pub use error::{Result, TanksegError};
pub use outline::Outline;
pub use pipeline::{run, segment, Outcome, Scan, Segmentation};
pub use progress::{Progress, Silent, Stage};
pub use report::Report;
pub use stages::labels::Labels;
pub use tank::{Attributes, Cloud, Hull, HullSurface, Side, TankFrame};
