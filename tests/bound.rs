//! Bounds on how long a test may take. A regression that makes work grow (the old N² duplicate
//! search, a loop that no longer ends) must fail its test, not slow CI towards its time limit. The
//! bounds are generous, about ten times what the work takes here, so a slow machine stays inside
//! them.

use std::process::{Child, Command, Output, Stdio};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// While alive, a watch on the test in progress: past `limit` the whole test binary exits with an
/// error naming `what`. Work in this process cannot be stopped from outside, and a test that hangs
/// would hold the binary (and CI) forever.
pub struct Deadline {
    done: Arc<(Mutex<bool>, Condvar)>,
}

impl Deadline {
    pub fn new(what: impl Into<String>, limit: Duration) -> Deadline {
        let done = Arc::new((Mutex::new(false), Condvar::new()));
        let watch = Arc::clone(&done);
        let what = what.into();
        std::thread::spawn(move || {
            let (lock, cvar) = &*watch;
            let (finished, timeout) = cvar
                .wait_timeout_while(lock.lock().unwrap(), limit, |finished| !*finished)
                .unwrap();
            if !*finished && timeout.timed_out() {
                // Past the test harness's capture (which `eprintln!` would write into, and which
                // exiting loses).
                use std::io::Write;
                let _ = writeln!(
                    std::io::stderr(),
                    "{what}: still running after {limit:?}, its bound; failing the test binary"
                );
                std::process::exit(1);
            }
        });
        Deadline { done }
    }

    /// The bound on segmenting `points` points in a test: 30 s, and 10 s more per million points
    /// (a 1.5 M-point tank takes about 2 s here, two tests at a time).
    pub fn for_points(what: impl Into<String>, points: usize) -> Deadline {
        Deadline::new(
            what,
            Duration::from_secs_f64(30.0 + 10.0 * points as f64 / 1e6),
        )
    }
}

impl Drop for Deadline {
    fn drop(&mut self) {
        let (lock, cvar) = &*self.done;
        *lock.lock().unwrap() = true;
        cvar.notify_all();
    }
}

/// Runs `command` to its end with its output captured, killing it and failing the test past
/// `limit`.
pub fn output_within(command: &mut Command, limit: Duration) -> Output {
    let mut child: Child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the command starts");
    // Read the pipes on their own threads: a child writing more than a pipe holds would block.
    let out = child.stdout.take().map(drain);
    let err = child.stderr.take().map(drain);
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("the command can be waited for") {
            break status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{command:?}: still running after {limit:?}, its bound; killed");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let join = |h: Option<std::thread::JoinHandle<Vec<u8>>>| {
        h.map_or_else(Vec::new, |h| h.join().unwrap_or_default())
    };
    Output {
        status,
        stdout: join(out),
        stderr: join(err),
    }
}

fn drain(mut r: impl std::io::Read + Send + 'static) -> std::thread::JoinHandle<Vec<u8>> {
    std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = r.read_to_end(&mut v);
        v
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Set in the child that [`a_deadline_past_its_bound_fails_the_binary`] runs.
    const CHILD: &str = "TANKSEG_DEADLINE_CHILD";

    /// In the child only: a test that overruns its deadline.
    #[test]
    fn overrunning_child() {
        if std::env::var_os(CHILD).is_some() {
            let _bound = Deadline::new("the overrunning child", Duration::from_millis(100));
            std::thread::sleep(Duration::from_secs(20));
        }
    }

    #[test]
    fn a_deadline_past_its_bound_fails_the_binary() {
        let exe = std::env::current_exe().unwrap();
        let o = output_within(
            Command::new(exe)
                .args([
                    "--exact",
                    "bound::tests::overrunning_child",
                    "--test-threads=1",
                ])
                .env(CHILD, "1"),
            Duration::from_secs(15),
        );
        assert_eq!(o.status.code(), Some(1));
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            e.contains("the overrunning child: still running after 100ms, its bound"),
            "{e}"
        );
        // Within its bound, a deadline changes nothing.
        let _bound = Deadline::new("a quick test", Duration::from_secs(5));
    }

    #[test]
    fn a_command_past_its_bound_is_killed_and_fails() {
        let r = std::panic::catch_unwind(|| {
            output_within(Command::new("sleep").arg("5"), Duration::from_millis(200))
        });
        assert!(r.is_err());
        let o = output_within(
            Command::new("sh").args(["-c", "echo out; echo err >&2; exit 3"]),
            Duration::from_secs(20),
        );
        assert_eq!(o.status.code(), Some(3));
        assert_eq!(o.stdout, b"out\n");
        assert_eq!(o.stderr, b"err\n");
    }
}
