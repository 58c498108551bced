//! `smcbench replay` and `smcbench identify` on logs, tested as a user runs them.

use crate::common::*;

fn json(o: &std::process::Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", stderr(o));
    serde_json::from_slice(&o.stdout).expect("one JSON object")
}

#[test]
fn a_run_exported_as_a_log_replays_to_its_own_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (c, out) in [("es-sosmc", "es"), ("tsm", "tsm")] {
        let run = json(&run_in(
            d,
            &[
                "run",
                "--controller",
                c,
                "--seed",
                "7",
                "--out",
                out,
                "--json",
            ],
        ));
        let trace = format!("{out}/trace.csv");
        // the measured position (trace.csv's x_meas, the default column): every metric of
        // the control and of the measured position equals the run's, bit for bit
        let r = json(&run_in(d, &["replay", &trace, "--json"]));
        let l = &r["logs"][0];
        assert_eq!(l["controller"], c, "inferred from the control levels");
        assert_eq!(l["controller_from"], "levels");
        for k in [
            "energy",
            "energy_total",
            "on_fraction",
            "commutations",
            "ss_rms_measured",
            "ss_max_measured",
            "samples",
            "duration",
        ] {
            assert_eq!(l[k], run[k], "{c} {k}");
        }
        // in a replay the position metrics are of the logged position
        assert_eq!(l["ss_rms"], run["ss_rms_measured"]);
        // the true position as the log's position: every position metric equals the run's
        let r = json(&run_in(
            d,
            &["replay", &trace, "--columns", "x=x", "--json"],
        ));
        let l = &r["logs"][0];
        for k in [
            "energy",
            "settling_time",
            "ss_rms",
            "ss_max",
            "final_error",
            "chatter_freq",
            "chatter_freq_hz",
            "chatter_amp",
            "chatter_at_edge",
        ] {
            assert_eq!(l[k], run[k], "{c} {k}");
        }
        // the total input u = u_sm + u_gr gives the same energy to rounding of u − u_gr
        let r = json(&run_in(
            d,
            &["replay", &trace, "--columns", "u=u", "--json"],
        ));
        let e = r["logs"][0]["energy"].as_f64().unwrap();
        assert!((e - run["energy"].as_f64().unwrap()).abs() < 1e-12);
        assert_eq!(r["logs"][0]["energy_total"], run["energy_total"]);
    }
    // two logs, TSM and ES-SOSMC: the findings; the report overlays experiment and simulation
    let o = run_in(
        d,
        &[
            "replay",
            "es/trace.csv",
            "tsm/trace.csv",
            "--out",
            "rep",
            "--seed",
            "7",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("findings from the logs"));
    let html = std::fs::read_to_string(d.join("rep/report.html")).unwrap();
    for f in [
        "log1-position",
        "log2-position",
        "log1-energy",
        "log2-control",
    ] {
        assert!(d.join(format!("rep/{f}.svg")).is_file(), "{f}");
        assert!(d.join(format!("rep/{f}.png")).is_file(), "{f}");
        assert!(html.contains(&format!("id=\"{f}\"")), "{f}");
    }
    assert!(
        html.contains("experiment: logged x") && html.contains("simulation: x of the scenario")
    );
    let rep: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("rep/replay.json")).unwrap()).unwrap();
    assert_eq!(rep["findings"].as_array().unwrap().len(), 5);
    // the same seed and scenario: the simulation beside each log is the run that made it
    for l in rep["logs"].as_array().unwrap() {
        assert_eq!(l["simulation_energy"], l["energy"]);
        let res = l["residual_rms"].as_f64().unwrap();
        assert!(res > 3e-5 && res < 6e-5, "the sensor noise alone: {res}");
    }
    // an explicit controller overrides the inference
    let r = json(&run_in(
        d,
        &["replay", "es/trace.csv", "--controllers", "tsm", "--json"],
    ));
    assert_eq!(r["logs"][0]["controller"], "tsm");
    assert_eq!(r["logs"][0]["controller_from"], "given");
}

