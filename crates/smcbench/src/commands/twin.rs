//! `smcbench twin`: the digital twin of a rig for the real-time runner (`smcbench-rt
//! --twin`): the scenario's plant, sensor and noise on a Unix socket, for one run
//! ([`smcbench_rt::twin::serve`]); afterwards, its record of what it received.

use std::os::unix::fs::FileTypeExt;
use std::os::unix::net::UnixListener;

use smcbench_analysis::fmt::num;
use smcbench_analysis::output::write_atomic;

use crate::cli::TwinArgs;
use crate::error::{CliError, Result};

/// Runs the command.
pub fn run(a: TwinArgs) -> Result<()> {
    let s = super::run::run_scenario(&a.scenario, None)?;
    smcbench_sim::plants::require_voice_coil(&s, "the twin")?;
    if s.samples() > smcbench_rt::MAX_PERIODS {
        return Err(CliError::bad(format!(
            "duration = {} s: {} periods at {} Hz, more than the {} a real-time run logs",
            s.duration,
            s.samples(),
            s.sensor.rate,
            smcbench_rt::MAX_PERIODS
        )));
    }
    if let Some(record) = &a.record {
        // refused before the run, not after it: an input or a directory
        smcbench_analysis::output::claim_file(
            record,
            &a.scenario
                .scenario
                .iter()
                .map(|p| p.as_path())
                .collect::<Vec<_>>(),
        )?;
    }
    match std::fs::symlink_metadata(&a.socket) {
        Ok(m) if m.file_type().is_socket() => std::fs::remove_file(&a.socket)
            .map_err(|e| CliError::fail(format!("--socket {}: {e}", a.socket.display())))?,
        Ok(_) => {
            return Err(CliError::bad(format!(
            "--socket {}: exists and is not a socket (refused: it is not the twin's to replace)",
            a.socket.display()
        )))
        }
        Err(_) => {}
    }
    if let Some(parent) = a.socket.parent().filter(|p| !p.as_os_str().is_empty()) {
        smcbench_analysis::output::ensure_dir(parent)?;
    }
    let listener = UnixListener::bind(&a.socket)
        .map_err(|e| CliError::bad(format!("--socket {}: {e}", a.socket.display())))?;
    if !a.json {
        super::print_err(&format!(
            "smcbench twin: \"{}\", seed {}, {} periods at {} Hz: waiting for a runner on {}",
            s.name,
            s.seed,
            s.samples(),
            s.sensor.rate,
            a.socket.display()
        ));
    }
    let served = smcbench_rt::twin::serve(&listener, &s, s.seed, a.fault);
    let _ = std::fs::remove_file(&a.socket);
    let rec = served.map_err(|e| CliError::fail(format!("twin: the link failed: {e}")))?;
    let json = serde_json::to_vec_pretty(&rec).map_err(|e| CliError::fail(e.to_string()))?;
    if let Some(path) = &a.record {
        write_atomic(path, &json)?;
    }
    if a.json {
        super::print_json(&rec)?;
    } else {
        super::print_out(&format!(
            "twin: {} periods received ({}), energy E = {} V s, {} commutations{}\n",
            rec.periods,
            if rec.stopped_cleanly {
                "the runner stopped with the output at zero"
            } else {
                "the runner closed the link without the stop frame"
            },
            num(rec.energy),
            rec.commutations,
            match &a.record {
                Some(p) => format!("; wrote {}", p.display()),
                None => String::new(),
            }
        ))?;
    }
    Ok(())
}
