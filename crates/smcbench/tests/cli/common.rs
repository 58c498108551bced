//! Helpers: run the binary as a user would.

use std::path::Path;
use std::process::{Command, Output};

/// The `smcbench` binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_smcbench"))
}

/// Runs `smcbench args…` in `dir`.
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    bin()
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the binary runs")
}

/// stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts a bad-input failure: exit code 2, one line on stderr naming `needles`, no panic.
pub fn assert_bad_input(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit code; stderr: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    assert!(
        !err.contains("panicked") && !err.contains("backtrace") && !err.contains("internal error"),
        "{err}"
    );
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}: {err}");
    }
    assert!(o.stdout.is_empty(), "nothing on stdout on failure");
}

/// Makes a FIFO (named pipe) at `p`, with the system's `mkfifo`.
pub fn mkfifo(p: &Path) {
    assert!(Command::new("mkfifo")
        .arg(p)
        .status()
        .expect("mkfifo runs")
        .success());
}