#[test]
fn mapped_columns_and_scales_and_a_log_format_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut text = String::from("time_ms,pos_mm,u_V\n");
    for k in 0..8000 {
        let t = k as f64 * 0.1;
        let x = 15.0 * (1.0 - (-(k as f64) / 300.0).exp());
        let u = if k % 3 == 0 { 0.8 } else { -0.8 } + 1.61;
        text += &format!("{t},{x},{u}\n");
    }
    std::fs::write(d.join("rig.csv"), &text).unwrap();
    let a = json(&run_in(
        d,
        &[
            "replay",
            "rig.csv",
            "--columns",
            "t=time_ms,x=pos_mm,u=u_V",
            "--scale",
            "x=1e-3,t=1e-3",
            "--json",
        ],
    ));
    let l = &a["logs"][0];
    assert_eq!(l["rate"], 10_000.0);
    assert_eq!(l["samples"], 8000);
    assert_eq!(l["controller"], "tsm");
    assert_eq!(l["control_signal"], "u");
    let e = l["energy"].as_f64().unwrap();
    assert!((e - 0.8 * 0.8).abs() < 1e-9, "{e}");
    std::fs::write(
        d.join("fmt.toml"),
        "[log]\ncolumns = { t = \"time_ms\", x = \"pos_mm\", u = \"u_V\" }\nscale = { x = 1e-3, t = 1e-3 }\n",
    )
    .unwrap();
    let b = json(&run_in(
        d,
        &["replay", "rig.csv", "--log-format", "fmt.toml", "--json"],
    ));
    assert_eq!(a, b);
}

#[test]
fn every_malformed_log_is_a_one_line_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let h = "t,x_meas,u_sm\n";
    let cases: [(&str, String, &[&str], &[&str]); 12] = [
        (
            "empty.csv",
            String::new(),
            &[],
            &["empty.csv line 1", "empty file"],
        ),
        (
            "header.csv",
            h.into(),
            &[],
            &["header.csv line 2", "0 data rows"],
        ),
        (
            "nocol.csv",
            "t,pos,u_sm\n0,1,0\n1e-4,1,0\n".into(),
            &[],
            &["nocol.csv line 1 column x_meas", "no such column"],
        ),
        (
            "text.csv",
            format!("{h}0,1,0\n1e-4,one,0\n"),
            &[],
            &["text.csv line 3 column x_meas", "not a number"],
        ),
        (
            "nan.csv",
            format!("{h}0,1,0\n1e-4,1,NaN\n"),
            &[],
            &["nan.csv line 3 column u_sm", "not a finite number"],
        ),
        (
            "missing.csv",
            format!("{h}0,1,0\n1e-4,,0\n"),
            &[],
            &["missing.csv line 3 column x_meas", "missing value"],
        ),
        (
            "ragged.csv",
            format!("{h}0,1,0\n1e-4,1\n"),
            &[],
            &["ragged.csv line 3", "2 fields, the header has 3"],
        ),
        (
            "back.csv",
            format!("{h}0,1,0\n2e-4,1,0\n1e-4,1,0\n"),
            &[],
            &["back.csv line 4 column t", "time does not increase"],
        ),
        (
            "gap.csv",
            format!("{h}0,1,0\n1e-4,1,0\n2e-4,1,0\n5e-4,1,0\n6e-4,1,0\n"),
            &[],
            &["gap.csv line 5 column t", "irregular rate"],
        ),
        (
            "ok.csv",
            format!("{h}0,1,0\n1e-4,1,0\n"),
            &["--columns", "t"],
            &["'t' for '--columns <MAP>'", "'t' is not KEY=VALUE"],
        ),
        (
            "ok2.csv",
            format!("{h}0,1,0\n1e-4,1,0\n"),
            &["--scale", "x=abc"],
            &["'x=abc' for '--scale <MAP>'", "x=abc: not a number"],
        ),
        (
            "ok3.csv",
            format!("{h}0,1,0\n1e-4,1,0\n"),
            &["--scale", "x=0"],
            &["--scale", "x = 0", "non-zero"],
        ),
    ];
    for (name, text, extra, needles) in cases {
        std::fs::write(d.join(name), text).unwrap();
        for cmd in ["replay", "identify"] {
            let mut args = vec![cmd, name];
            if cmd == "identify" {
                args.extend(["--mass", "0.538"]);
            }
            args.extend(extra);
            assert_bad_input(&run_in(d, &args), needles);
        }
    }
    // a mapped column that is not in the header
    assert_bad_input(
        &run_in(d, &["replay", "ok.csv", "--columns", "x=pos_mm"]),
        &["ok.csv line 1 column pos_mm", "no such column for x"],
    );
    assert_bad_input(
        &run_in(d, &["replay", "ok.csv", "--columns", "u=a,u_sm=b"]),
        &["both u= and u_sm="],
    );
    assert_bad_input(
        &run_in(d, &["replay", "ok.csv", "--columns", "y=a"]),
        &["unknown signal 'y'"],
    );
    assert_bad_input(
        &run_in(d, &["replay", "ok.csv", "ok2.csv", "--controllers", "tsm"]),
        &["--controllers: 1 given for 2 logs"],
    );
    std::fs::write(d.join("bad.toml"), "[log]\ncolumns = { q = \"a\" }\n").unwrap();
    assert_bad_input(
        &run_in(d, &["replay", "ok.csv", "--log-format", "bad.toml"]),
        &["bad.toml", "unknown signal 'q'"],
    );
    assert_bad_input(&run_in(d, &["replay", "absent.csv"]), &["absent.csv"]);
    // a log too short for the scenario's steady-state window
    assert_bad_input(
        &run_in(d, &["replay", "ok.csv"]),
        &[
            "ok.csv (2 samples at 10000 Hz): the scenario does not fit",
            "steady_from",
        ],
    );
}

