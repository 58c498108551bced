//! The sweep's files in its output directory:
//! - `manifest.json`: the sweep definition, base scenario, seeds, shard and tool version,
//!   written before the first run; a resume checks that it matches.
//! - `results.csv`: one row per (cell, seed), appended as runs finish, each row with one write
//!   system call, so a sweep killed at any moment leaves only complete rows (a torn last line
//!   after a machine crash is cut off on resume).
//! - `cells.csv`: per-cell counts (runs, errors, settled and, as its last column, diverged)
//!   and the mean, std and 95 % CI of every metric over the cell's completed runs (a
//!   diverged run is left out; only `diverged_at` is averaged over the diverged ones),
//!   written atomically at the end. A cell without a completed run has empty means.
//!
//! Every row read back (resume, finalize, merge, Python) goes through one checked reader
//! ([`read_results`]; the rules are in `sweep/rows.rs`).

use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{BufReader, Read, Seek, SeekFrom, Write};
use std::path::Path;
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use smcbench_sim::batch::LANES;
use smcbench_sim::METRICS;

use super::grid::{shard_items, Row, SweepDef};
use super::rows::{check_row, is_diverged, parse_row, rule, Bad, FactsCache};
use crate::arg::Arg;
use crate::contender::CustomController;
use crate::error::{Error, Result};
use crate::output::{write_atomic, AtomicFile, OutputDir};
use crate::progress::{in_pool, Progress};
use crate::stats::Moments;

/// The I-th of N disjoint parts of a sweep (1 ≤ I ≤ N): the runs with id mod N = I − 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "(u64, u64)", try_from = "(u64, u64)")]
pub struct Shard {
    index: u64,
    count: u64,
}

impl Shard {
    /// Shard `index` of `count`.
    pub fn new(index: u64, count: u64) -> Result<Self> {
        if index == 0 || count == 0 || index > count {
            return Err(Error::argument(crate::message![
                (Arg::Shard, format!("{index}/{count}")),
                ": expected I/N with 1 <= I <= N",
            ]));
        }
        Ok(Self { index, count })
    }

    /// I (1-based).
    pub fn index(self) -> u64 {
        self.index
    }

    /// N.
    pub fn count(self) -> u64 {
        self.count
    }
}

impl From<Shard> for (u64, u64) {
    fn from(s: Shard) -> Self {
        (s.index, s.count)
    }
}

impl TryFrom<(u64, u64)> for Shard {
    type Error = String;
    fn try_from((i, n): (u64, u64)) -> std::result::Result<Self, String> {
        Shard::new(i, n).map_err(|e| e.to_string())
    }
}

impl FromStr for Shard {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let bad = || {
            Error::argument(crate::message![
                (Arg::Shard, s),
                ": expected I/N with 1 <= I <= N"
            ])
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (i, n): (u64, u64) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        Shard::new(i, n).map_err(|_| bad())
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// `manifest.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Tool version that made the sweep.
    pub version: String,
    /// The definition.
    pub sweep: SweepDef,
    /// (I, N) when sharded.
    pub shard: Option<Shard>,
    /// Cells of the whole grid.
    pub cells: u64,
    /// Items (cells × seeds) of the whole grid.
    pub items_total: u64,
    /// Items of this shard.
    pub items: u64,
    /// Every seed used: base_seed ..= base_seed + seeds − 1.
    pub seeds: Vec<u64>,
    /// The columns of results.csv.
    pub columns: Vec<String>,
    /// The custom controller that made the rows (absent: each cell's `controller.kind`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<String>,
}

impl Manifest {
    /// The manifest of `def` (optionally one shard of it).
    pub fn new(def: &SweepDef, shard: Option<Shard>) -> Self {
        let total = def.items();
        let items = match shard {
            Some(s) => shard_items(total, s.index, s.count).count() as u64,
            None => total,
        };
        Self {
            version: env!("CARGO_PKG_VERSION").into(),
            sweep: def.clone(),
            shard,
            cells: def.cells(),
            items_total: total,
            items,
            seeds: (0..def.seeds)
                .map(|j| def.base_seed.wrapping_add(j))
                .collect(),
            columns: Row::header(&def.params),
            controller: None,
        }
    }

