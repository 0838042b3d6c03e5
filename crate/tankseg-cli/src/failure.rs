//! Why a command failed, and the exit code that tells a script which kind of failure it was (the
//! output contract's "Exit codes": 2 unusable input, 3 an output not written, 4 over a budget,
//! 70 an internal error; never 101 or 134).

use std::path::Path;
use tankseg_core::TanksegError;
use tankseg_formats::FormatError;

#[derive(Debug)]
pub enum Failure {
    /// The input (a scan, a config, an argument) cannot be used; the message says why.
    Input(String),
    /// An output could not be written; nothing partial is left under its name.
    Output(String),
    /// Over a memory or point budget.
    Budget(String),
    /// A bug: a panic caught, or a state the code does not expect.
    Internal(String),
}

impl Failure {
    pub fn code(&self) -> u8 {
        match self {
            Failure::Input(_) => 2,
            Failure::Output(_) => 3,
            Failure::Budget(_) => 4,
            Failure::Internal(_) => 70,
        }
    }

    pub fn message(&self) -> &str {
        match self {
            Failure::Input(m) | Failure::Output(m) | Failure::Budget(m) | Failure::Internal(m) => m,
        }
    }

    /// The failure an exit code says, with `message`.
    pub fn of_code(code: u8, message: String) -> Failure {
        match code {
            2 => Failure::Input(message),
            3 => Failure::Output(message),
            4 => Failure::Budget(message),
            _ => Failure::Internal(message),
        }
    }

    /// Reading `path` failed.
    pub fn reading(path: &Path, e: FormatError) -> Failure {
        let message = format!("{}: {e}", path.display());
        match e {
            FormatError::OverBudget { .. } => Failure::Budget(message),
            _ => Failure::Input(message),
        }
    }

    /// Segmenting the scan at `path` failed.
    pub fn segmenting(path: &Path, e: TanksegError) -> Failure {
        let message = format!("{}: {e}", path.display());
        match e {
            // The CLI never cancels a run.
            TanksegError::Cancelled => Failure::Internal(message),
            _ => Failure::Input(message),
        }
    }

    /// Writing `path` failed.
    pub fn writing(path: &Path, e: impl std::fmt::Display) -> Failure {
        Failure::Output(format!("cannot write {}: {e}", path.display()))
    }
}

/// Arguments and inputs that are wrong say so as unusable input.
impl From<String> for Failure {
    fn from(message: String) -> Failure {
        Failure::Input(message)
    }
}

impl From<&str> for Failure {
    fn from(message: &str) -> Failure {
        Failure::Input(message.to_string())
    }
}