/// A rig with another gain and gravity residual than the default scenario: a TSM run's
/// trace in `d/rig/trace.csv`.
fn rig_trace(d: &std::path::Path) {
    rig_trace_with(d, &[]);
}

/// [`rig_trace`] with more `--set KEY=VALUE` overrides.
fn rig_trace_with(d: &std::path::Path, sets: &[&str]) {
    let mut a = vec!["run", "--controller", "tsm", "--set", "plant.gain=3.0"];
    for s in sets {
        a.extend(["--set", s]);
    }
    a.extend(["--seed", "5", "--out", "rig"]);
    let o = run_in(d, &a);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn identify_writes_a_scenario_that_compare_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    rig_trace(d);
    let o = run_in(
        d,
        &[
            "identify",
            "rig/trace.csv",
            "--mass",
            "0.538",
            "--fix",
            "lag,coulomb,viscous,cogging",
            "--out",
            "id",
            "--json",
        ],
    );
    let id = json(&o);
    let p = id["parameters"].as_array().unwrap();
    let k = p[0]["value"].as_f64().unwrap();
    assert!((k / 3.0 - 1.0).abs() < 0.03, "K = {k}");
    let r = p[2]["value"].as_f64().unwrap();
    assert!((r - (3.0 * 1.61 - 5.27)).abs() < 0.05, "r = {r}");
    assert_eq!(p[1]["fixed"], true);
    let [lo, hi] = [0, 1].map(|i| p[0]["ci99"][i].as_f64().unwrap());
    assert!(lo < k && k < hi);
    for f in [
        "identified.toml",
        "identified.json",
        "report.html",
        "fit1-position.svg",
        "fit-residual-spectrum.png",
        "fit-residual-histogram.svg",
    ] {
        assert!(d.join("id").join(f).is_file(), "{f}");
    }
    let html = std::fs::read_to_string(d.join("id/report.html")).unwrap();
    assert!(html.contains("99 % interval") && html.contains("id=\"fit1-position\""));
    // the identified scenario is complete: the simulator runs it
    let o = run_in(d, &["run", "--scenario", "id/identified.toml", "--json"]);
    let run = json(&o);
    assert_eq!(run["scenario"]["plant"]["gain"].as_f64(), Some(k));
}

