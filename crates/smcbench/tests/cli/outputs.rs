//! Every command that writes files, through the one output module: an output that is one of
//! the inputs is refused, a target that is not a regular file or directory is refused (never
//! written through nor replaced), a planted `.lock` link is never followed, the temporaries
//! of dead processes go, and the files of an earlier output set that this one did not write
//! go (listed on stderr).

use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::process::Output;

use crate::common::*;

const SHORT: [&str; 4] = ["--set", "duration=0.3", "--set", "metrics.steady_from=0.2"];

/// A pid that is not running: a child that has exited and was reaped.
fn dead_pid() -> u32 {
    let mut c = std::process::Command::new("true").spawn().unwrap();
    let pid = c.id();
    c.wait().unwrap();
    pid
}

fn args_of(v: &[&str], out: &str) -> Vec<String> {
    v.iter().map(|a| a.replace("{out}", out)).collect()
}

fn run_v(d: &Path, args: &[String]) -> Output {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    run_in(d, &a)
}

/// A command that writes a directory: its arguments (`{out}` for the output), the names it
/// writes (one `*` matching any run of characters, as the command declares them), and an
/// owned name it does not write this time (a file of an earlier, larger set).
struct Case {
    name: &'static str,
    args: &'static [&'static str],
    files: &'static [&'static str],
    stale: &'static [&'static str],
    /// `--scenario` or the like naming an input, put before the others to make the output an
    /// input: the flag and the owned file name it points at.
    input_flag: &'static str,
    input_name: &'static str,
}

const CASES: &[Case] = &[
    Case {
        name: "run",
        args: &["run", "--out", "{out}"],
        files: &["summary.json", "trace.csv"],
        stale: &[],
        input_flag: "--scenario",
        input_name: "summary.json",
    },
    Case {
        name: "compare",
        args: &[
            "compare",
            "--controllers",
            "tsm,es-sosmc",
            "--no-robustness",
            "--out",
            "{out}",
        ],
        files: &[
            "summary.json",
            "report.html",
            "trace-*.csv",
            "position.svg",
            "position.png",
            "energy.svg",
            "energy.png",
            "control.svg",
            "control.png",
            "phase.svg",
            "phase.png",
            "noise.svg",
            "noise.png",
        ],
        // the trace of a third controller of an earlier compare
        stale: &["trace-pd.csv"],
        input_flag: "--scenario",
        input_name: "report.html",
    },
    Case {
        name: "design",
        args: &["design", "--out", "{out}"],
        files: &[
            "admissible.svg",
            "admissible.png",
            "j_hat.svg",
            "j_hat.png",
            "j_map.svg",
            "j_map.png",
        ],
        stale: &[],
        input_flag: "--scenario",
        input_name: "j_hat.svg",
    },
    Case {
        name: "sweep",
        args: &[
            "sweep",
            "--param",
            "controller.beta1=0.6,0.8",
            "--out",
            "{out}",
        ],
        files: &[
            "manifest.json",
            "results.csv",
            "cells.csv",
            "map-*.svg",
            "map-*.png",
        ],
        // the heat maps of an earlier sweep over two ranges
        stale: &["map-energy.svg", "map-energy.png"],
        input_flag: "--scenario",
        input_name: "cells.csv",
    },
    Case {
        name: "replay",
        args: &["replay", "rig/trace.csv", "--out", "{out}"],
        files: &[
            "replay.json",
            "report.html",
            "log*-position.svg",
            "log*-position.png",
            "log*-energy.svg",
            "log*-energy.png",
            "log*-control.svg",
            "log*-control.png",
        ],
        // the figures of a second log of an earlier replay
        stale: &["log2-position.svg", "log2-energy.png"],
        input_flag: "--scenario",
        input_name: "replay.json",
    },
    Case {
        name: "identify",
        args: &[
            "identify",
            "rig/trace.csv",
            "--mass",
            "0.538",
            "--fix",
            "lag,coulomb,viscous,cogging",
            "--out",
            "{out}",
        ],
        files: &[
            "identified.json",
            "identified.toml",
            "report.html",
            "fit*-position.svg",
            "fit*-position.png",
            "fit-residual-spectrum.svg",
            "fit-residual-spectrum.png",
            "fit-residual-histogram.svg",
            "fit-residual-histogram.png",
        ],
        // the fit of a second log of an earlier identify
        stale: &["fit2-position.svg", "fit2-position.png"],
        input_flag: "--scenario",
        input_name: "identified.toml",
    },
];

