//! Sweeps and multi-file outputs never lose or mix data, and bad grids are refused up front:
//! bad `--param` values, grids too large for bounded memory, a second process on the same
//! directory, corrupted rows on resume and merge, write errors mid-sweep, and a compare or
//! design whose files cannot all be written.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::*;

const SHORT: [&str; 4] = [
    "--set",
    "duration=0.05",
    "--set",
    "metrics.steady_from=0.02",
];

/// `smcbench sweep --param p… --seeds n --out out` on a short scenario, plus `extra`.
fn sweep_args(params: &[&str], seeds: &str, out: &str, extra: &[&str]) -> Vec<String> {
    let mut v = vec!["sweep".to_string()];
    for p in params {
        v.push("--param".into());
        v.push(p.to_string());
    }
    v.extend(["--seeds", seeds, "--out", out].map(String::from));
    v.extend(SHORT.iter().map(|s| s.to_string()));
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn run_args(dir: &Path, args: &[String]) -> std::process::Output {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    run_in(dir, &a)
}

/// The reproducers' grid: `--param controller.beta1=0.4:0.95:20
/// --param controller.beta2=-0.2:0.9:20 --seeds 10`, plus `extra` params.
fn p_grid(extra: &[&str], out: &str) -> Vec<String> {
    let mut params = vec![
        "controller.beta1=0.4:0.95:20",
        "controller.beta2=-0.2:0.9:20",
    ];
    params.extend(extra);
    sweep_args(&params, "10", out, &[])
}

#[test]
fn bad_param_values_are_refused_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: [(&str, &[&str]); 7] = [
        ("controller.kind=tsm,pid", &["controller.kind", "pid"]),
        ("controller.beta1=0:1", &["controller.beta1", "0:1"]),
        ("controller.beta1=", &["controller.beta1", "no value"]),
        ("=", &["'=' for '--param <KEY=SPEC>'", "key is empty"]),
        ("controller.beta1=1e400,0.5", &["controller.beta1", "1e400"]),
        ("plant=1", &["plant", "1"]),
        ("sensor.delay=1.5,2", &["sensor.delay", "1.5"]),
    ];
    for (i, (param, needles)) in cases.iter().enumerate() {
        let out = format!("o{i}");
        // alone, and with the reproducers' grid around it
        for args in [sweep_args(&[param], "1", &out, &[]), p_grid(&[param], &out)] {
            let o = run_args(d, &args);
            assert_bad_input(&o, needles);
            assert!(
                !d.join(&out).join("results.csv").exists(),
                "{param}: nothing may run"
            );
        }
    }
    // non-finite values given as TOML words are refused too
    assert_bad_input(
        &run_args(d, &sweep_args(&["controller.beta1=inf,0.5"], "1", "x", &[])),
        &["controller.beta1", "inf", "finite"],
    );
    assert_bad_input(
        &run_args(d, &sweep_args(&["controller.beta1=0.5,nan"], "1", "x", &[])),
        &["controller.beta1", "nan", "finite"],
    );
}

#[test]
fn range_errors_that_depend_on_the_combination_stay_error_rows() {
    // β₂ = 0.9 > β₁ = 0.85 (the default) only in combination: the cell's rows say why
    let dir = tempfile::tempdir().unwrap();
    let o = run_args(
        dir.path(),
        &sweep_args(&["controller.beta2=0.1,0.9"], "1", "o", &[]),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(dir.path().join("o/results.csv")).unwrap();
    let bad = text.lines().find(|l| l.starts_with("1,")).unwrap();
    assert!(bad.contains("controller.beta2"), "{bad}");
}

#[test]
fn a_key_swept_twice_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    assert_bad_input(
        &run_args(
            dir.path(),
            &sweep_args(
                &["controller.beta1=0.5,0.6", "controller.beta1=0.7,0.8"],
                "1",
                "o",
                &[],
            ),
        ),
        &["controller.beta1", "twice"],
    );
    assert!(!dir.path().join("o/results.csv").exists());
}