/// Issue 24: identify names the feed-forward that cancels the identified gravity residual
/// (terminal, JSON, a comment in identified.toml); `--retune-feedforward` writes it, so the
/// retuned scenario has no residual; with the residual held there is nothing to cancel (exit 3,
/// no identified.toml).
#[test]
fn identify_reports_and_retunes_the_cancelling_feedforward() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    rig_trace(d);
    let base = [
        "identify",
        "rig/trace.csv",
        "--mass",
        "0.538",
        "--fix",
        "lag,coulomb,viscous,cogging",
    ];
    let with = |extra: &[&str]| {
        let mut a = base.to_vec();
        a.extend_from_slice(extra);
        run_in(d, &a)
    };
    let toml_of = |dir: &str| {
        let text = std::fs::read_to_string(d.join(dir).join("identified.toml")).unwrap();
        let v: toml::Value = text.parse().unwrap();
        let plant = v["plant"].clone();
        let f = |k: &str| plant[k].as_float().unwrap();
        (text, f("gain"), f("gravity"), f("gravity_compensation"))
    };

    let o = with(&["--out", "kept"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("feed-forward: u_gr = 1.610 V leaves a gravity residual"),
        "{out}"
    );
    assert!(out.contains("--retune-feedforward"), "{out}");
    let (text, k, g, u_gr) = toml_of("kept");
    // kept as the rig had it, the cancelling value named in a comment
    assert_eq!(u_gr, 1.61);
    let residual = k * u_gr - g;
    assert!(
        (residual - (3.0 * 1.61 - 5.27)).abs() < 0.05,
        "r = {residual}"
    );
    let comment = text
        .lines()
        .find(|l| l.contains("(G/K) cancels it"))
        .unwrap();
    assert!(comment.starts_with('#'), "{comment}");
    assert!(comment.contains(&format!("{:.3}", g / k)), "{comment}");

    let o = with(&["--out", "retuned", "--retune-feedforward", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let ff = json(&o)["feedforward"].clone();
    assert_eq!(ff["current"].as_f64(), Some(1.61));
    let (text, k2, g2, u_gr2) = toml_of("retuned");
    assert_eq!((k2, g2), (k, g), "the retune changes the feed-forward only");
    assert_eq!(ff["cancelling"].as_f64(), Some(u_gr2));
    assert!(
        (k2 * u_gr2 - g2).abs() < 1e-12,
        "residual left: {}",
        k2 * u_gr2 - g2
    );
    assert!(text.contains("retuned, as asked, from 1.610 V"), "{text}");
    // the benchmark on the rig as identified: the kept residual leaves ES-SOSMC resting
    // outside the band (finding 1 fails); cancelled, every finding holds
    let holds = |dir: &str| {
        let o = run_in(
            d,
            &[
                "compare",
                "--scenario",
                &format!("{dir}/identified.toml"),
                "--no-robustness",
                "--json",
                "--out",
                &format!("{dir}-compare"),
            ],
        );
        let c = json(&o);
        assert_eq!(
            c["scenario"]["plant"]["gravity_compensation"].as_f64(),
            Some(if dir == "kept" { u_gr } else { u_gr2 })
        );
        let f = c["findings"].as_array().unwrap().clone();
        f.iter()
            .map(|f| f["status"].as_str().unwrap().to_string())
            .collect::<Vec<_>>()
    };
    assert_ne!(holds("kept")[0], "holds");
    assert_eq!(holds("retuned"), vec!["holds"; 5]);

    // a held residual says nothing: no feed-forward, and the retune is refused
    let mut a = base.to_vec();
    a[5] = "lag,coulomb,viscous,cogging,gravity_residual";
    a.extend_from_slice(&["--out", "held", "--json"]);
    let o = run_in(d, &a);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(json(&o)["feedforward"].is_null());
    a.pop();
    a.push("--retune-feedforward");
    let o = run_in(d, &a);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("the gravity residual is held") && e.contains("--retune-feedforward"),
        "{e}"
    );
    assert!(!d.join("held/identified.toml").exists());
}

#[test]
fn identify_searches_the_cogging_period() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    rig_trace(d);
    // the cogging period searched (gain and gravity residual free, the rest held)
    let o = run_in(
        d,
        &[
            "identify",
            "rig/trace.csv",
            "--mass",
            "0.538",
            "--fix",
            "lag,coulomb,viscous",
            "--cogging-period-search",
            "0.006:0.014:3",
            "--out",
            "id2",
            "--json",
        ],
    );
    let id2 = json(&o);
    assert_eq!(id2["cogging_period_search"].as_array().unwrap().len(), 3);
    assert_eq!(
        id2["cogging_period"], 0.01,
        "the true period has the smallest residual"
    );
}