    /// The ids of this manifest's runs (its shard's, or all).
    fn item_ids(&self) -> impl Iterator<Item = u64> + Send {
        let (i, n) = self.shard.map(|s| (s.index, s.count)).unwrap_or((1, 1));
        shard_items(self.items_total, i, n)
    }

    /// Whether run `id` belongs to this manifest's shard.
    fn has_item(&self, id: u64) -> bool {
        id < self.items_total && self.shard.is_none_or(|s| id % s.count == s.index - 1)
    }
}

/// One bit per item.
struct Bits(Vec<u64>);

impl Bits {
    fn new(n: u64) -> Self {
        Self(vec![0; n.div_ceil(64) as usize])
    }
    /// Sets bit `i`; returns whether it was set before.
    fn set(&mut self, i: u64) -> bool {
        let (w, b) = ((i / 64) as usize, i % 64);
        let was = self.0[w] >> b & 1 == 1;
        self.0[w] |= 1 << b;
        was
    }
    fn get(&self, i: u64) -> bool {
        self.0[(i / 64) as usize] >> (i % 64) & 1 == 1
    }
}

/// One CSV record as bytes (with its line end).
pub(crate) fn csv_line(fields: &[String]) -> Vec<u8> {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::with_capacity(256));
    let _ = w.write_record(fields);
    w.into_inner().unwrap_or_default()
}

/// The position of each named column in a header.
struct Columns(HashMap<String, usize>);

impl Columns {
    fn of(header: &[String]) -> Self {
        Self(
            header
                .iter()
                .enumerate()
                .map(|(i, h)| (h.clone(), i))
                .collect(),
        )
    }
    fn get<'r>(&self, rec: &'r csv::StringRecord, name: &str) -> Option<&'r str> {
        self.0.get(name).and_then(|&i| rec.get(i))
    }
}

/// The length of `f` up to and including its last line end (0 when it has none), found by
/// reading backwards from the end in blocks, so a torn last line is found without reading the
/// whole file.
fn complete_len(f: &mut File, path: &Path) -> Result<u64> {
    let len = f.metadata().map_err(|e| Error::io(path, e))?.len();
    let mut end = len;
    let mut buf = vec![0u8; 1 << 16];
    while end > 0 {
        let start = end.saturating_sub(buf.len() as u64);
        let block = &mut buf[..(end - start) as usize];
        f.seek(SeekFrom::Start(start))
            .map_err(|e| Error::io(path, e))?;
        f.read_exact(block).map_err(|e| Error::io(path, e))?;
        if let Some(p) = block.iter().rposition(|&b| b == b'\n') {
            return Ok(start + p as u64 + 1);
        }
        end = start;
    }
    Ok(0)
}

/// One row of `results.csv`, read back and checked: its line, its run's id and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct ResultRow {
    /// The line of the file it is on (1 is the header).
    pub line: u64,
    /// The run's id (cell · seeds + seed index).
    pub id: u64,
    /// The values.
    pub row: Row,
}

impl ResultRow {
    /// `true` when the run diverged (it has a `diverged_at`).
    pub fn diverged(&self) -> bool {
        is_diverged(&self.row)
    }

    /// `true` when the run could not run (its row carries an error).
    pub fn failed(&self) -> bool {
        !self.row.error.is_empty()
    }

    /// `true` when the run completed: it neither failed nor diverged.
    pub fn complete(&self) -> bool {
        !self.failed() && !self.diverged()
    }
}

/// The one reader of rows: parses `rec` into a [`Row`] and checks every value against the
/// manifest and the cell's scenario (see `sweep/rows.rs`); returns it with its id, or the
/// 1-based column at fault (when one is) and what is wrong.
fn read_row(
    m: &Manifest,
    cols: &Columns,
    rec: &csv::StringRecord,
    facts: &mut FactsCache,
) -> std::result::Result<(u64, Row), (Option<usize>, String)> {
    let def = &m.sweep;
    let field = |name: &str| cols.get(rec, name).unwrap_or("");
    let at = |b: Bad| (b.column.and_then(|c| cols.0.get(&c).map(|i| i + 1)), b.what);
    let row = parse_row(def, m.cells, field).map_err(at)?;
    let f = facts.get(def, row.cell, m.controller.as_deref());
    check_row(f, &row).map_err(at)?;
    Ok((
        row.cell * def.seeds + (row.seed.wrapping_sub(def.base_seed)),
        row,
    ))
}