#[test]
fn a_grid_beyond_2_pow_64_runs_is_refused_without_overflow() {
    let dir = tempfile::tempdir().unwrap();
    let t0 = Instant::now();
    let o = run_args(
        dir.path(),
        &sweep_args(
            &[
                "controller.beta1=0.4:0.95:65536",
                "controller.beta2=-0.2:0.3:65536",
                "sensor.noise_std=0:1e-4:65536",
                "plant.mass=0.5:2:65536",
            ],
            "1",
            "o",
            &[],
        ),
    );
    assert_bad_input(&o, &["runs", "2^28"]);
    assert!(t0.elapsed() < Duration::from_secs(60));
    assert!(!dir.path().join("o/results.csv").exists());
}

#[test]
fn a_grid_too_large_for_bounded_memory_is_refused_by_a_documented_limit() {
    // 60,000 cells × 10⁶ seeds = 6·10¹⁰ runs: one bit per run would be 7.5 GB
    let dir = tempfile::tempdir().unwrap();
    let t0 = Instant::now();
    let o = run_args(
        dir.path(),
        &sweep_args(&["controller.beta1=0.4:0.95:60000"], "1000000", "o", &[]),
    );
    assert_bad_input(&o, &["60000000000 runs", "2^28 = 268435456"]);
    assert!(t0.elapsed() < Duration::from_secs(30), "refused up front");
}