#[test]
fn bad_identify_input_is_a_one_line_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    rig_trace(d);
    assert_bad_input(
        &run_in(
            d,
            &[
                "identify",
                "rig/trace.csv",
                "--mass",
                "0.5",
                "--cogging-period-search",
                "0.01:0.005:3",
                "--out",
                "x",
            ],
        ),
        &[
            "invalid value '0.01:0.005:3' for '--cogging-period-search <MIN:MAX:N>'",
            "expected MIN:MAX:N",
        ],
    );
    // bad identify input
    assert_bad_input(
        &run_in(
            d,
            &["identify", "rig/trace.csv", "--mass", "0", "--out", "x"],
        ),
        &["mass = 0 is out of range"],
    );
    assert_bad_input(
        &run_in(
            d,
            &[
                "identify",
                "rig/trace.csv",
                "--mass",
                "0.5",
                "--fix",
                "mass",
                "--out",
                "x",
            ],
        ),
        &[
            "'mass' for '--fix <NAME>'",
            "not a parameter (allowed: gain, lag",
        ],
    );
}

/// Issue 22 classes 2 and 5 as a user meets them: a fit from a steady state alone exits 3
/// without identified.toml (and removes a stale one), names the undetermined parameters and
/// keeps the report; `--allow-undetermined` writes it with the caveat in the file; a tiny
/// `--window` is a one-line exit 2; a glitch sample in a replayed log is warned about on
/// stderr and in the JSON, and the log stays TSM.
#[test]
fn undetermined_fits_exit_3_and_misfit_logs_are_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rig = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/rig");
    let text = std::fs::read_to_string(rig.join("rig-tsm.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // the header and rows 6001 on: the steady state only
    let cut = format!("{}\n{}\n", lines[0], lines[6001..].join("\n"));
    std::fs::write(d.join("steady.csv"), cut).unwrap();
    let fmt = rig.join("log-format.toml");
    let fmt = fmt.to_str().unwrap();
    std::fs::create_dir(d.join("id")).unwrap();
    std::fs::write(d.join("id/identified.toml"), "# stale\n").unwrap();
    let args = [
        "identify",
        "steady.csv",
        "--log-format",
        fmt,
        "--mass",
        "0.538",
        "--fix",
        "lag,coulomb,viscous,cogging",
        "--out",
        "id",
    ];
    let o = run_in(d, &args);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("not determined by the data: gain, gravity_residual")
            && e.contains("--allow-undetermined"),
        "{e}"
    );
    assert!(stdout(&o).contains("no transient"), "{}", stdout(&o));
    assert!(
        !d.join("id/identified.toml").exists(),
        "a stale scenario left"
    );
    assert!(d.join("id/identified.json").is_file());
    let html = std::fs::read_to_string(d.join("id/report.html")).unwrap();
    assert!(
        html.contains("id=\"undetermined\"") && html.contains("gain, gravity_residual"),
        "the report names them"
    );
    let id: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("id/identified.json")).unwrap()).unwrap();
    assert_eq!(id["transient"], false);
    assert_eq!(
        id["undetermined"],
        serde_json::json!(["gain", "gravity_residual"])
    );
    let mut allow = args.to_vec();
    allow.push("--allow-undetermined");
    let o = run_in(d, &allow);
    assert!(o.status.success(), "{}", stderr(&o));
    let toml = std::fs::read_to_string(d.join("id/identified.toml")).unwrap();
    assert!(
        toml.contains("# WARNING: not determined by the data (written anyway, as asked): gain, gravity_residual"),
        "{toml}"
    );
    // a window of 1 ms is 10 samples
    assert_bad_input(
        &run_in(
            d,
            &[
                "identify",
                "steady.csv",
                "--log-format",
                fmt,
                "--mass",
                "0.538",
                "--window",
                "0.001",
                "--out",
                "x",
            ],
        ),
        &[
            "--window 0.001 s",
            "at least 50 samples",
            "--window >= 0.005 s",
        ],
    );
    // one glitch sample: still TSM, warned about
    let glitched: Vec<String> = lines
        .iter()
        .enumerate()
        .map(|(i, l)| {
            if i == 5001 {
                let f: Vec<&str> = l.split(',').collect();
                format!("{},{},12", f[0], f[1])
            } else {
                l.to_string()
            }
        })
        .collect();
    std::fs::write(d.join("glitch.csv"), glitched.join("\n") + "\n").unwrap();
    let o = run_in(d, &["replay", "glitch.csv", "--log-format", fmt, "--json"]);
    let r = json(&o);
    assert_eq!(r["logs"][0]["controller"], "tsm");
    assert_eq!(r["logs"][0]["warnings"][0]["kind"], "input_range");
    let e = stderr(&o);
    assert!(
        e.contains("smcbench: warning: glitch.csv: |u| is far outside"),
        "{e}"
    );
}

