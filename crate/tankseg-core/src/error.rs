//! What can go wrong in the pipeline, each with a message that tells the user what to do.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum TanksegError {
    #[error(
        "the scan has only {found} valid points{}; at least {needed} are needed to segment a tank",
        repeats(*.coincident)
    )]
    TooFewPoints {
        found: usize,
        needed: usize,
        /// Points left out as copies of others (see `neighbours`).
        coincident: usize,
    },
    #[error(
        "the cloud spans {extent:.0} across, more than any cargo tank in metres, feet, \
         millimetres, inches or centimetres: it is not a tank's scan, or its points lie far apart (a wrong scale, a stray \
         cluster); if it is a tank in another unit, say which (--units)"
    )]
    WrongUnits {
        /// The bulk's largest side, in the file's own unit.
        extent: f64,
    },
    #[error("this does not look like a cargo tank: {reason}")]
    NotATank { reason: String },
    #[error("cancelled")]
    Cancelled,
    #[error("invalid configuration: {0}")]
    Config(#[from] crate::config::ConfigError),
}

pub type Result<T> = std::result::Result<T, TanksegError>;

fn repeats(coincident: usize) -> String {
    if coincident == 0 {
        String::new()
    } else {
        format!(
            " ({coincident} more only repeat others: duplicates, or many points in one millimetre)"
        )
    }
}
