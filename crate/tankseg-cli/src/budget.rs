//! How many points a run may take on.

use tankseg_core::Config;
use tankseg_formats::Budget;

/// How many points a run may take on: `--max-points`, else what this machine's memory allows
/// (scans above the default `sampling.max_points` are segmented on a sample of that many).
pub fn budget(max_points: Option<u64>, cfg: &Config) -> Budget {
    let max_segmented = cfg.sampling.max_points as u64;
    match max_points {
        Some(max_points) => Budget {
            max_points,
            max_segmented,
            hint: "raise --max-points if the machine has the memory, or thin the scan",
        },
        None => Budget {
            max_points: machine_points(max_segmented),
            max_segmented,
            hint: "the default is what this machine's memory allows; --max-points N overrides it",
        },
    }
}

/// The points four fifths of this machine's memory take on.
fn machine_points(max_segmented: u64) -> u64 {
    let total_kib = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        let line = m.lines().find(|l| l.starts_with("MemTotal:"))?;
        line.split_whitespace().nth(1)?.parse::<u64>().ok()
    });
    match total_kib {
        Some(kib) => tankseg_core::points_within(kib * 1024 / 5 * 4, max_segmented),
        None => Budget::default().max_points,
    }
}
