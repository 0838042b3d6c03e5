//! Reading scans and writing results. Readers turn bytes into a [`tankseg_core::Cloud`] (metres,
//! f32 relative to an f64 offset) and never panic on bad input: every failure is a [`FormatError`]
//! saying what is wrong with the file.

pub mod ply;

use thiserror::Error;

#[derive(Debug, Error)]
pub enum FormatError {
    #[error("cannot read the file: {0}")]
    Io(#[from] std::io::Error),
    #[error("not a PLY file: {0}")]
    NotPly(String),
    #[error("bad PLY header: {0}")]
    Header(String),
    #[error("the file is truncated: its header announces {expected} points but the data ends after {found}")]
    Truncated { expected: u64, found: u64 },
    #[error("bad PLY data at point {index}: {reason}")]
    Data { index: u64, reason: String },
}

/// Progress while reading: (bytes read, points read).
pub type ReadProgress<'a> = &'a mut dyn FnMut(u64, u64);
