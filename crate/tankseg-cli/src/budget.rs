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

/// The points four fifths of this machine's memory take on: of its container's where a cgroup
/// limits it (a Kubernetes pod's `resources.limits.memory`, a Slurm job's `--mem`), which
/// /proc/meminfo does not say.
fn machine_points(max_segmented: u64) -> u64 {
    let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        let line = m.lines().find(|l| l.starts_with("MemTotal:"))?;
        Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
    });
    let limits = [
        "/sys/fs/cgroup/memory.max",
        "/sys/fs/cgroup/memory/memory.limit_in_bytes",
    ];
    let limit = (limits.iter())
        .filter_map(|p| cgroup_limit(&std::fs::read_to_string(p).ok()?))
        .min();
    match total.into_iter().chain(limit).min() {
        Some(bytes) => tankseg_core::points_within(bytes / 5 * 4, max_segmented),
        None => Budget::default().max_points,
    }
}

/// A cgroup's memory limit file: bytes, or none for "max" (v2) or v1's huge "no limit".
fn cgroup_limit(text: &str) -> Option<u64> {
    text.trim().parse::<u64>().ok().filter(|&b| b < 1 << 60)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_cgroup_limit_is_read_and_no_limit_is_none() {
        assert_eq!(super::cgroup_limit("4294967296\n"), Some(4 << 30));
        assert_eq!(super::cgroup_limit("max\n"), None);
        assert_eq!(super::cgroup_limit("9223372036854771712\n"), None);
    }
}
