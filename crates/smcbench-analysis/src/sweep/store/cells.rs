//! `cells.csv`: per-cell counts (runs, errors, settled and, as its last column, diverged) and
//! the mean, std and 95 % CI of every metric over the cell's completed runs (a diverged run
//! is left out; only `diverged_at` is averaged over the diverged ones), written atomically
//! at the end. A cell without a completed run has empty means.

use std::path::Path;

use smcbench_sim::METRICS;

use super::results::{check_item, csv_line, read_rows_of, Bits};
use crate::error::{Error, Result};
use crate::output::write_atomic;
use crate::stats::Moments;
use crate::sweep::grid::Row;
use crate::sweep::rows::{diverged_in, of_diverged};
use crate::sweep::Manifest;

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
        self.add_run(!row.error.is_empty(), &row.metrics);
    }

    /// [`CellAgg::add`] of a run that failed (`failed`) or gave `metrics` (registry order,
    /// `None` where undefined).
    fn add_run(&mut self, failed: bool, metrics: &[Option<f64>]) {
        self.runs += 1;
        if failed {
            self.errors += 1;
            return;
        }
        let diverged = diverged_in(metrics);
        self.diverged += diverged as u64;
        for ((k, mo), v) in METRICS.iter().zip(&mut self.moments).zip(metrics) {
            if diverged && !of_diverged(k.exists) {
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

/// The runs of one chunk of cells as the aggregation holds them: per run its id, whether it
/// failed and where its metrics start in one flat array (no row with its strings is kept:
/// ≈ 280 bytes a run, not the ≈ 530 of a parsed row), and each cell's controller and
/// admissibility once, from its run of the lowest id (its first seed, as the rows sorted by
/// id give it: a failed row may name no controller, so the rows of a cell need not agree).
#[derive(Default)]
struct Chunk {
    runs: Vec<(u64, bool, usize)>,
    metrics: Vec<Option<f64>>,
    heads: std::collections::HashMap<u64, (u64, String, bool)>,
}

impl Chunk {
    fn push(&mut self, id: u64, cell: u64, row: &Row) {
        self.runs
            .push((id, !row.error.is_empty(), self.metrics.len()));
        self.metrics.extend_from_slice(&row.metrics);
        let head = self
            .heads
            .entry(cell)
            .or_insert((u64::MAX, String::new(), false));
        if id < head.0 {
            *head = (id, row.controller.clone(), row.admissible);
        }
    }

    /// The chunk's cells, each aggregated in seed order.
    fn cells(mut self, seeds: u64) -> Vec<CellAgg> {
        self.runs.sort_unstable_by_key(|r| r.0);
        let n = METRICS.len();
        let mut cells: Vec<CellAgg> = Vec::new();
        for &(id, failed, at) in &self.runs {
            let cell = id / seeds;
            if cells.last().is_none_or(|c| c.cell != cell) {
                let (_, controller, admissible) = self.heads.remove(&cell).unwrap_or_default();
                cells.push(CellAgg::new(cell, controller, admissible));
            }
            let metrics = &self.metrics[at..at + n];
            cells
                .last_mut()
                .expect("pushed above")
                .add_run(failed, metrics);
        }
        cells
    }
}

/// The largest number of rows held at once while aggregating (cells are aggregated in
/// chunks of whole cells, each chunk in seed order, so cells.csv does not depend on the
/// order in which rows were written, and memory does not grow with the number of runs).
/// 2¹⁷ runs of about 280 bytes each ([`Chunk`]): ≈ 37 MB at most (2²⁰ parsed rows held a
/// 10⁶-run sweep whole, at 390 MB resident), at the price of one read of `results.csv` per
/// chunk; a pass parses and checks only its chunk's rows (the others are skipped by their
/// cell number), so each row is parsed once in all.
pub(super) const AGG_ROWS: u64 = 1 << 17;

/// The largest number of cells returned by [`finalize`] (for figures); `cells.csv` has all.
pub(super) const CELLS_RETURNED: u64 = 1 << 16;

/// Checks results.csv in `dir` against the manifest (every item exactly once), writes
/// `cells.csv`, and returns the aggregated cells (the first 65,536; all of them are in
/// `cells.csv`).
pub fn finalize(dir: &Path, m: &Manifest) -> Result<Vec<CellAgg>> {
    finalize_in_chunks(dir, m, AGG_ROWS)
}

/// [`finalize`] holding at most about `rows` runs at once (at least one cell): the same
/// `cells.csv` for every `rows`. For tests of the passes over `results.csv`; use `finalize`.
#[doc(hidden)]
pub fn finalize_in_chunks(dir: &Path, m: &Manifest, rows: u64) -> Result<Vec<CellAgg>> {
    let rpath = dir.join("results.csv");
    let def = &m.sweep;
    let mut seen = Bits::new(m.items_total);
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
    let chunk = (rows / def.seeds).max(1);
    let mut kept = Vec::new();
    let mut c0 = 0;
    loop {
        let c1 = (c0 + chunk).min(m.cells);
        // the last pass also reads the rows of no chunk (a cell number past the grid), which
        // are refused
        let read = if c1 == m.cells { c0..u64::MAX } else { c0..c1 };
        let mut chunk_runs = Chunk::default();
        read_rows_of(
            &rpath,
            m,
            read,
            |r, _| {
                // each row is checked (and counted) in the pass of its own chunk
                check_item(&rpath, m, &mut seen, r)?;
                let cell = r.id / def.seeds;
                if cell >= c0 && cell < c1 {
                    chunk_runs.push(r.id, cell, &r.row);
                }
                Ok(())
            },
            false,
        )?;
        let cells = chunk_runs.cells(def.seeds);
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
        if c0 >= m.cells {
            break;
        }
    }
    let missing = m.item_ids().filter(|&id| !seen.get(id)).count();
    if missing > 0 {
        return Err(Error::Failed(format!(
            "{}: {missing} of {} runs are missing; resume the sweep to run them",
            rpath.display(),
            m.items
        )));
    }
    write_atomic(&dir.join("cells.csv"), &out)?;
    Ok(kept)
}
