//! `smcbench compare`: files, figures, report and the golden summary of the default run.

use std::path::Path;

use crate::common::*;

const FIGURES: [&str; 4] = ["position", "energy", "control", "phase"];

fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

#[test]
fn compare_writes_every_file_figure_and_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(dir.path(), &["compare", "--out", "out"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("out");
    let text = stdout(&o);
    for id in 1..=5 {
        assert!(text.contains(&format!("  {id}. ")), "finding {id} printed");
    }
    for f in [
        "summary.json",
        "trace-tsm.csv",
        "trace-es-sosmc.csv",
        "report.html",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    for name in FIGURES {
        assert!(out.join(format!("{name}.svg")).is_file());
        let (w, h, px) = decode_png(&out.join(format!("{name}.png")));
        assert!(w >= 800 && h >= 400, "{name}: {w}x{h}");
        // not blank: a real share of non-white pixels and more than a handful of colours
        let non_white = px.chunks(3).filter(|p| p.iter().any(|&c| c < 200)).count();
        let share = non_white as f64 / (w * h) as f64;
        assert!(share > 0.01, "{name}: only {share} non-white");
        let mut colors: Vec<[u8; 3]> = px.chunks(3).map(|p| [p[0], p[1], p[2]]).collect();
        colors.sort();
        colors.dedup();
        assert!(colors.len() > 20, "{name}: {} colours", colors.len());
    }
    assert_eq!(
        std::fs::read_dir(&out)
            .unwrap()
            .filter(|e| e
                .as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with('.'))
            .count(),
        0,
        "no temporary files"
    );
    // the report: every figure inline, the findings table with five rows, no external resources
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let doc = scraper::Html::parse_document(&html);
    for name in FIGURES {
        let sel = scraper::Selector::parse(&format!("figure#fig-{name} svg")).unwrap();
        assert_eq!(doc.select(&sel).count(), 1, "figure {name} inline");
    }
    let rows = scraper::Selector::parse("table#findings tbody tr").unwrap();
    assert_eq!(doc.select(&rows).count(), 5);
    let robust = scraper::Selector::parse("table#robustness tbody tr").unwrap();
    assert_eq!(doc.select(&robust).count(), 4, "default + three variants");
    for tag in ["script[src]", "link[href]", "img[src]"] {
        assert_eq!(
            doc.select(&scraper::Selector::parse(tag).unwrap()).count(),
            0,
            "{tag}"
        );
    }
    // summary.json: findings as {id, title, holds, share, values}
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let f = v["findings"].as_array().unwrap();
    assert_eq!(f.len(), 5);
    for x in f {
        for k in ["id", "title", "holds", "share", "values"] {
            assert!(x.get(k).is_some(), "{k}");
        }
    }
    assert_eq!(v["seed"], 1);
}

#[test]
fn seeds_give_shares_and_statistics_in_json() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &[
            "compare",
            "--seeds",
            "4",
            "--json",
            "--no-robustness",
            "--out",
            "o",
            "--set",
            "duration=0.5",
            "--set",
            "metrics.steady_from=0.4",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["seeds"].as_array().unwrap().len(), 4);
    for f in v["findings"].as_array().unwrap() {
        let share = f["share"].as_f64().unwrap();
        assert!((share * 4.0).fract() == 0.0 && (0.0..=1.0).contains(&share));
    }
    let e = &v["statistics"]["es-sosmc"]["energy"];
    assert_eq!(e["n"], 4);
    assert!(e["ci95_lo"].as_f64().unwrap() <= e["mean"].as_f64().unwrap());
    assert!(e["min"].as_f64().unwrap() <= e["max"].as_f64().unwrap());
}

/// The default comparison, seed 1, pinned: a changed number must be a reviewed change.
/// Regenerate with `SMCBENCH_UPDATE_GOLDEN=1 cargo test -p smcbench --test compare golden`.
#[test]
fn golden_default_comparison_seed_1() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &["compare", "--json", "--no-robustness", "--out", "o"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let keys = [
        "energy",
        "energy_total",
        "on_fraction",
        "commutations",
        "settling_time",
        "ss_rms",
        "ss_max",
        "ss_rms_measured",
        "final_error",
        "chatter_freq",
        "chatter_amp",
        "disturbance_bound",
        "sigma_m_updates",
    ];
    let mut pinned = serde_json::Map::new();
    for c in ["tsm", "es-sosmc"] {
        let mut m = serde_json::Map::new();
        for k in keys {
            m.insert(k.into(), v["runs"][c][k].clone());
        }
        pinned.insert(c.into(), m.into());
    }
    let holds: Vec<serde_json::Value> = v["findings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["holds"].clone())
        .collect();
    pinned.insert("findings_hold".into(), holds.into());
    let got = serde_json::Value::Object(pinned);
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/golden-compare-seed1.json");
    if std::env::var_os("SMCBENCH_UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, serde_json::to_string_pretty(&got).unwrap() + "\n").unwrap();
    }
    let want: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("golden file")).unwrap();
    // Runs are bit-for-bit reproducible (named PRNG, pure-Rust libm), so the comparison is
    // exact up to the decimal round trip of JSON (shortest representation: exact).
    assert_eq!(got, want, "golden summary changed: review, then regenerate");
}

#[test]
fn six_controllers_side_by_side() {
    let dir = tempfile::tempdir().unwrap();
    let all = "tsm,es-sosmc,twisting,super-twisting,smc1,pd";
    let o = run_in(
        dir.path(),
        &[
            "compare",
            "--controllers",
            all,
            "--seeds",
            "2",
            "--no-robustness",
            "--out",
            "o",
            "--set",
            "duration=0.5",
            "--set",
            "metrics.steady_from=0.4",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let names: Vec<&str> = all.split(',').collect();
    let header = stdout(&o)
        .lines()
        .find(|l| l.starts_with("metric (seed"))
        .unwrap()
        .to_string();
    for n in &names {
        assert!(header.contains(n), "{n} in the metrics table: {header}");
    }
    let html = std::fs::read_to_string(dir.path().join("o/report.html")).unwrap();
    let doc = scraper::Html::parse_document(&html);
    let th = scraper::Selector::parse("table#metrics thead th").unwrap();
    let cols: Vec<String> = doc.select(&th).map(|e| e.text().collect()).collect();
    assert_eq!(
        &cols[2..],
        &names.iter().map(|s| s.to_string()).collect::<Vec<_>>()[..]
    );
    for n in &names {
        assert!(
            dir.path().join(format!("o/trace-{n}.csv")).is_file(),
            "trace of {n}"
        );
    }
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("o/summary.json")).unwrap()).unwrap();
    for n in &names {
        // the energy metric is ∫|u_sm| dt for every controller: at most U·T
        let e = v["runs"][n]["energy"].as_f64().unwrap();
        assert!(e > 0.0 && e <= 0.8 * 0.5 + 1e-12, "{n}: {e}");
    }
    assert_eq!(v["findings"].as_array().unwrap().len(), 5);
    // without the paper's pair there are no findings, and the command says so
    let o = run_in(
        dir.path(),
        &[
            "compare",
            "--controllers",
            "pd,smc1",
            "--no-robustness",
            "--out",
            "p",
            "--set",
            "duration=0.2",
            "--set",
            "metrics.steady_from=0.1",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("findings: not evaluated"));
    assert_bad_input(
        &run_in(dir.path(), &["compare", "--controllers", "tsm,pid"]),
        &["pid"],
    );
    assert_bad_input(
        &run_in(dir.path(), &["compare", "--controllers", "tsm,tsm"]),
        &["twice"],
    );
}

/// The benchmark on another plant kind: the report names the plant and gives its numbers in
/// its units (rad, N·m), the figures' axes too, and the five findings are evaluated.
#[test]
fn compare_on_a_dc_motor_reports_in_its_units() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_in(
        dir.path(),
        &["compare", "--set", "plant.kind=dc-motor", "--out", "out"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.path().join("out");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains(" · plant <b>dc-motor</b>"));
    assert!(
        html.contains("<td>ss_rms</td><td>rad</td>"),
        "metric units in rad"
    );
    assert!(html.contains("dc_motor.inertia</td><td class=\"num\">0.5</td><td>kg·m²</td>"));
    assert!(html.contains("reference</td><td class=\"num\">0.015</td><td>rad</td>"));
    // the voice coil's keys keep their own units
    assert!(html.contains("plant.mass</td><td class=\"num\">0.538</td><td>kg</td>"));
    let svg = std::fs::read_to_string(out.join("position.svg")).unwrap();
    assert!(svg.contains("position x [mrad]") && svg.contains("µrad"));
    assert!(!svg.contains("[mm]"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let statuses: Vec<&str> = summary["findings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["status"].as_str().unwrap())
        .collect();
    assert_eq!(statuses, ["holds"; 5]);
    assert_eq!(summary["scenario"]["plant"]["kind"], "dc-motor");
    // the voice coil's report keeps its units and says nothing of a plant
    let o = run_in(dir.path(), &["compare", "--no-robustness", "--out", "vc"]);
    assert!(o.status.success());
    let html = std::fs::read_to_string(dir.path().join("vc/report.html")).unwrap();
    assert!(!html.contains("plant <b>") && html.contains("<td>ss_rms</td><td>m</td>"));
}
