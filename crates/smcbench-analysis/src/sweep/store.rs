//! The sweep's files in its output directory:
//! - `manifest.json`: the sweep definition, base scenario, seeds, shard and tool version,
//!   written before the first run; a resume checks that it matches.
//! - `results.csv`: one row per (cell, seed), appended as runs finish, each row with one write
//!   system call, so a sweep killed at any moment leaves only complete rows (a torn last line
//!   after a machine crash is cut off on resume).
//! - `cells.csv`: per-cell mean, std and 95 % CI of every metric, written atomically at the end.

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
use crate::contender::CustomController;
use crate::error::{Error, Result};
use crate::output::{ensure_dir, lock_dir, write_atomic, AtomicFile};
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
            return Err(Error::input(format!(
                "--shard {index}/{count}: expected I/N with 1 <= I <= N"
            )));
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
        let bad = || Error::input(format!("--shard {s}: expected I/N with 1 <= I <= N"));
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

/// Whether `v` is a number exactly as [`Row::fields`] writes one (the shortest round-trip
/// form of an `f64`), and a non-negative whole number when `count`.
fn canonical_number(v: &str, count: bool) -> bool {
    match v.parse::<f64>() {
        Ok(x) if format!("{x}") == v => !count || (x >= 0.0 && x.fract() == 0.0),
        _ => false,
    }
}

/// Whether `v` is a non-negative integer in its canonical form (no sign, no leading zero).
fn canonical_u64(v: &str) -> Option<u64> {
    v.parse::<u64>().ok().filter(|n| n.to_string() == v)
}

/// Checks one row of results.csv in full against the manifest; returns its item id or what
/// is wrong with it.
fn check_row(
    m: &Manifest,
    cols: &Columns,
    rec: &csv::StringRecord,
) -> std::result::Result<u64, String> {
    let def = &m.sweep;
    let field = |name: &str| cols.get(rec, name).unwrap_or("");
    let cell_text = field("cell");
    let cell = canonical_u64(cell_text)
        .ok_or_else(|| format!("cell `{cell_text}` is not a cell number"))?;
    if cell >= m.cells {
        return Err(format!(
            "cell {cell} is out of range: allowed 0 ..= {}",
            m.cells.saturating_sub(1)
        ));
    }
    let seed_text = field("seed");
    let seed =
        canonical_u64(seed_text).ok_or_else(|| format!("seed `{seed_text}` is not a seed"))?;
    let j = seed.wrapping_sub(def.base_seed);
    if j >= def.seeds {
        return Err(format!(
            "seed {seed} is not one of this sweep's ({} ..= {})",
            def.base_seed,
            def.base_seed.wrapping_add(def.seeds - 1)
        ));
    }
    let idx = def.indices(cell);
    let mut kind = None;
    for (p, &i) in def.params.iter().zip(&idx) {
        let want = p.text(i);
        let got = field(&p.key);
        if got != want {
            return Err(format!(
                "{} = `{got}` is not cell {cell}'s value {want}",
                p.key
            ));
        }
        if p.key == "controller.kind" {
            kind = Some(want);
        }
    }
    let error = field("error");
    let controller = field("controller");
    let expected = match (&m.controller, kind) {
        (Some(name), _) => name.clone(),
        (None, Some(k)) => k,
        (None, None) => def.scenario.controller.kind.name().to_string(),
    };
    // a run that failed before its controller was built names none
    let unnamed_failure = controller.is_empty() && !error.is_empty();
    if controller != expected && !unnamed_failure {
        return Err(format!(
            "controller `{controller}` is not cell {cell}'s controller {expected}"
        ));
    }
    let admissible = field("admissible");
    if admissible != "true" && admissible != "false" {
        return Err(format!("admissible `{admissible}` is not true or false"));
    }
    for k in &METRICS {
        let v = field(k.name);
        if v.is_empty() {
            continue;
        }
        if !error.is_empty() {
            return Err(format!(
                "{} = {v} on a row with an error (a failed run has no metrics)",
                k.name
            ));
        }
        if !canonical_number(v, k.count) {
            return Err(format!(
                "{} = `{v}` is not {}",
                k.name,
                if k.count {
                    "a whole number"
                } else {
                    "a number as smcbench writes it"
                }
            ));
        }
    }
    Ok(cell * def.seeds + j)
}

