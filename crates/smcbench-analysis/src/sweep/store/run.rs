//! Running a sweep into its directory: the one rule for claiming it, resume, the runs in
//! parallel, the rows appended.

use std::fs::OpenOptions;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use smcbench_sim::batch::LANES;

use super::manifest::{manifest_differences, PlantRecord};
use super::results::{check_item, csv_line, read_rows, Bits};
use crate::arg::Arg;
use crate::contender::{CustomController, CustomPlant};
use crate::error::{Error, Result};
use crate::output::{write_atomic, OutputDir};
use crate::progress::{in_pool, Progress};
use crate::sweep::grid::SweepDef;
use crate::sweep::{finalize, CellAgg, Manifest, Shard};

/// How to run a sweep.
#[derive(Clone, Copy, Default)]
pub struct SweepOptions<'a> {
    /// Run only this part of the grid.
    pub shard: Option<Shard>,
    /// Finish an interrupted sweep in the directory (its manifest must match).
    pub resume: bool,
    /// Worker threads (`None`: all cores).
    pub threads: Option<usize>,
    /// Your own controller instead of each cell's `controller.kind`.
    pub custom: Option<&'a CustomController>,
    /// Your own plant instead of each cell's `plant.kind`.
    pub plant: Option<&'a CustomPlant>,
    /// Called as runs finish.
    pub progress: Option<&'a (dyn Fn(Progress) + Sync)>,
}

/// What [`run_sweep`] did.
#[derive(Clone, Debug)]
pub struct SweepReport {
    /// The manifest written (or matched).
    pub manifest: Manifest,
    /// Rows written by this call (simulated runs plus `refused`).
    pub ran: u64,
    /// Of `ran`, the runs refused by validation (the row says why; nothing was simulated).
    pub refused: u64,
    /// Runs found done in the directory.
    pub already: u64,
    /// Wall time of the runs \[s\].
    pub seconds: f64,
    /// Worker threads used.
    pub threads: usize,
    /// The aggregated cells (as in `cells.csv`), in cell order.
    pub cells: Vec<CellAgg>,
}

/// Runs the sweep `def` into `dir`: writes the manifest, appends one row per run to
/// `results.csv` (skipping runs already there when resuming), then [`finalize`]s.
pub fn run_sweep(def: &SweepDef, dir: &Path, opts: &SweepOptions<'_>) -> Result<SweepReport> {
    let mut out = sweep_output(dir, std::iter::empty::<&Path>())?;
    let report = run_sweep_in(def, &mut out, opts)?;
    out.finish()?;
    Ok(report)
}

/// The files a sweep (or a merge) writes into its directory.
pub const SWEEP_FILES: &[&str] = &[
    "manifest.json",
    "results.csv",
    "cells.csv",
    "map-*.svg",
    "map-*.png",
];

/// Opens the output directory of a sweep or merge reading `inputs` (held with the `.lock`
/// file that names the holder; the owned names are [`SWEEP_FILES`]).
pub fn sweep_output<P: AsRef<Path>>(
    dir: &Path,
    inputs: impl IntoIterator<Item = P>,
) -> Result<OutputDir> {
    OutputDir::new(dir)
        .owns(SWEEP_FILES)
        .inputs(inputs)
        .holder_lock()
        .open()
}

/// The one rule for writing a sweep into a directory, of `sweep` and `merge` alike: a
/// directory that already holds a sweep (`results.csv`) is never replaced; only
/// `sweep --resume` (`resume`) continues it.
pub fn claim_sweep_dir(dir: &Path, resume: bool, command: &str) -> Result<()> {
    let rpath = dir.join("results.csv");
    if std::fs::symlink_metadata(&rpath).is_ok() && !resume {
        return Err(Error::argument(if command == "sweep" {
            crate::message![
                format!("{} exists: pass ", rpath.display()),
                Arg::Resume,
                " to finish that sweep, or choose another ",
                Arg::Out,
            ]
        } else {
            crate::message![
                format!(
                    "{} exists: {command} never replaces a sweep; choose another ",
                    rpath.display()
                ),
                Arg::Out,
            ]
        }));
    }
    Ok(())
}

