//! tankseg-core: geometry-driven semantic segmentation of LiDAR scans of cargo tanks, after
//! "Semantic segmentation of cargo tank point clouds" (the paper in ../shared/seeds). No I/O, no
//! browser, no rendering: the CLI and the web app both run this crate.
//!
//! The pipeline ([`pipeline::segment`]) is a list of stages, one file each under [`stages`], each
//! with its paper section in its doc comment. All tunables are in [`config::Config`].

pub mod class;
pub mod compare;
pub mod confidence;
pub mod config;
pub mod datum;
pub mod dbscan;
pub mod drawing;
pub mod error;
pub mod fleet;
pub mod footprint;
pub mod geometry;
pub mod histogram;
pub mod member;
pub mod members;
pub mod neighbours;
pub mod outline;
pub mod pipeline;
pub mod progress;
pub mod ransac;
pub mod report;
pub mod scatter;
pub mod stages;
pub mod stiffener_webs;
pub mod stiffeners;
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

/// The most of `points` that `bytes` of memory let a run segment, the rest labelled from their
/// structures: all of them where they fit whole.
pub fn max_segmented_within(bytes: u64, points: u64) -> u64 {
    if points.saturating_mul(PEAK_BYTES_PER_POINT) <= bytes {
        points
    } else {
        bytes.saturating_sub(points.saturating_mul(HELD_BYTES_PER_POINT)) / PEAK_BYTES_PER_POINT
    }
}

pub use class::Class;
pub use config::Config;
pub use error::{Result, TanksegError};
pub use member::Member;
pub use outline::Outline;
pub use pipeline::{run, segment, Outcome, Scan, Segmentation};
pub use progress::{Progress, Silent, Stage};
pub use report::Report;
pub use stages::labels::Labels;
pub use tank::{Attributes, Axis, Cloud, Hull, HullSurface, Side, TankFrame, Units};

#[cfg(test)]
mod memory_tests {
    use super::*;

    #[test]
    fn the_largest_sample_within_a_budget() {
        let gib3 = 3u64 << 30;
        // A 10 M-point scan fits whole; a 100 M one is segmented on ~8 M, within the budget.
        assert_eq!(max_segmented_within(gib3, 10_000_000), 10_000_000);
        let s = max_segmented_within(gib3, 100_000_000);
        assert!((8_000_000..8_300_000).contains(&s), "{s}");
        assert!(bytes_needed(100_000_000, s) <= gib3);
        assert!(bytes_needed(100_000_000, s + 1000) > gib3);
        // Past what the budget holds at all: nothing to segment.
        assert_eq!(max_segmented_within(gib3, 200_000_000), 0);
    }
}