/// The peak resident memory of a process, in kB (Linux).
#[cfg(target_os = "linux")]
fn peak_rss_kb(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

#[cfg(target_os = "linux")]
#[test]
fn the_largest_accepted_grid_runs_in_bounded_memory() {
    // 16384 × 16384 = 2^28 runs, the limit: a list of the runs to do would be 2 GiB
    let dir = tempfile::tempdir().unwrap();
    let args = sweep_args(
        &[
            "controller.beta1=0.5:0.95:16384",
            "controller.beta2=-0.2:0.4:16384",
        ],
        "1",
        "big",
        &["--threads", "1"],
    );
    let mut child = bin()
        .current_dir(dir.path())
        .args(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let results = dir.path().join("big/results.csv");
    let t0 = Instant::now();
    // running well past its start: the done-bitset and the lazy list are set up before the
    // first row, and 200 rows on disk means the writer has flushed several times (an event
    // to wait for, not a time)
    while std::fs::read_to_string(&results)
        .map(|t| t.lines().count())
        .unwrap_or(0)
        < 200
        && t0.elapsed() < Duration::from_secs(120)
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    let peak = peak_rss_kb(child.id());
    child.kill().unwrap();
    child.wait().unwrap();
    let peak = peak.expect("VmHWM of the running sweep");
    assert!(
        peak < 200_000,
        "peak resident memory {peak} kB at the largest grid"
    );
    assert!(
        std::fs::read_to_string(&results).unwrap().lines().count() >= 200,
        "the sweep was running"
    );
}

#[test]
fn a_second_sweep_on_a_locked_directory_is_refused_naming_the_holder() {
    const SCENARIO: &str = "[sensor]\nnoise_std = 1e-5\n";
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // the first sweep reads its scenario from a FIFO: it takes the lock (before reading any
    // input), then waits for the scenario, so it holds the lock until the test writes it,
    // however fast or slow the machine is
    let fifo = d.join("scenario.toml");
    mkfifo(&fifo);
    let mut args = p_grid(&[], "shared");
    args.extend(["--scenario", "scenario.toml"].map(String::from));
    let first = bin()
        .current_dir(d)
        .args(&args)
        .args(["--threads", "1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // the lock names its holder once taken
    let holder = format!("pid {}", first.id());
    let t0 = Instant::now();
    while !std::fs::read_to_string(d.join("shared/.lock")).is_ok_and(|t| t.contains(&holder)) {
        assert!(t0.elapsed() < Duration::from_secs(60), "no lock taken");
        std::thread::sleep(Duration::from_millis(2));
    }
    let mut resume = args.clone();
    resume.push("--resume".into());
    for second in [args.clone(), resume] {
        let o = run_args(d, &second);
        assert_bad_input(&o, &["shared", "in use by another smcbench", &holder]);
    }
    // now the first may go on (opening the FIFO for writing waits for its reader)
    std::fs::write(&fifo, SCENARIO).unwrap();
    let out = first.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "the first finishes: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(d.join("shared/results.csv")).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    let unique: std::collections::BTreeSet<&str> = rows.iter().copied().collect();
    assert_eq!((rows.len(), unique.len()), (4000, 4000));
    // released: the directory can be resumed (nothing left to run) once the first is done,
    // with the scenario the FIFO gave, now from a file
    std::fs::write(d.join("same.toml"), SCENARIO).unwrap();
    let mut again = p_grid(&[], "shared");
    again.extend(["--scenario", "same.toml", "--resume"].map(String::from));
    let again: Vec<&str> = again.iter().map(String::as_str).collect();
    let o = run_in(d, &again);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("4000 were already done"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn resume_without_a_manifest_is_refused_when_rows_exist() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let args = sweep_args(&["controller.beta1=0.6,0.8"], "2", "o", &[]);
    assert!(run_args(d, &args).status.success());
    std::fs::remove_file(d.join("o/manifest.json")).unwrap();
    let before = std::fs::read(d.join("o/results.csv")).unwrap();
    let mut resume = args.clone();
    resume.push("--resume".into());
    assert_bad_input(&run_args(d, &resume), &["--resume", "manifest.json"]);
    assert_eq!(std::fs::read(d.join("o/results.csv")).unwrap(), before);
    // with neither file, --resume starts the sweep afresh
    let fresh = sweep_args(&["controller.beta1=0.6,0.8"], "2", "n", &["--resume"]);
    let o = run_args(d, &fresh);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(d.join("n/results.csv"))
            .unwrap()
            .lines()
            .count(),
        5
    );
}

/// A finished 2 × 2 cells × 2 seeds sweep in `d/name`; returns its args and results.csv.
fn small_sweep(d: &Path, name: &str, extra: &[&str]) -> (Vec<String>, String) {
    let args = sweep_args(
        &["controller.beta1=0.6,0.8", "sensor.noise_std=0,4.58e-5"],
        "2",
        name,
        extra,
    );
    let o = run_args(d, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(d.join(name).join("results.csv")).unwrap();
    (args, text)
}

/// `text` with field `col` of data row `row` (0-based, after the header) set to `value`.
fn with_field(text: &str, row: usize, col: &str, value: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let i = header.iter().position(|h| *h == col).unwrap();
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(lines[row + 1].as_bytes());
    let rec = rdr.records().next().unwrap().unwrap();
    let mut fields: Vec<String> = rec.iter().map(String::from).collect();
    fields[i] = value.to_string();
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&fields).unwrap();
    lines[row + 1] = String::from_utf8(w.into_inner().unwrap())
        .unwrap()
        .trim_end()
        .to_string();
    lines.join("\n") + "\n"
}

#[test]
fn corrupted_rows_are_refused_on_resume_and_merge_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (args, good) = small_sweep(d, "o", &[]);
    let mut resume = args.clone();
    resume.push("--resume".into());
    let nul_block = {
        let mut lines: Vec<&str> = good.lines().collect();
        let block = "\0".repeat(512);
        lines.insert(3, &block);
        lines.join("\n") + "\n"
    };
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "truncated metric",
            with_field(&good, 1, "energy", "xyz"),
            vec!["line 3", "energy", "xyz"],
        ),
        (
            "padded cell id",
            with_field(&good, 0, "cell", "0000"),
            vec!["line 2", "cell", "0000"],
        ),
        (
            "cell id out of range",
            with_field(&good, 2, "cell", "99"),
            vec!["line 4", "cell 99", "out of range"],
        ),
        (
            "seed out of range",
            with_field(&good, 1, "seed", "7"),
            vec!["line 3", "seed 7"],
        ),
        (
            "parameter value not the cell's",
            with_field(&good, 0, "controller.beta1", "0.7"),
            vec!["line 2", "controller.beta1", "0.7"],
        ),
        (
            "another controller",
            with_field(&good, 1, "controller", "tsm"),
            vec!["line 3", "controller", "tsm"],
        ),
        (
            "admissible not a boolean",
            with_field(&good, 1, "admissible", "maybe"),
            vec!["line 3", "admissible", "maybe"],
        ),
        (
            "metric out of f64 range",
            with_field(&good, 1, "energy", "1e400"),
            vec!["line 3", "energy", "1e400"],
        ),
        (
            "fractional count",
            with_field(&good, 1, "commutations", "1.5"),
            vec!["line 3", "commutations", "1.5"],
        ),
        (
            "metrics on an error row",
            with_field(&good, 1, "error", "boom"),
            vec!["line 3", "error"],
        ),
        ("NUL block", nul_block, vec!["line 4"]),
    ];
    for (what, text, needles) in &cases {
        std::fs::write(d.join("o/results.csv"), text).unwrap();
        let o = run_args(d, &resume);
        let mut n = needles.clone();
        n.push("results.csv");
        assert_bad_input(&o, &n);
        assert_eq!(
            std::fs::read_to_string(d.join("o/results.csv")).unwrap(),
            *text,
            "{what}: the file is left as it was"
        );
    }
    // merge validates its inputs the same way
    let (_, s1) = small_sweep(d, "s1", &["--shard", "1/2"]);
    small_sweep(d, "s2", &["--shard", "2/2"]);
    std::fs::write(
        d.join("s1/results.csv"),
        with_field(&s1, 0, "energy", "xyz"),
    )
    .unwrap();
    assert_bad_input(
        &run_in(d, &["merge", "s1", "s2", "--out", "m"]),
        &["s1/results.csv line 2", "energy", "xyz"],
    );
    assert!(!d.join("m/results.csv").exists(), "no merged rows written");
    // a row of the other shard in a shard's file is refused
    let (_, s2) = small_sweep(d, "t2", &["--shard", "2/2"]);
    let other = s2.lines().nth(1).unwrap();
    std::fs::write(d.join("s1/results.csv"), format!("{s1}{other}\n")).unwrap();
    assert_bad_input(
        &run_in(d, &["merge", "s1", "s2", "--out", "m"]),
        &["s1/results.csv line 6", "shard"],
    );
}

#[test]
fn a_nul_tail_after_a_crash_is_cut_and_its_runs_redone() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (args, good) = small_sweep(d, "o", &[]);
    // the last row lost, and a block of zeros where the file was extended
    let mut lines: Vec<&str> = good.lines().collect();
    lines.pop();
    let torn = lines.join("\n") + "\n" + &"\0".repeat(4096);
    std::fs::write(d.join("o/results.csv"), torn).unwrap();
    let mut resume = args.clone();
    resume.push("--resume".into());
    let o = run_args(d, &resume);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("7 were already done"), "{}", stdout(&o));
    let mut a: Vec<String> = good.lines().map(String::from).collect();
    let mut b: Vec<String> = std::fs::read_to_string(d.join("o/results.csv"))
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    a.sort();
    b.sort();
    assert_eq!(a, b);
}