fn case(name: &str) -> &'static Case {
    CASES.iter().find(|c| c.name == name).unwrap()
}

fn matches(pattern: &str, name: &str) -> bool {
    match pattern.split_once('*') {
        None => pattern == name,
        Some((pre, post)) => {
            name.len() >= pre.len() + post.len() && name.starts_with(pre) && name.ends_with(post)
        }
    }
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// For the log commands, a log `rig/trace.csv` (a short run).
fn setup(d: &Path, with_log: bool) {
    if with_log {
        let mut a = vec!["run", "--controller", "tsm", "--seed", "5", "--out", "rig"];
        a.extend(SHORT);
        let o = run_in(d, &a);
        assert!(o.status.success(), "{}", stderr(&o));
    }
}

/// The embedded default scenario, as `smcbench config` prints it.
fn smcbench_sim_default() -> String {
    let o = run_in(Path::new("."), &["config"]);
    assert!(o.status.success());
    stdout(&o)
}

/// (1) `--out DIR` holding an input under a name the command writes, the input spelled
/// differently: refused (exit 2) and the input left as it was.
fn refuses_an_output_that_is_an_input(c: &Case) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("o")).unwrap();
    std::fs::create_dir(d.join("rig")).unwrap();
    std::fs::write(d.join("rig/trace.csv"), "t,x,u\n").unwrap();
    let text = smcbench_sim_default();
    std::fs::write(d.join("o").join(c.input_name), &text).unwrap();
    let input = format!("./o/../o/{}", c.input_name);
    let mut args = args_of(c.args, "o");
    args.splice(1..1, [c.input_flag.to_string(), input]);
    let o = run_v(d, &args);
    assert_bad_input(&o, &["is the input", c.input_name]);
    assert_eq!(
        std::fs::read_to_string(d.join("o").join(c.input_name)).unwrap(),
        text,
        "{}: the input is left as it was",
        c.name
    );
    assert_eq!(names(&d.join("o")), [c.input_name], "{}", c.name);
}

/// (2) `--out` a FIFO, a character device or a regular file: refused (exit 2), left as it
/// was.
fn refuses_a_target_that_is_not_a_directory(c: &Case) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    mkfifo(&d.join("fifo"));
    std::fs::write(d.join("file"), "mine").unwrap();
    for (out, what) in [
        ("fifo", "a FIFO, not a directory"),
        ("/dev/null", "a character device, not a directory"),
        ("file", "a regular file, not a directory"),
    ] {
        let o = run_v(d, &args_of(c.args, out));
        assert_bad_input(&o, &[out, what]);
    }
    assert!(std::fs::metadata(d.join("fifo"))
        .unwrap()
        .file_type()
        .is_fifo());
    assert!(std::fs::metadata("/dev/null")
        .unwrap()
        .file_type()
        .is_char_device());
    assert_eq!(std::fs::read_to_string(d.join("file")).unwrap(), "mine");
}

