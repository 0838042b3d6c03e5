//! How many points a read may hold, and the checks readers make against it before allocating.

use crate::FormatError;

pub(crate) fn gigabytes(points: u64, max_segmented: u64) -> String {
    format!(
        "{:.1}",
        tankseg_core::bytes_needed(points, max_segmented) as f64 / 1e9
    )
}

/// How many points a read may hold: what the memory of the run that will segment them allows
/// ([`tankseg_core::bytes_needed`]: a full run on up to `max_segmented` points, a sample of that
/// many beyond). Readers refuse a file that announces more before allocating for it.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    pub max_points: u64,
    /// The run's `sampling.max_points`, for the memory the message names.
    pub max_segmented: u64,
    /// What the user can do about it, for the message.
    pub hint: &'static str,
}

impl Default for Budget {
    /// 100 M points (a 12 M-point sample segmented, 2.4 GB held).
    fn default() -> Budget {
        Budget {
            max_points: 100_000_000,
            max_segmented: tankseg_core::config::SamplingConfig::default().max_points as u64,
            hint: "thin the scan, or segment it on a machine with more memory",
        }
    }
}

impl Budget {
    /// An error if a file announcing `points` points is over the budget.
    pub fn check(&self, points: u64) -> Result<(), FormatError> {
        if points <= self.max_points {
            return Ok(());
        }
        Err(FormatError::OverBudget {
            points,
            more: false,
            max_points: self.max_points,
            max_segmented: self.max_segmented,
            hint: self.hint,
        })
    }

    /// An error once a file without a count up front has given more than the budget.
    pub fn check_read(&self, read: usize) -> Result<(), FormatError> {
        if read as u64 <= self.max_points {
            return Ok(());
        }
        Err(FormatError::OverBudget {
            points: self.max_points,
            more: true,
            max_points: self.max_points,
            max_segmented: self.max_segmented,
            hint: self.hint,
        })
    }
}

/// An error if `unpacked` bytes from `file` bytes is more than `max_ratio`, more than any point
/// cloud compresses with the format's coder.
pub(crate) fn check_expansion(
    format: &'static str,
    file: u64,
    unpacked: u64,
    max_ratio: f64,
) -> Result<(), FormatError> {
    let ratio = unpacked as f64 / file.max(1) as f64;
    if ratio <= max_ratio {
        return Ok(());
    }
    Err(FormatError::Implausible {
        format,
        file_bytes: file,
        unpacked_bytes: unpacked,
        ratio,
    })
}
