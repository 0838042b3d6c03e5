//! What can be wrong with a file: every reader's and writer's failure, said to the user.

use crate::budget::gigabytes;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum FormatError {
    #[error("cannot read the file: {0}")]
    Io(#[from] std::io::Error),
    #[error("{0}")]
    Unknown(String),
    #[error("not a PLY file: {0}")]
    NotPly(String),
    #[error("bad {0} header: {1}")]
    Header(&'static str, String),
    #[error("the file is truncated: its header announces {expected} points but the data ends after {found}")]
    Truncated { expected: u64, found: u64 },
    #[error("bad {format} data at point {index}: {reason}")]
    Data {
        format: &'static str,
        index: u64,
        reason: String,
    },
    #[error(
        "this scan holds {}{points} points, more than the budget of {max_points} (segmenting takes about \
         {} GB, the budget {} GB); {hint}",
        if *.more { "more than " } else { "" },
        gigabytes(*.points, *.max_segmented),
        gigabytes(*.max_points, *.max_segmented)
    )]
    OverBudget {
        points: u64,
        /// `points` is where reading stopped (a text file says no count up front).
        more: bool,
        max_points: u64,
        max_segmented: u64,
        hint: &'static str,
    },
    #[error(
        "the {format} file's {file_bytes} bytes announce {unpacked_bytes} bytes of points ({ratio:.0}× \
         the file), more than any point cloud compresses: the file is damaged or was made to exhaust \
         memory"
    )]
    Implausible {
        format: &'static str,
        file_bytes: u64,
        unpacked_bytes: u64,
        ratio: f64,
    },
    #[error("{0}")]
    Other(String),
}