#[test]
fn a_run_into_a_directory_named_like_its_trace_leaves_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir_all(d.join("rd/trace.csv")).unwrap();
    let o = run_in(
        d,
        &[
            "run",
            "--out",
            "rd",
            "--set",
            "duration=0.05",
            "--set",
            "metrics.steady_from=0.04",
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("trace.csv"), "{}", stderr(&o));
    for e in std::fs::read_dir(d.join("rd")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp"), "temporary file left: {name}");
    }
    assert_eq!(
        std::fs::read_dir(d.join("rd/trace.csv")).unwrap().count(),
        0
    );
}

#[cfg(unix)]
#[test]
fn a_sweep_stops_at_the_first_write_error_and_names_the_file() {
    // a file-size limit (SIGXFSZ ignored, so writes fail with EFBIG, as on a full disk);
    // 300 × 300 runs would take minutes: the sweep must stop at the first failed write
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let args = sweep_args(
        &[
            "controller.beta1=0.5:0.95:300",
            "controller.beta2=-0.2:0.4:300",
        ],
        "1",
        "full",
        &[],
    );
    let t0 = Instant::now();
    let o = Command::new("/bin/sh")
        .current_dir(d)
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 256; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_smcbench"))
        .args(&args)
        .output()
        .unwrap();
    let took = t0.elapsed();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "an I/O failure: {err}");
    assert!(err.contains("full/results.csv"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let rows = std::fs::read_to_string(d.join("full/results.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(rows > 10 && rows < 90_000, "{rows} rows");
    assert!(
        took < Duration::from_secs(60),
        "stopped at the first error, not after the whole grid: {took:?}"
    );
    assert!(!d.join("full/cells.csv").exists());
}

fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect()
}

fn no_staging_left(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            !name.starts_with(".staging") && !name.contains(".tmp"),
            "left behind: {name}"
        );
    }
}