/// [`run_sweep`] into the open output directory `out` (its caller writes more files, the
/// heat maps, before [`OutputDir::finish`]).
pub fn run_sweep_in(
    def: &SweepDef,
    out: &mut OutputDir,
    opts: &SweepOptions<'_>,
) -> Result<SweepReport> {
    def.check()?;
    let mut manifest = Manifest::new(def, opts.shard);
    manifest.controller = opts.custom.map(|c| c.name().to_string());
    let plant = match opts.plant {
        Some(p) => {
            let built = p.build(&def.scenario.validate()?)?;
            let nominal = built.nominal();
            manifest.custom_plant = Some(PlantRecord {
                name: built.name().to_string(),
                nominal,
            });
            Some((p, nominal.gain))
        }
        None => None,
    };
    let dir = out.path().to_path_buf();
    let dir = dir.as_path();
    let mpath = dir.join("manifest.json");
    let rpath = dir.join("results.csv");
    claim_sweep_dir(dir, opts.resume, "sweep")?;
    if opts.resume && !mpath.exists() && rpath.exists() {
        return Err(Error::argument(crate::message![
            Arg::Resume,
            format!(
                ": {} is missing, so the rows in {} cannot be checked against this sweep; \
                 choose another ",
                mpath.display(),
                rpath.display()
            ),
            Arg::Out,
        ]));
    }
    if opts.resume && mpath.exists() {
        let old: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&mpath).map_err(|e| Error::io(&mpath, e))?)
                .map_err(|e| Error::input(format!("{}: {e}", mpath.display())))?;
        let new = serde_json::to_value(&manifest).map_err(|e| Error::Failed(e.to_string()))?;
        if old != new {
            return Err(Error::argument(crate::message![
                Arg::Resume,
                format!(
                    ": {} describes another sweep ({})",
                    mpath.display(),
                    manifest_differences(&old, &new)
                ),
            ]));
        }
        out.keep("manifest.json");
    } else {
        write_atomic(
            &mpath,
            &serde_json::to_vec_pretty(&manifest).map_err(|e| Error::Failed(e.to_string()))?,
        )?;
    }
    let mut done = Bits::new(manifest.items_total);
    let mut already = 0u64;
    if rpath.exists() {
        read_rows(
            &rpath,
            &manifest,
            |r, _| {
                check_item(&rpath, &manifest, &mut done, r)?;
                already += 1;
                Ok(())
            },
            true,
        )?;
        out.keep("results.csv");
    } else {
        write_atomic(&rpath, &csv_line(&manifest.columns))?;
    }
    let total = manifest.items - already;
    let mut file = OpenOptions::new()
        .append(true)
        .open(&rpath)
        .map_err(|e| Error::io(&rpath, e))?;
    let start = Instant::now();
    // a message per row: its CSV line and whether validation refused the run
    let (tx, rx) = std::sync::mpsc::sync_channel::<(Vec<u8>, bool)>(1024);
    let threads = opts.threads.unwrap_or_else(rayon::current_num_threads);
    let custom = opts.custom;
    // set by the writer on its first error: the workers then stop taking runs
    let abort = AtomicBool::new(false);
    let (written, refused) = std::thread::scope(|scope| -> Result<(u64, u64)> {
        let (done, abort, ids) = (&done, &abort, manifest.item_ids());
        let seeds = def.seeds;
        let runner = scope.spawn(move || {
            in_pool(Some(threads), || {
                // the runs still to do, as a lazy stream (no list of ids in memory), in
                // groups of up to LANES consecutive runs of one cell for the batched engine
                let mut todo = ids.filter(|&id| !done.get(id)).peekable();
                let groups = std::iter::from_fn(move || {
                    let first = todo.next()?;
                    let mut g = vec![first];
                    while g.len() < LANES {
                        match todo.next_if(|&id| id / seeds == first / seeds) {
                            Some(id) => g.push(id),
                            None => break,
                        }
                    }
                    Some(g)
                });
                let _ = groups.par_bridge().try_for_each_with(tx, |tx, group| {
                    if abort.load(Ordering::Relaxed) {
                        return Err(());
                    }
                    for row in def.run_items_on(&group, custom, plant) {
                        let refused = !row.error.is_empty();
                        tx.send((csv_line(&row.fields()), refused))
                            .map_err(|_| ())?;
                    }
                    Ok(())
                });
            })
        });
        let (mut n, mut refused) = (0u64, 0u64);
        let mut error = None;
        for (line, bad) in rx.iter() {
            if let Err(e) = file.write_all(&line) {
                abort.store(true, Ordering::Relaxed);
                error = Some(Error::io(&rpath, e));
                break;
            }
            n += 1;
            refused += bad as u64;
            if let Some(p) = opts.progress {
                p(Progress {
                    phase: "sweep",
                    done: n,
                    total,
                });
            }
        }
        drop(rx);
        runner
            .join()
            .map_err(|_| Error::Failed("a sweep worker panicked".into()))??;
        match error {
            Some(e) => Err(e),
            None => Ok((n, refused)),
        }
    })?;
    let seconds = start.elapsed().as_secs_f64();
    let cells = finalize(dir, &manifest)?;
    Ok(SweepReport {
        manifest,
        ran: written,
        refused,
        already,
        seconds,
        threads,
        cells,
    })
}