/// Issue 28: `--delay-search MAX` fits the measurement delay (a quieter sensor than the
/// paper's, where 0.2 ms shows); it lands in identified.toml, the text names the profile,
/// and the delay is held (`--fix delay`) or searched, not both.
#[test]
fn identify_searches_the_measurement_delay() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    rig_trace_with(d, &["sensor.delay=2", "sensor.noise_std=2e-6"]);
    let quick = [
        "identify",
        "rig/trace.csv",
        "--mass",
        "0.538",
        "--fix",
        "lag,coulomb,viscous,cogging",
        "--set",
        "sensor.noise_std=2e-6",
    ];
    let mut a = quick.to_vec();
    a.extend(["--delay-search", "4", "--out", "id"]);
    let o = run_in(d, &a);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("measurement delay searched: 2 samples has the smallest residual"),
        "{}",
        stdout(&o)
    );
    let toml = std::fs::read_to_string(d.join("id/identified.toml")).unwrap();
    let v: toml::Value = toml.parse().unwrap();
    assert_eq!(v["sensor"]["delay"].as_integer(), Some(2));
    let id: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("id/identified.json")).unwrap())
            .unwrap();
    assert_eq!(id["delay"], 2);
    assert_eq!(id["delay_search"].as_array().unwrap().len(), 5);
    for (bad, says) in [
        (&["--delay-search", "51"][..], "51 is not in 0..=50"),
        (
            &["--delay-search", "2", "--fix", "delay"][..],
            "hold the delay or search it",
        ),
    ] {
        let mut a = quick.to_vec();
        a.extend(["--out", "id2"]);
        a.extend(bad);
        let o = run_in(d, &a);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{bad:?}: {}", stderr(&o));
    }
}
