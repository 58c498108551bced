//! `smcbench replay`: measured logs through the library's [`replay()`]; this module parses the
//! flags, prints the table and writes the files.

use smcbench_analysis::fmt::opt;
use smcbench_analysis::output::write_atomic;
use smcbench_analysis::rig::{replay, Replay};

use crate::cli::ReplayArgs;
use crate::error::{CliError, Result};
use crate::table::{fill, finding, words, Table};

/// The rows of the table: (name, unit, value per log).
type Getter = fn(&smcbench_analysis::rig::ReplaySummary) -> Option<f64>;

const ROWS: [(&str, &str, Getter); 14] = [
    ("rate", "Hz", |s| Some(s.rate)),
    ("samples", "-", |s| Some(s.samples as f64)),
    ("energy", "V s", |s| Some(s.energy)),
    ("energy_total", "V s", |s| Some(s.energy_total)),
    ("on_fraction", "-", |s| Some(s.on_fraction)),
    ("commutations", "-", |s| Some(s.commutations as f64)),
    ("settling_time", "s", |s| s.settling_time),
    ("ss_rms", "m", |s| s.ss_rms),
    ("ss_max", "m", |s| s.ss_max),
    ("final_error", "m", |s| s.final_error),
    ("chatter_freq", "rad/s", |s| s.chatter_freq),
    ("chatter_amp", "m", |s| s.chatter_amp),
    ("simulation_energy", "V s", |s| Some(s.simulation_energy)),
    ("residual_rms", "m", |s| Some(s.residual_rms)),
];

/// The terminal report, `width` columns wide.
pub fn render(r: &Replay, width: usize) -> String {
    let mut out = format!(
        "smcbench {} replay: {} log{} (position metrics of the logged position)\n\n",
        env!("CARGO_PKG_VERSION"),
        r.logs.len(),
        if r.logs.len() == 1 { "" } else { "s" }
    );
    let names: Vec<String> = r
        .logs
        .iter()
        .enumerate()
        .map(|(i, l)| format!("{}: {}", i + 1, l.summary.controller))
        .collect();
    let mut header = vec!["metric".to_string(), "unit".into()];
    header.extend(names);
    let hdr: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut right = vec![false, false];
    right.extend(r.logs.iter().map(|_| true));
    let mut t = Table::new(&hdr, &right).labels(2);
    for (name, unit, get) in ROWS {
        let mut row = vec![name.to_string(), unit.to_string()];
        for l in &r.logs {
            let v = get(&l.summary);
            row.push(match v {
                Some(x) if name == "samples" || name == "commutations" => format!("{x}"),
                _ => opt(v),
            });
        }
        t.row(row);
    }
    out.push_str(&t.render(width));
    for (i, l) in r.logs.iter().enumerate() {
        let line = format!(
            "{}: {} ({} from {}; control column {})",
            i + 1,
            l.summary.log,
            l.summary.controller,
            if l.summary.controller_from == "given" {
                "--controllers"
            } else {
                "its control levels"
            },
            l.log.format.control.1
        );
        let w = words(&line);
        out.push_str(&fill(w.iter().map(String::as_str), "", "   ", width));
    }
    let warnings: Vec<_> = r.warnings().collect();
    if !warnings.is_empty() {
        out.push('\n');
        for w in warnings {
            let line = format!("WARNING: {w}");
            let ws = words(&line);
            out.push_str(&fill(ws.iter().map(String::as_str), "", "  ", width));
        }
    }
    match &r.findings {
        None => out.push_str(
            "\nfindings: not evaluated (they need exactly one tsm log and one es-sosmc log)\n",
        ),
        Some(fs) => {
            out.push_str("\nfindings from the logs (logged position in place of the true one)\n");
            for f in fs {
                out.push_str(&finding(f, false, width));
            }
        }
    }
    out
}

/// The files `replay --out` writes (three figures per log).
pub const FILES: &[&str] = &[
    "replay.json",
    "report.html",
    "log*-position.svg",
    "log*-position.png",
    "log*-energy.svg",
    "log*-energy.png",
    "log*-control.svg",
    "log*-control.png",
];

/// Runs the command.
pub fn run(a: ReplayArgs) -> Result<()> {
    let out = match &a.out {
        Some(dir) => Some(super::output_dir(
            dir,
            FILES,
            a.logs
                .iter()
                .chain(&a.format.log_format)
                .chain(&a.scenario.scenario),
        )?),
        None => None,
    };
    let format = super::log_format(&a.format)?;
    let logs = super::read_logs(&a.logs, &format)?;
    let scenario = super::load_scenario(&a.scenario)?;
    if !a.controllers.is_empty() && a.controllers.len() != logs.len() {
        return Err(CliError::bad(format!(
            "--controllers: {} given for {} logs; name one controller per log, in order",
            a.controllers.len(),
            logs.len()
        )));
    }
    let kinds: Vec<_> = a.controllers.iter().map(|c| Some(c.0)).collect();
    let r = replay(logs, &scenario, &kinds)?;
    for w in r.warnings() {
        super::print_err(&format!("smcbench: warning: {w}"));
    }
    if let Some(out) = out {
        let dir = out.path();
        let json =
            serde_json::to_vec_pretty(&r.json()).map_err(|e| CliError::fail(e.to_string()))?;
        write_atomic(&dir.join("replay.json"), &json)?;
        smcbench_report::rig::write_replay(dir, &r)?;
        super::finish_output(out)?;
    }
    if a.json {
        super::print_json(&r.json())
    } else {
        let mut text = render(&r, crate::table::width());
        if let Some(dir) = &a.out {
            text += &format!(
                "wrote {0}/replay.json, the figures and {0}/report.html\n",
                dir.display()
            );
        }
        super::print_out(&text)
    }
}
