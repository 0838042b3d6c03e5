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

impl TanksegError {
    /// A refusal of the scan as no tank, with what the trials doubted of how it was read (a way
    /// up, a unit): taken another way it may be one, and the message should say so.
    pub fn with_doubts(self, doubts: &[String]) -> TanksegError {
        match self {
            TanksegError::NotATank { reason } if !doubts.is_empty() => TanksegError::NotATank {
                reason: format!("{reason}; but {}", doubts.join("; ")),
            },
            e => e,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refusal_says_what_the_trials_doubted() {
        let doubt = "the scan may not be +z up: … say so (--up=y)".to_string();
        let e = TanksegError::NotATank {
            reason: "it looks like a room".into(),
        };
        assert_eq!(
            e.with_doubts(std::slice::from_ref(&doubt)).to_string(),
            format!("this does not look like a cargo tank: it looks like a room; but {doubt}")
        );
        let few = TanksegError::TooFewPoints {
            found: 1,
            needed: 2,
            coincident: 0,
        };
        assert!(!few.with_doubts(&[doubt]).to_string().contains("--up"));
    }
}
