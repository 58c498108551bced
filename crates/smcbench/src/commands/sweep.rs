//! `smcbench sweep` and `smcbench merge`: grids over scenario keys × seeds at scale, through
//! the library's [`run_sweep_in`] and [`merge_into`]; the heat maps come from `smcbench-report`.

use smcbench_analysis::sweep::{merge_into, run_sweep_in, sweep_output, SweepDef, SweepOptions};

use crate::cli::{MergeArgs, SweepArgs};
use crate::error::{CliError, Result};
use crate::table::count;

/// Runs the command.
pub fn run(a: SweepArgs) -> Result<()> {
    let mut out = sweep_output(&a.out, &a.scenario.scenario)?;
    // a manifest.json as --scenario reruns its grid and seed count; --param and --seeds
    // given explicitly replace them
    let inv = super::load_invocation(&a.scenario)?;
    let recorded = inv.sweep.map(|(def, _)| def);
    let params = if a.params.is_empty() {
        match &recorded {
            Some(def) => def.params.clone(),
            None => {
                return Err(CliError::bad(
                    "--param: name at least one swept key (key=start:stop:n or key=v1,v2,...), or give a sweep's manifest.json as --scenario",
                ))
            }
        }
    } else {
        a.params
    };
    let seeds = a.seeds.or(recorded.map(|d| d.seeds)).unwrap_or(1);
    let def = SweepDef::new(&inv.scenario, params, seeds)?;
    let bar = super::progress_bar("sweep [{bar:40}] {pos}/{len} runs, {rate}, eta {eta}");
    let drive = super::drive(&bar);
    let report = run_sweep_in(
        &def,
        &mut out,
        &SweepOptions {
            shard: a.shard,
            resume: a.resume,
            threads: a.threads,
            custom: None,
            plant: None,
            progress: Some(&drive),
        },
    )?;
    bar.finish_and_clear();
    if report.manifest.shard.is_none() {
        smcbench_report::write_sweep_maps(&a.out, &def, &report.cells)?;
    }
    super::finish_output(out)?;
    let m = &report.manifest;
    // honest throughput: only simulated runs count; runs refused by validation are listed
    // apart
    let simulated = report.ran - report.refused;
    let mut text = format!(
        "smcbench sweep: {} x {} = {}{}; {} simulated now in {:.2} s ({} runs/s on {}){}, {} already done\n",
        count(m.cells, "cell", "cells"),
        count(def.seeds, "seed", "seeds"),
        count(m.items_total, "run", "runs"),
        m.shard
            .map(|s| format!(" (shard {s}: {})", count(m.items, "run", "runs")))
            .unwrap_or_default(),
        count(simulated, "run", "runs"),
        report.seconds,
        (simulated as f64 / report.seconds.max(1e-9)).round(),
        count(report.threads as u64, "thread", "threads"),
        if report.refused > 0 {
            format!(", {} refused by validation", count(report.refused, "run", "runs"))
        } else {
            String::new()
        },
        if report.already == 1 {
            "1 was".to_string()
        } else {
            format!("{} were", report.already)
        }
    );
    text += &format!(
        "wrote {0}/results.csv, {0}/cells.csv, {0}/manifest.json\n",
        a.out.display()
    );
    super::print_out(&text)
}

/// `smcbench merge DIR… --out DIR`.
pub fn merge(a: MergeArgs) -> Result<()> {
    let mut out = sweep_output(&a.out, &a.dirs)?;
    let report = merge_into(&a.dirs, &mut out)?;
    smcbench_report::write_sweep_maps(&a.out, &report.manifest.sweep, &report.cells)?;
    super::finish_output(out)?;
    super::print_out(&format!(
        "smcbench merge: {} from {}, none missing or doubled; wrote {}\n",
        count(report.manifest.items_total, "run", "runs"),
        count(a.dirs.len() as u64, "directory", "directories"),
        a.out.display()
    ))
}
