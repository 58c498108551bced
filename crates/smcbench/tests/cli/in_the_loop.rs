//! `smcbench pil` and `smcbench twin`: the input checks that need no emulator and no runner
//! (the runs themselves are examples/firmware/pil.sh and crates/smcbench-rt/twin-run.sh, with
//! QEMU and real processes).

use crate::common::{assert_bad_input, run_in};

#[test]
fn pil_refuses_a_missing_or_non_elf_firmware_before_starting_anything() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["pil", "--firmware", "no-such.elf"]);
    assert_bad_input(
        &o,
        &["--firmware no-such.elf", "cargo build --release --bin pil"],
    );
    std::fs::write(dir.path().join("fw.bin"), b"not an ELF").unwrap();
    let o = run_in(dir.path(), &["pil", "--firmware", "fw.bin", "--out", "out"]);
    assert_bad_input(&o, &["--firmware fw.bin: not an ELF file"]);
    assert!(!dir.path().join("out").exists(), "nothing written");
    for (flag, bad, needle) in [
        ("--deadline", "0", "allowed [0.01, 3600]"),
        ("--deadline", "nan", "out of range"),
        ("--clock-mhz", "-5", "allowed [1, 10000]"),
    ] {
        let arg = format!("{flag}={bad}");
        let o = run_in(dir.path(), &["pil", "--firmware", "fw.bin", &arg]);
        assert_eq!(o.status.code(), Some(2), "{flag} {bad}");
        assert!(crate::common::stderr(&o).contains(needle), "{flag} {bad}");
    }
}

#[test]
fn twin_never_replaces_a_file_that_is_not_a_socket() {
    let dir = tempfile::tempdir().unwrap();
    let precious = dir.path().join("data.csv");
    std::fs::write(&precious, "t,x\n0,0\n").unwrap();
    let o = run_in(dir.path(), &["twin", "--socket", "data.csv"]);
    assert_bad_input(&o, &["--socket data.csv: exists and is not a socket"]);
    assert_eq!(std::fs::read_to_string(&precious).unwrap(), "t,x\n0,0\n");
    // a scenario longer than a real-time run can log is refused before listening
    let o = run_in(
        dir.path(),
        &["twin", "--socket", "t.sock", "--set", "duration=2000"],
    );
    assert_bad_input(&o, &["duration = 2000 s", "20000000 periods"]);
    assert!(!dir.path().join("t.sock").exists());
    let o = run_in(
        dir.path(),
        &["twin", "--socket", "t.sock", "--fault", "hang@3"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(crate::common::stderr(&o).contains("stall@K, nan@K or slow@K:MS"));
}

/// The twin and identification model the voice coil only: another plant kind is refused
/// before anything is opened, read or written.
#[test]
fn twin_and_identify_refuse_another_plant_kind() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &["twin", "--set", "plant.kind=pendulum", "--socket", "t.sock"],
    );
    assert_bad_input(
        &o,
        &[
            "plant.kind = \"pendulum\"",
            "\"voice-coil\" (the twin models the voice coil only)",
        ],
    );
    assert!(!dir.path().join("t.sock").exists());
    let o = run_in(
        dir.path(),
        &[
            "identify",
            "no-such-log.csv",
            "--mass",
            "0.5",
            "--set",
            "plant.kind=dc-motor",
            "--out",
            "id",
        ],
    );
    assert_bad_input(
        &o,
        &[
            "plant.kind = \"dc-motor\"",
            "(identification models the voice coil only)",
        ],
    );
    assert!(!dir.path().join("id").exists());
}