/// Reads results.csv as a stream: cuts a torn last line (when `truncate`; otherwise it is
/// ignored), checks the header and every row in full ([`read_row`]), and calls `each` with
/// every row and its record. A bad row is refused as `results.csv line N, column C (name):
/// what`.
fn read_rows(
    path: &Path,
    m: &Manifest,
    mut each: impl FnMut(&ResultRow, &csv::StringRecord) -> Result<()>,
    truncate: bool,
) -> Result<()> {
    let mut f = OpenOptions::new()
        .read(true)
        .write(truncate)
        .open(path)
        .map_err(|e| Error::io(path, e))?;
    let complete = complete_len(&mut f, path)?;
    if truncate && complete < f.metadata().map_err(|e| Error::io(path, e))?.len() {
        f.set_len(complete).map_err(|e| Error::io(path, e))?;
    }
    f.seek(SeekFrom::Start(0)).map_err(|e| Error::io(path, e))?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(BufReader::with_capacity(1 << 16, f.take(complete)));
    let csv_err = |e: csv::Error| {
        let line = e.position().map(|p| p.line()).unwrap_or(0);
        match e.kind() {
            csv::ErrorKind::Io(_) => Error::io(path, e),
            _ => Error::input(format!("{} line {line}: {e}", path.display())),
        }
    };
    let got: Vec<String> = rdr
        .headers()
        .map_err(csv_err)?
        .iter()
        .map(String::from)
        .collect();
    if got != m.columns {
        return Err(Error::argument(crate::message![
            format!(
                "{}: its columns do not match this sweep's; use another ",
                path.display()
            ),
            Arg::Out,
        ]));
    }
    let cols = Columns::of(&got);
    let mut facts = FactsCache::default();
    let mut rec = csv::StringRecord::new();
    while rdr.read_record(&mut rec).map_err(csv_err)? {
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        let (id, row) = read_row(m, &cols, &rec, &mut facts).map_err(|(col, what)| {
            let at = match col {
                Some(c) => format!(", column {c} ({})", got[c - 1]),
                None => String::new(),
            };
            Error::input(format!(
                "{} line {line}{at}: {what}; fix or delete that line, then run again",
                path.display()
            ))
        })?;
        each(&ResultRow { line, id, row }, &rec)?;
    }
    Ok(())
}

/// Reads and checks every row of the results.csv at `path` of the sweep `m` (see
/// `sweep/rows.rs` for what a row must be), and returns them in run order (by cell, then
/// seed). A row the tool could not have written is refused naming its line and column;
/// so is a run that appears twice or is not one of the manifest's shard.
pub fn read_results(path: &Path, m: &Manifest) -> Result<Vec<ResultRow>> {
    let mut seen = Bits::new(m.items_total);
    let mut rows = Vec::new();
    read_rows(
        path,
        m,
        |r, _| {
            check_item(path, m, &mut seen, r)?;
            rows.push(r.clone());
            Ok(())
        },
        false,
    )?;
    rows.sort_by_key(|r| r.id);
    Ok(rows)
}