/// (3)–(5) a successful run into a directory with a planted `.lock` link (for the commands
/// that lock with `.lock`, the planted link is refused first), temporaries of a dead
/// process and the stale files of an earlier set: the link's target is untouched, the
/// temporaries and the stale files go, every file written is one the command owns.
fn writes_safely_into_an_earlier_output(c: &Case) {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    setup(d, c.args.contains(&"rig/trace.csv"));
    let out = d.join("o");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(d.join("victim"), "precious").unwrap();
    std::os::unix::fs::symlink(d.join("victim"), out.join(".lock")).unwrap();
    let dead = dead_pid();
    let temporaries = [
        format!(".manifest.json.tmp.{dead}"),
        format!(".results.csv.tmp.{dead}"),
        format!(".summary.json.tmp.{dead}"),
        format!(".report.html.tmp.{dead}"),
        format!(".staging-{dead}"),
    ];
    for t in &temporaries[..4] {
        std::fs::write(out.join(t), "partial").unwrap();
    }
    std::fs::create_dir(out.join(&temporaries[4])).unwrap();
    std::fs::write(out.join(&temporaries[4]).join("energy.svg"), "<").unwrap();
    for s in c.stale {
        std::fs::write(out.join(s), "earlier").unwrap();
    }
    std::fs::write(out.join("notes.txt"), "the user's").unwrap();
    let mut args = args_of(c.args, "o");
    args.extend(SHORT.map(String::from));
    let holder_lock = c.name == "sweep";
    if holder_lock {
        let o = run_v(d, &args);
        assert_bad_input(&o, &[".lock", "symbolic link"]);
        assert_eq!(
            std::fs::read_to_string(d.join("victim")).unwrap(),
            "precious"
        );
        std::fs::remove_file(out.join(".lock")).unwrap();
    }
    let o = run_v(d, &args);
    assert!(o.status.success(), "{}: {}", c.name, stderr(&o));
    assert_eq!(
        std::fs::read_to_string(d.join("victim")).unwrap(),
        "precious",
        "{}: the planted lock link was followed",
        c.name
    );
    let left = names(&out);
    for t in &temporaries {
        assert!(!left.contains(t), "{}: {t} left", c.name);
    }
    for s in c.stale {
        assert!(!left.contains(&s.to_string()), "{}: stale {s} left", c.name);
    }
    if !c.stale.is_empty() {
        let err = stderr(&o);
        assert!(
            err.contains("stale") && err.contains(c.stale[0]),
            "{}: {err}",
            c.name
        );
    }
    for n in &left {
        assert!(
            n == "notes.txt" || n == ".lock" || c.files.iter().any(|p| matches(p, n)),
            "{}: {n} is not a file the command owns",
            c.name
        );
    }
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "the user's"
    );
    if !holder_lock {
        assert!(
            std::fs::symlink_metadata(out.join(".lock"))
                .unwrap()
                .file_type()
                .is_symlink(),
            "{}: a command that does not use .lock leaves it alone",
            c.name
        );
    }
}

macro_rules! cases {
    ($($test:ident: $name:literal;)*) => {
        $(
            #[test]
            fn $test() {
                let c = case($name);
                refuses_an_output_that_is_an_input(c);
                refuses_a_target_that_is_not_a_directory(c);
                writes_safely_into_an_earlier_output(c);
            }
        )*
    };
}

cases! {
    run_output_is_safe: "run";
    compare_output_is_safe: "compare";
    design_output_is_safe: "design";
    sweep_output_is_safe: "sweep";
    replay_output_is_safe: "replay";
    identify_output_is_safe: "identify";
}

#[test]
fn tuner_refuses_its_scenario_and_devices_and_cleans_its_dead_temporaries() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = smcbench_sim_default();
    std::fs::write(d.join("s.toml"), &text).unwrap();
    // the reproducer: the scenario overwritten with HTML (here spelled another way)
    let o = run_in(d, &["tuner", "--scenario", "s.toml", "--out", "./s.toml"]);
    assert_bad_input(&o, &["is the input", "s.toml"]);
    assert_eq!(std::fs::read_to_string(d.join("s.toml")).unwrap(), text);
    // a FIFO and a character device (a private copy of /dev/null, so that the old
    // behaviour, renaming over it, harms nothing) are refused and stay what they are
    mkfifo(&d.join("fifo"));
    let null = d.join("null");
    let have_null = std::process::Command::new("mknod")
        .arg(&null)
        .args(["c", "1", "3"])
        .status()
        .is_ok_and(|s| s.success());
    for (out, what) in [("fifo", "a FIFO"), ("null", "a character device")] {
        if out == "null" && !have_null {
            continue;
        }
        let o = run_in(d, &["tuner", "--out", out]);
        assert_bad_input(&o, &[out, what, "not a regular file"]);
    }
    assert!(std::fs::metadata(d.join("fifo"))
        .unwrap()
        .file_type()
        .is_fifo());
    if have_null {
        assert!(std::fs::metadata(&null)
            .unwrap()
            .file_type()
            .is_char_device());
    }
    // a dead run's temporary of the page goes; another file's stays
    let dead = dead_pid();
    std::fs::write(d.join(format!(".t.html.tmp.{dead}")), "partial").unwrap();
    std::fs::write(d.join(format!(".other.tmp.{dead}")), "partial").unwrap();
    let o = run_in(d, &["tuner", "--out", "t.html"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("t.html").is_file());
    assert!(!d.join(format!(".t.html.tmp.{dead}")).exists());
    assert!(d.join(format!(".other.tmp.{dead}")).exists());
}