#[test]
fn a_failed_compare_replaces_none_of_the_old_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let compare = |seed: &str| {
        run_in(
            d,
            &[
                "compare",
                "--no-robustness",
                "--seed",
                seed,
                "--out",
                "o",
                "--set",
                "duration=0.2",
                "--set",
                "metrics.steady_from=0.1",
            ],
        )
    };
    let o = compare("1");
    assert!(o.status.success(), "{}", stderr(&o));
    let old = snapshot(&d.join("o"));
    assert!(old.contains_key("summary.json") && old.contains_key("report.html"));
    // the last file written cannot be replaced: a directory stands in its place
    std::fs::remove_file(d.join("o/report.html")).unwrap();
    std::fs::create_dir(d.join("o/report.html")).unwrap();
    let o = compare("2");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("report.html"), "{}", stderr(&o));
    let now = snapshot(&d.join("o"));
    for (name, bytes) in &old {
        if name != "report.html" {
            assert!(now.get(name) == Some(bytes), "{name} was replaced");
        }
    }
    no_staging_left(&d.join("o"));
    // the same compare with the target free replaces the files (so the check above can fail)
    std::fs::remove_dir(d.join("o/report.html")).unwrap();
    let o = compare("2");
    assert!(o.status.success(), "{}", stderr(&o));
    let new = snapshot(&d.join("o"));
    assert_ne!(new["summary.json"], old["summary.json"]);
    no_staging_left(&d.join("o"));
}

#[test]
fn failed_design_figures_replace_none_of_the_old_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let design = |ratio: &str| run_in(d, &["design", "--ratio", ratio, "--out", "fig"]);
    let o = design("0.3");
    assert!(o.status.success(), "{}", stderr(&o));
    let old = snapshot(&d.join("fig"));
    std::fs::remove_file(d.join("fig/j_map.png")).unwrap();
    std::fs::create_dir(d.join("fig/j_map.png")).unwrap();
    let o = design("0.4");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("j_map.png"), "{}", stderr(&o));
    let now = snapshot(&d.join("fig"));
    for (name, bytes) in &old {
        if name != "j_map.png" {
            assert!(now.get(name) == Some(bytes), "{name} was replaced");
        }
    }
    no_staging_left(&d.join("fig"));
    std::fs::remove_dir(d.join("fig/j_map.png")).unwrap();
    assert!(design("0.4").status.success());
    assert_ne!(
        snapshot(&d.join("fig"))["admissible.svg"],
        old["admissible.svg"]
    );
}