/// Marks run `r.id` as seen; refuses it when it was seen before or is not of `m`'s shard.
fn check_item(path: &Path, m: &Manifest, seen: &mut Bits, r: &ResultRow) -> Result<()> {
    let (id, line) = (r.id, r.line);
    if seen.set(id) {
        Err(Error::input(format!(
            "{} line {line}: run {id} (cell {}) appears twice",
            path.display(),
            id / m.sweep.seeds
        )))
    } else if !m.has_item(id) {
        Err(Error::input(format!(
            "{} line {line}: run {id} is not one of this shard's",
            path.display()
        )))
    } else {
        Ok(())
    }
}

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
                    for row in def.run_items(&group, custom) {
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

/// One cell aggregated over its seeds (in seed order).
#[derive(Clone, Debug)]
pub struct CellAgg {
    /// Cell index.
    pub cell: u64,
    /// The cell's controller.
    pub controller: String,
    /// The cell's (β₁, β₂) is admissible.
    pub admissible: bool,
    /// Runs that could not run.
    pub errors: u64,
    /// Runs in the cell.
    pub runs: u64,
    /// Runs that diverged (their state went non-finite): they are left out of the means.
    pub diverged: u64,
    /// Runs that settled (have a settling time).
    pub settled: u64,
    /// Per metric (registry order): the moments over the completed runs (neither failed nor
    /// diverged) where it is defined; `diverged_at`'s over the diverged runs. A cell without
    /// a completed run has no moments (its means are empty, its map cells grey).
    pub moments: Vec<Moments>,
}

impl CellAgg {
    /// An empty cell.
    pub fn new(cell: u64, controller: impl Into<String>, admissible: bool) -> Self {
        Self {
            cell,
            controller: controller.into(),
            admissible,
            errors: 0,
            runs: 0,
            diverged: 0,
            settled: 0,
            moments: vec![Moments::default(); METRICS.len()],
        }
    }

    /// Adds one run's row: a failed run counts in `errors`, a diverged one in `diverged`
    /// (only its `diverged_at` enters the moments: numbers of a truncated run are not
    /// averaged with completed ones), a completed one in every metric it defines.
    pub fn add(&mut self, row: &Row) {
        self.runs += 1;
        if !row.error.is_empty() {
            self.errors += 1;
            return;
        }
        let diverged = is_diverged(row);
        self.diverged += diverged as u64;
        for ((k, mo), v) in METRICS.iter().zip(&mut self.moments).zip(&row.metrics) {
            if diverged && !rule(k.name).of_diverged {
                continue;
            }
            if let Some(v) = *v {
                mo.push(v);
                if k.name == "settling_time" {
                    self.settled += 1;
                }
            }
        }
    }
}

/// The largest number of rows held at once while aggregating (cells are aggregated in
/// chunks of whole cells, each chunk in seed order, so cells.csv does not depend on the
/// order in which rows were written, and memory does not grow with the number of runs).
/// 2¹⁷ rows of about 450 bytes each: ≈ 60 MB at most (2²⁰ held a 10⁶-run sweep whole, at
/// 390 MB resident), at the price of one read of `results.csv` per chunk.
const AGG_ROWS: u64 = 1 << 17;

/// The largest number of cells returned by [`finalize`] (for figures); `cells.csv` has all.
const CELLS_RETURNED: u64 = 1 << 16;

/// Checks results.csv in `dir` against the manifest (every item exactly once), writes
/// `cells.csv`, and returns the aggregated cells (the first 65,536; all of them are in
/// `cells.csv`).
pub fn finalize(dir: &Path, m: &Manifest) -> Result<Vec<CellAgg>> {
    let rpath = dir.join("results.csv");
    let def = &m.sweep;
    let mut seen = Bits::new(m.items_total);
    read_rows(&rpath, m, |r, _| check_item(&rpath, m, &mut seen, r), false)?;
    let missing = m.item_ids().filter(|&id| !seen.get(id)).count();
    if missing > 0 {
        return Err(Error::Failed(format!(
            "{}: {missing} of {} runs are missing; resume the sweep to run them",
            rpath.display(),
            m.items
        )));
    }
    let mut header: Vec<String> = vec!["cell".into()];
    header.extend(def.params.iter().map(|p| p.key.clone()));
    header.extend(["controller", "admissible", "runs", "errors", "settled"].map(String::from));
    for k in &METRICS {
        for s in ["mean", "std", "ci95_lo", "ci95_hi"] {
            header.push(format!("{}_{s}", k.name));
        }
    }
    // appended, so that the columns before it keep their places
    header.push("diverged".into());
    let mut out = csv_line(&header);
    let chunk = (AGG_ROWS / def.seeds).max(1);
    let mut kept = Vec::new();
    let mut c0 = 0;
    while c0 < m.cells {
        let c1 = (c0 + chunk).min(m.cells);
        let mut rows: Vec<(u64, Row)> = Vec::new();
        read_rows(
            &rpath,
            m,
            |r, _| {
                let cell = r.id / def.seeds;
                if cell >= c0 && cell < c1 {
                    rows.push((r.id, r.row.clone()));
                }
                Ok(())
            },
            false,
        )?;
        rows.sort_by_key(|r| r.0);
        let mut cells: Vec<CellAgg> = Vec::new();
        for (id, row) in rows {
            let cell = id / def.seeds;
            if cells.last().is_none_or(|c| c.cell != cell) {
                cells.push(CellAgg::new(cell, row.controller.clone(), row.admissible));
            }
            cells.last_mut().expect("pushed above").add(&row);
        }
        for c in cells {
            let idx = def.indices(c.cell);
            let mut f = vec![c.cell.to_string()];
            f.extend(def.params.iter().zip(&idx).map(|(p, &i)| p.text(i)));
            f.push(c.controller.clone());
            f.push(c.admissible.to_string());
            f.push(c.runs.to_string());
            f.push(c.errors.to_string());
            f.push(c.settled.to_string());
            for mo in &c.moments {
                match mo.stats() {
                    Some(s) => {
                        f.extend([s.mean, s.std, s.ci95_lo, s.ci95_hi].map(|v| format!("{v}")))
                    }
                    None => f.extend(std::iter::repeat_n(String::new(), 4)),
                }
            }
            f.push(c.diverged.to_string());
            out.extend(csv_line(&f));
            if c.cell < CELLS_RETURNED {
                kept.push(c);
            }
        }
        c0 = c1;
    }
    write_atomic(&dir.join("cells.csv"), &out)?;
    Ok(kept)
}

/// What [`merge`] did.
#[derive(Clone, Debug)]
pub struct MergeReport {
    /// The merged manifest.
    pub manifest: Manifest,
    /// The aggregated cells.
    pub cells: Vec<CellAgg>,
}

/// Combines the outputs of sharded sweeps in `dirs` into `out`: checks that they are one
/// sweep and that every run is present exactly once, then writes the merged `manifest.json`,
/// `results.csv` and `cells.csv`.
pub fn merge(dirs: &[impl AsRef<Path>], out: &Path) -> Result<MergeReport> {
    let mut o = sweep_output(out, dirs)?;
    let report = merge_into(dirs, &mut o)?;
    o.finish()?;
    Ok(report)
}

/// [`merge`] into the open output directory `out` (opened with [`sweep_output`] naming the
/// shard directories as inputs): refused, as `sweep` refuses, when `out` holds a sweep.
pub fn merge_into(dirs: &[impl AsRef<Path>], out: &mut OutputDir) -> Result<MergeReport> {
    let out = out.path().to_path_buf();
    let out = out.as_path();
    if dirs.is_empty() {
        return Err(Error::input("merge: name at least one shard directory"));
    }
    let mut manifests = Vec::new();
    for d in dirs {
        let p = d.as_ref().join("manifest.json");
        let text = std::fs::read(&p).map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
        let m: Manifest = serde_json::from_slice(&text)
            .map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
        m.sweep
            .check()
            .map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
        // the counts are derived from the definition: a manifest that says otherwise was edited
        let want = Manifest::new(&m.sweep, m.shard);
        if (m.cells, m.items_total, m.items, &m.seeds, &m.columns)
            != (
                want.cells,
                want.items_total,
                want.items,
                &want.seeds,
                &want.columns,
            )
        {
            return Err(Error::input(format!(
                "{}: cells, items, seeds or columns do not follow from its sweep definition",
                p.display()
            )));
        }
        let v: serde_json::Value = serde_json::from_slice(&text)
            .map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
        manifests.push((m, v));
    }
    let first = manifests[0].0.clone();
    let key = |v: &serde_json::Value| {
        (
            v.get("sweep").cloned(),
            v.get("version").cloned(),
            v.get("controller").cloned(),
        )
    };
    let first_key = key(&manifests[0].1);
    for ((_, v), d) in manifests.iter().zip(dirs) {
        if key(v) != first_key {
            return Err(Error::input(format!(
                "{}: a different sweep (definition or version) than {}",
                d.as_ref().display(),
                dirs[0].as_ref().display()
            )));
        }
    }
    let mut merged = first.clone();
    merged.shard = None;
    merged.items_total = merged.sweep.items();
    merged.items = merged.items_total;
    merged.cells = merged.sweep.cells();
    merged.columns = Row::header(&merged.sweep.params);
    let def = merged.sweep.clone();
    claim_sweep_dir(out, false, "merge")?;
    let mut seen = Bits::new(merged.items_total);
    // the rows stream into a temporary file, renamed into place only when all are checked
    let rows_path = out.join("results.csv");
    let mut rows = AtomicFile::create(&rows_path)?;
    rows.write_all(&csv_line(&merged.columns))
        .map_err(|e| Error::io(&rows_path, e))?;
    for ((m, _), d) in manifests.iter().zip(dirs) {
        let rpath = d.as_ref().join("results.csv");
        read_rows(
            &rpath,
            m,
            |r, rec| {
                let (id, line) = (r.id, r.line);
                if !m.has_item(id) {
                    return Err(Error::input(format!(
                        "{} line {line}: run {id} is not one of its shard's",
                        rpath.display()
                    )));
                }
                if seen.set(id) {
                    return Err(Error::input(format!(
                        "{} line {line}: run {id} (cell {}, seed {}) is doubled across the inputs",
                        rpath.display(),
                        id / def.seeds,
                        r.row.seed
                    )));
                }
                let fields: Vec<String> = rec.iter().map(String::from).collect();
                rows.write_all(&csv_line(&fields))
                    .map_err(|e| Error::io(&rows_path, e))
            },
            false,
        )?;
    }
    let missing: Vec<u64> = (0..merged.items_total)
        .filter(|&id| !seen.get(id))
        .take(5)
        .collect();
    if !missing.is_empty() {
        let count = (0..merged.items_total).filter(|&id| !seen.get(id)).count();
        let first: Vec<String> = missing
            .iter()
            .map(|id| {
                format!(
                    "cell {} seed {}",
                    id / def.seeds,
                    def.base_seed.wrapping_add(id % def.seeds)
                )
            })
            .collect();
        return Err(Error::input(format!(
            "{count} of {} runs are missing from the inputs (first: {})",
            merged.items_total,
            first.join(", ")
        )));
    }
    write_atomic(
        &out.join("manifest.json"),
        &serde_json::to_vec_pretty(&merged).map_err(|e| Error::Failed(e.to_string()))?,
    )?;
    rows.commit()?;
    let cells = finalize(out, &merged)?;
    Ok(MergeReport {
        manifest: merged,
        cells,
    })
}

/// What differs between two manifests, for a message: the top-level keys whose values differ
/// (in either, so a key only one has is named), never an empty list.
fn manifest_differences(old: &serde_json::Value, new: &serde_json::Value) -> String {
    let keys = |v: &serde_json::Value| -> Vec<String> {
        v.as_object()
            .map(|o| o.keys().cloned().collect())
            .unwrap_or_default()
    };
    let mut all = keys(old);
    all.extend(keys(new));
    all.sort();
    all.dedup();
    let differs: Vec<String> = all
        .into_iter()
        .filter(|k| old.get(k) != new.get(k))
        .collect();
    match differs.len() {
        0 => "its manifest is not a JSON object like this sweep's".into(),
        1 => format!("{} differs", differs[0]),
        _ => format!("{} differ", differs.join(", ")),
    }
}

#[cfg(test)]
mod manifest_tests {
    use super::manifest_differences;
    use serde_json::json;

    #[test]
    fn the_differences_are_never_an_empty_list() {
        let new = json!({"version": 1, "sweep": "a", "metrics": ["e"]});
        // a key outside the usual five, and a key only one manifest has
        assert_eq!(
            manifest_differences(&json!({"version": 1, "sweep": "a", "metrics": ["j"]}), &new),
            "metrics differs"
        );
        assert_eq!(
            manifest_differences(&json!({"version": 1, "sweep": "a"}), &new),
            "metrics differs"
        );
        assert_eq!(
            manifest_differences(&json!({"version": 2, "sweep": "b", "metrics": ["e"]}), &new),
            "sweep, version differ"
        );
        assert_eq!(
            manifest_differences(&json!([1]), &new),
            "metrics, sweep, version differ"
        );
        assert_eq!(
            manifest_differences(&json!([1]), &json!(2)),
            "its manifest is not a JSON object like this sweep's"
        );
    }
}