fn small_sweep(d: &Path, out: &str, shard: Option<&str>) {
    let mut a = vec![
        "sweep",
        "--param",
        "controller.beta1=0.6,0.7,0.8",
        "--seeds",
        "2",
        "--out",
        out,
    ];
    if let Some(s) = shard {
        a.extend(["--shard", s]);
    }
    a.extend([
        "--set",
        "duration=0.05",
        "--set",
        "metrics.steady_from=0.04",
    ]);
    let o = run_in(d, &a);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn merge_follows_the_sweep_rule_and_never_replaces_a_sweep_or_its_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small_sweep(d, "s1", Some("1/2"));
    small_sweep(d, "s2", Some("2/2"));
    small_sweep(d, "victim", None);
    let before = std::fs::read(d.join("victim/results.csv")).unwrap();
    // the reproducer: a complete sweep replaced by a merge; sweep refuses the same
    let o = run_in(d, &["merge", "s1", "s2", "--out", "victim"]);
    assert_bad_input(&o, &["victim/results.csv exists", "choose another --out"]);
    assert_eq!(std::fs::read(d.join("victim/results.csv")).unwrap(), before);
    small_sweep_refused(d, "victim");
    // an input as the output, spelled another way
    let s1 = std::fs::read(d.join("s1/results.csv")).unwrap();
    let o = run_in(d, &["merge", "s1", "s2", "--out", "./s2/../s1"]);
    assert_bad_input(&o, &["is the input", "s1"]);
    assert_eq!(std::fs::read(d.join("s1/results.csv")).unwrap(), s1);
    // a FIFO, a planted lock link
    mkfifo(&d.join("fifo"));
    assert_bad_input(
        &run_in(d, &["merge", "s1", "s2", "--out", "fifo"]),
        &["a FIFO, not a directory"],
    );
    std::fs::create_dir(d.join("m")).unwrap();
    std::fs::write(d.join("victim.txt"), "precious").unwrap();
    std::os::unix::fs::symlink(d.join("victim.txt"), d.join("m/.lock")).unwrap();
    assert_bad_input(
        &run_in(d, &["merge", "s1", "s2", "--out", "m"]),
        &["m/.lock", "symbolic link"],
    );
    assert_eq!(
        std::fs::read_to_string(d.join("victim.txt")).unwrap(),
        "precious"
    );
    std::fs::remove_file(d.join("m/.lock")).unwrap();
    // dead temporaries and the maps of an earlier set go; the merge is complete
    let dead = dead_pid();
    std::fs::write(d.join(format!("m/.results.csv.tmp.{dead}")), "x").unwrap();
    std::fs::write(d.join("m/map-energy.svg"), "earlier").unwrap();
    let o = run_in(d, &["merge", "s1", "s2", "--out", "m"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        names(&d.join("m")),
        [".lock", "cells.csv", "manifest.json", "results.csv"]
    );
    assert_eq!(
        std::fs::read(d.join("m/cells.csv")).unwrap(),
        std::fs::read(d.join("victim/cells.csv")).unwrap()
    );
}

fn small_sweep_refused(d: &Path, out: &str) {
    let o = run_in(
        d,
        &[
            "sweep",
            "--param",
            "controller.beta1=0.6,0.7,0.8",
            "--seeds",
            "2",
            "--out",
            out,
            "--set",
            "duration=0.05",
            "--set",
            "metrics.steady_from=0.04",
        ],
    );
    assert_bad_input(&o, &["results.csv exists", "--resume"]);
}

#[test]
fn a_sweep_killed_before_its_first_row_leaves_temporaries_that_resume_removes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    small_sweep(d, "s", None);
    let dead = dead_pid();
    for t in [
        format!(".manifest.json.tmp.{dead}"),
        format!(".results.csv.tmp.{dead}"),
    ] {
        std::fs::write(d.join("s").join(t), "partial").unwrap();
    }
    let o = run_in(
        d,
        &[
            "sweep",
            "--param",
            "controller.beta1=0.6,0.7,0.8",
            "--seeds",
            "2",
            "--out",
            "s",
            "--resume",
            "--set",
            "duration=0.05",
            "--set",
            "metrics.steady_from=0.04",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        names(&d.join("s")),
        [".lock", "cells.csv", "manifest.json", "results.csv"]
    );
}
