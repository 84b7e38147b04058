//! Child processes with a time limit: a binary that hangs fails its test with a message naming
//! the command, instead of blocking the whole test run.

use std::io::Read;
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

/// How long a child may run: the slowest runs (the CLI on the real clips, built with the test
/// profile, on a loaded machine) take a few minutes.
pub const LIMIT: Duration = Duration::from_secs(900);

/// Waits for `child` at most `limit`; past it, kills it and panics naming `what`.
pub fn wait_within(child: &mut Child, limit: Duration, what: &dyn std::fmt::Debug) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("waiting for a child process") {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "{what:?} did not finish within {} s (killed)",
                limit.as_secs()
            );
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// [`Command::output`] and [`Command::status`] within [`LIMIT`].
pub trait Bounded {
    /// Like [`Command::output`] (stdin closed, stdout and stderr captured), but kills the child
    /// and panics after [`LIMIT`].
    fn output_bounded(&mut self) -> std::io::Result<Output>;
    /// Like [`Command::status`] (stdio inherited), but kills the child and panics after
    /// [`LIMIT`].
    fn status_bounded(&mut self) -> std::io::Result<ExitStatus>;
}

impl Bounded for Command {
    fn output_bounded(&mut self) -> std::io::Result<Output> {
        let mut child = self
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()?;
        // Both pipes read on their own threads, so a child filling one never blocks on it.
        let read = |mut r: Box<dyn Read + Send>| {
            std::thread::spawn(move || {
                let mut b = Vec::new();
                r.read_to_end(&mut b).map(|_| b)
            })
        };
        let out = read(Box::new(child.stdout.take().expect("piped stdout")));
        let err = read(Box::new(child.stderr.take().expect("piped stderr")));
        let status = wait_within(&mut child, LIMIT, &*self);
        Ok(Output {
            status,
            stdout: out.join().expect("reading stdout")?,
            stderr: err.join().expect("reading stderr")?,
        })
    }

    fn status_bounded(&mut self) -> std::io::Result<ExitStatus> {
        let mut child = self.spawn()?;
        Ok(wait_within(&mut child, LIMIT, &*self))
    }
}