/// Reads results.csv as a stream: cuts a torn last line (when `truncate`; otherwise it is
/// ignored), checks the header and every row in full ([`check_row`]), and calls `each` with
/// every row and its item id. A bad row is refused as `results.csv line N: what`.
fn read_rows(
    path: &Path,
    m: &Manifest,
    mut each: impl FnMut(&Columns, &csv::StringRecord, u64, u64) -> Result<()>,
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
        return Err(Error::input(format!(
            "{}: its columns do not match this sweep's; use another --out",
            path.display()
        )));
    }
    let cols = Columns::of(&got);
    let mut rec = csv::StringRecord::new();
    while rdr.read_record(&mut rec).map_err(csv_err)? {
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        let id = check_row(m, &cols, &rec).map_err(|what| {
            Error::input(format!(
                "{} line {line}: {what}; fix or delete that line, then run again",
                path.display()
            ))
        })?;
        each(&cols, &rec, id, line)?;
    }
    Ok(())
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
    def.check()?;
    let mut manifest = Manifest::new(def, opts.shard);
    manifest.controller = opts.custom.map(|c| c.name().to_string());
    ensure_dir(dir)?;
    let _lock = lock_dir(dir)?;
    let mpath = dir.join("manifest.json");
    let rpath = dir.join("results.csv");
    if rpath.exists() && !opts.resume {
        return Err(Error::input(format!(
            "{} exists: pass --resume to finish that sweep, or choose another --out",
            rpath.display()
        )));
    }
    if opts.resume && !mpath.exists() && rpath.exists() {
        return Err(Error::input(format!(
            "--resume: {} is missing, so the rows in {} cannot be checked against this sweep; \
             choose another --out",
            mpath.display(),
            rpath.display()
        )));
    }
    if opts.resume && mpath.exists() {
        let old: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&mpath).map_err(|e| Error::io(&mpath, e))?)
                .map_err(|e| Error::input(format!("{}: {e}", mpath.display())))?;
        let new = serde_json::to_value(&manifest).map_err(|e| Error::Failed(e.to_string()))?;
        if old != new {
            return Err(Error::input(format!(
                "--resume: {} describes another sweep ({})",
                mpath.display(),
                manifest_differences(&old, &new)
            )));
        }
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
            |_, _, id, line| {
                if done.set(id) {
                    return Err(Error::input(format!(
                        "{} line {line}: run {id} (cell {}) appears twice",
                        rpath.display(),
                        id / def.seeds
                    )));
                }
                if !manifest.has_item(id) {
                    return Err(Error::input(format!(
                        "{} line {line}: run {id} is not one of this shard's",
                        rpath.display()
                    )));
                }
                already += 1;
                Ok(())
            },
            true,
        )?;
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
    /// Per metric (registry order): the moments over the runs where it is defined.
    pub moments: Vec<Moments>,
}

/// One row while aggregating: id, controller, admissible, error?, metrics.
type ChunkRow = (u64, String, bool, bool, Vec<Option<f64>>);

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
    read_rows(
        &rpath,
        m,
        |_, _, id, line| {
            if seen.set(id) {
                Err(Error::input(format!(
                    "{} line {line}: run {id} (cell {}) appears twice",
                    rpath.display(),
                    id / def.seeds
                )))
            } else if !m.has_item(id) {
                Err(Error::input(format!(
                    "{} line {line}: run {id} is not one of this shard's",
                    rpath.display()
                )))
            } else {
                Ok(())
            }
        },
        false,
    )?;
    let missing = m.item_ids().filter(|&id| !seen.get(id)).count();
    if missing > 0 {
        return Err(Error::Failed(format!(
            "{}: {missing} of {} runs are missing; run again with --resume",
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
    let mut out = csv_line(&header);
    let settle = METRICS
        .iter()
        .position(|k| k.name == "settling_time")
        .expect("settling_time is a metric");
    let chunk = (AGG_ROWS / def.seeds).max(1);
    let mut kept = Vec::new();
    let mut c0 = 0;
    while c0 < m.cells {
        let c1 = (c0 + chunk).min(m.cells);
        let mut rows: Vec<ChunkRow> = Vec::new();
        read_rows(
            &rpath,
            m,
            |cols, rec, id, _| {
                let cell = id / def.seeds;
                if cell >= c0 && cell < c1 {
                    let metrics = METRICS
                        .iter()
                        .map(|k| cols.get(rec, k.name).and_then(|v| v.parse::<f64>().ok()))
                        .collect();
                    rows.push((
                        id,
                        cols.get(rec, "controller").unwrap_or("").to_string(),
                        cols.get(rec, "admissible") == Some("true"),
                        !cols.get(rec, "error").unwrap_or("").is_empty(),
                        metrics,
                    ));
                }
                Ok(())
            },
            false,
        )?;
        rows.sort_by_key(|r| r.0);
        let mut cells: Vec<CellAgg> = Vec::new();
        for (id, controller, admissible, error, metrics) in rows {
            let cell = id / def.seeds;
            if cells.last().is_none_or(|c| c.cell != cell) {
                cells.push(CellAgg {
                    cell,
                    controller,
                    admissible,
                    errors: 0,
                    runs: 0,
                    moments: vec![Moments::default(); METRICS.len()],
                });
            }
            let agg = cells.last_mut().expect("pushed above");
            agg.runs += 1;
            agg.errors += error as u64;
            for (mo, v) in agg.moments.iter_mut().zip(metrics) {
                if let Some(v) = v {
                    mo.push(v);
                }
            }
        }
        for c in cells {
            let idx = def.indices(c.cell);
            let mut f = vec![c.cell.to_string()];
            f.extend(def.params.iter().zip(&idx).map(|(p, &i)| p.text(i)));
            f.push(c.controller.clone());
            f.push(c.admissible.to_string());
            f.push(c.runs.to_string());
            f.push(c.errors.to_string());
            f.push(
                c.moments[settle]
                    .stats()
                    .map(|s| s.n)
                    .unwrap_or(0)
                    .to_string(),
            );
            for mo in &c.moments {
                match mo.stats() {
                    Some(s) => {
                        f.extend([s.mean, s.std, s.ci95_lo, s.ci95_hi].map(|v| format!("{v}")))
                    }
                    None => f.extend(std::iter::repeat_n(String::new(), 4)),
                }
            }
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
    ensure_dir(out)?;
    let _lock = lock_dir(out)?;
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
            |_, rec, id, line| {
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
                        rec.get(1).unwrap_or("?")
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
