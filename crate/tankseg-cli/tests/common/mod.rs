//! What the CLI's integration tests share: running the binary under a time bound.

// Each test binary compiles this module and uses part of it.
#![allow(dead_code)]

use std::process::{Command, Output};
use std::time::Duration;
use tankseg_tests::bound::output_within;

/// The binary, without the array-job engines' variables of the machine running the tests
/// (they would pick a batch's shard).
pub fn tankseg() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_tankseg"));
    for v in [
        "JOB_COMPLETION_INDEX",
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_STEP",
        "SLURM_ARRAY_TASK_COUNT",
        "AWS_BATCH_JOB_ARRAY_INDEX",
        "AWS_BATCH_JOB_ARRAY_SIZE",
    ] {
        c.env_remove(v);
    }
    c
}

pub fn run(args: &[&str]) -> Output {
    output_within(tankseg().args(args), Duration::from_secs(300))
}

fn succeeded(args: &[&str]) -> Output {
    let o = run(args);
    assert!(
        o.status.success(),
        "tankseg {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// Runs `args`, which must succeed: what it said on stderr.
pub fn ok(args: &[&str]) -> String {
    String::from_utf8_lossy(&succeeded(args).stderr).into_owned()
}

/// Runs `args`, which must succeed: its standard output.
pub fn stdout_of(args: &[&str]) -> String {
    String::from_utf8_lossy(&succeeded(args).stdout).into_owned()
}
