//! `smcbench sweep` and `smcbench merge`: grids over scenario keys × seeds at scale.
//!
//! Files in `--out DIR`:
//! - `manifest.json`: the sweep definition, base scenario, seeds, shard and tool version,
//!   written before the first run; `--resume` checks that it matches.
//! - `results.csv`: one row per (cell, seed), appended as runs finish, each row with one write
//!   system call, so a sweep killed at any moment leaves only complete rows (a torn last line
//!   after a machine crash is cut off on resume).
//! - `cells.csv`: per-cell mean, std and 95 % CI of every metric, written atomically at the end.
//! - for 2-D sweeps over two ranges: heat maps `map-energy`, `map-settling_time`, `map-ss_rms`
//!   (SVG + PNG), inadmissible or invalid cells marked grey.

use std::collections::HashMap;
use std::fs::OpenOptions;
use std::io::{IsTerminal, Read, Seek, SeekFrom, Write};
use std::path::Path;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use smcbench_analysis::Moments;
use smcbench_sim::sweep::{shard_items, Param, Row, SweepDef, METRICS};

use crate::cli::{MergeArgs, SweepArgs};
use crate::error::{CliError, Result};
use crate::output::{ensure_dir, write_atomic};
use crate::plot::{self, Heatmap};

/// `manifest.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Tool version that made the sweep.
    pub version: String,
    /// The definition.
    pub sweep: SweepDef,
    /// (I, N) when sharded.
    pub shard: Option<(u64, u64)>,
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
}

impl Manifest {
    fn new(def: &SweepDef, shard: Option<(u64, u64)>) -> Self {
        let total = def.items();
        let items = match shard {
            Some((i, n)) => shard_items(total, i, n).count() as u64,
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
        }
    }

    fn item_ids(&self) -> Box<dyn Iterator<Item = u64>> {
        match self.shard {
            Some((i, n)) => Box::new(shard_items(self.items_total, i, n)),
            None => Box::new(0..self.items_total),
        }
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

fn parse_shard(s: &str) -> Result<(u64, u64)> {
    let bad = || CliError::bad(format!("--shard {s}: expected I/N with 1 <= I <= N"));
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (u64, u64) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if i == 0 || n == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

fn csv_line(fields: &[String]) -> Vec<u8> {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::with_capacity(256));
    let _ = w.write_record(fields);
    w.into_inner().unwrap_or_default()
}

/// Reads results.csv: cuts a torn last line, returns the rows' raw lines via `each`.
fn read_rows(
    path: &Path,
    header: &[String],
    mut each: impl FnMut(&csv::StringRecord, u64) -> Result<()>,
    seeds: u64,
    base_seed: u64,
    truncate: bool,
) -> Result<()> {
    let mut f = OpenOptions::new().read(true).write(truncate).open(path)?;
    let mut text = Vec::new();
    f.read_to_end(&mut text)?;
    let complete = match text.iter().rposition(|&b| b == b'\n') {
        Some(p) => p + 1,
        None => 0,
    };
    if complete < text.len() && truncate {
        f.set_len(complete as u64)?;
        f.seek(SeekFrom::End(0))?;
    }
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(&text[..complete]);
    let got: Vec<String> = rdr
        .headers()
        .map_err(|e| CliError::fail(format!("{}: {e}", path.display())))?
        .iter()
        .map(String::from)
        .collect();
    if got != header {
        return Err(CliError::bad(format!(
            "{}: its columns do not match this sweep's; use another --out",
            path.display()
        )));
    }
    for rec in rdr.records() {
        let rec = rec.map_err(|e| CliError::fail(format!("{}: {e}", path.display())))?;
        let cell: u64 = rec
            .get(0)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| CliError::fail(format!("{}: bad cell field", path.display())))?;
        let seed: u64 = rec
            .get(1)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| CliError::fail(format!("{}: bad seed field", path.display())))?;
        let j = seed.wrapping_sub(base_seed);
        if j >= seeds {
            return Err(CliError::fail(format!(
                "{}: seed {seed} is not one of this sweep's",
                path.display()
            )));
        }
        each(&rec, cell * seeds + j)?;
    }
    Ok(())
}

fn progress(total: u64) -> ProgressBar {
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) =
        ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} runs, {per_sec}, eta {eta}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// Runs the command.
pub fn run(a: SweepArgs) -> Result<()> {
    let scenario = super::load_scenario(&a.scenario)?;
    let params = a
        .params
        .iter()
        .map(|p| Param::parse(p))
        .collect::<std::result::Result<Vec<_>, _>>()?;
    for p in &params {
        if p.key == "seed" {
            return Err(CliError::bad(format!("--param {}: the seed is not a grid key; use --seeds N (seeds seed, seed+1, ...) and --seed", p.spec)));
        }
        if !scenario.has_key(&p.path()) {
            return Err(CliError::bad(format!(
                "--param {}: `{}` is not a scenario key (see `smcbench config`)",
                p.spec, p.key
            )));
        }
    }
    if a.seeds == 0 || a.seeds > 1_000_000 {
        return Err(CliError::bad(format!(
            "--seeds {} is out of range: allowed 1 ..= 1000000",
            a.seeds
        )));
    }
    if let Some(t) = a.threads {
        if t == 0 || t > 1024 {
            return Err(CliError::bad(format!(
                "--threads {t} is out of range: allowed 1 ..= 1024"
            )));
        }
    }
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    let def = SweepDef {
        params,
        seeds: a.seeds,
        base_seed: scenario.seed,
        scenario,
    };
    if def.items() > 1u64 << 36 {
        return Err(CliError::bad(format!(
            "the grid has {} runs: allowed at most 2^36",
            def.items()
        )));
    }
    let manifest = Manifest::new(&def, shard);
    ensure_dir(&a.out)?;
    let mpath = a.out.join("manifest.json");
    let rpath = a.out.join("results.csv");
    if rpath.exists() && !a.resume {
        return Err(CliError::bad(format!(
            "{} exists: pass --resume to finish that sweep, or choose another --out",
            rpath.display()
        )));
    }
    if a.resume && mpath.exists() {
        let old: serde_json::Value = serde_json::from_slice(&std::fs::read(&mpath)?)
            .map_err(|e| CliError::bad(format!("{}: {e}", mpath.display())))?;
        let new = serde_json::to_value(&manifest).map_err(|e| CliError::fail(e.to_string()))?;
        if old != new {
            let differs: Vec<&str> = ["version", "sweep", "shard", "seeds"]
                .into_iter()
                .filter(|k| old.get(k) != new.get(k))
                .collect();
            return Err(CliError::bad(format!(
                "--resume: {} describes another sweep ({} differ)",
                mpath.display(),
                differs.join(", ")
            )));
        }
    } else {
        write_atomic(
            &mpath,
            &serde_json::to_vec_pretty(&manifest).map_err(|e| CliError::fail(e.to_string()))?,
        )?;
    }
    let mut done = Bits::new(manifest.items_total);
    let mut already = 0u64;
    if rpath.exists() {
        read_rows(
            &rpath,
            &manifest.columns,
            |_, id| {
                if done.set(id) {
                    return Err(CliError::fail(format!(
                        "{}: item {id} appears twice",
                        rpath.display()
                    )));
                }
                already += 1;
                Ok(())
            },
            def.seeds,
            def.base_seed,
            true,
        )?;
    } else {
        write_atomic(&rpath, &csv_line(&manifest.columns))?;
    }
    let todo: Vec<u64> = manifest.item_ids().filter(|&id| !done.get(id)).collect();
    let threads = a.threads.unwrap_or_else(rayon::current_num_threads);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::fail(e.to_string()))?;
    let mut file = OpenOptions::new().append(true).open(&rpath)?;
    let bar = progress(todo.len() as u64);
    let start = Instant::now();
    let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<u8>>(1024);
    let written = std::thread::scope(|scope| -> Result<u64> {
        let def = &def;
        let todo = &todo;
        let pool = &pool;
        scope.spawn(move || {
            pool.install(|| {
                todo.par_iter().for_each_with(tx, |tx, &id| {
                    let line = csv_line(&def.run_item(id).fields());
                    let _ = tx.send(line);
                })
            })
        });
        let mut n = 0u64;
        for line in rx {
            file.write_all(&line)?;
            n += 1;
            bar.inc(1);
        }
        Ok(n)
    })?;
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    finalize(&a.out, &manifest)?;
    println!(
        "smcbench sweep: {} cells x {} seeds = {} runs{}; {} run now in {:.2} s ({:.0} runs/s on {threads} threads), {} were already done",
        manifest.cells,
        def.seeds,
        manifest.items_total,
        shard.map(|(i, n)| format!(" (shard {i}/{n}: {} runs)", manifest.items)).unwrap_or_default(),
        written,
        secs,
        written as f64 / secs.max(1e-9),
        already
    );
    println!(
        "wrote {0}/results.csv, {0}/cells.csv, {0}/manifest.json",
        a.out.display()
    );
    Ok(())
}

/// Per cell: controller, admissible flag, counts and moments (in seed order).
struct CellAgg {
    controller: String,
    admissible: bool,
    errors: u64,
    runs: u64,
    moments: Vec<Moments>,
}

/// One row while aggregating: id, controller, admissible, error?, metrics.
type ChunkRow = (u64, String, bool, bool, Vec<Option<f64>>);

/// The largest number of rows held at once while aggregating (cells are aggregated in
/// chunks of whole cells, each chunk in seed order, so cells.csv does not depend on the
/// order in which rows were written, and memory does not grow with the number of runs).
const AGG_ROWS: u64 = 1 << 20;

/// Checks results.csv against the manifest (every item exactly once), writes cells.csv and,
/// for complete 2-D range grids, the heat maps.
fn finalize(dir: &Path, m: &Manifest) -> Result<()> {
    let rpath = dir.join("results.csv");
    let def = &m.sweep;
    let np = def.params.len();
    let mut seen = Bits::new(m.items_total);
    read_rows(
        &rpath,
        &m.columns,
        |_, id| {
            if seen.set(id) {
                Err(CliError::fail(format!(
                    "{}: item {id} appears twice",
                    rpath.display()
                )))
            } else {
                Ok(())
            }
        },
        def.seeds,
        def.base_seed,
        false,
    )?;
    let missing = m.item_ids().filter(|&id| !seen.get(id)).count();
    if missing > 0 {
        return Err(CliError::fail(format!(
            "{}: {missing} of {} runs are missing; run again with --resume",
            rpath.display(),
            m.items
        )));
    }
    let mut header: Vec<String> = vec!["cell".into()];
    header.extend(def.params.iter().map(|p| p.key.clone()));
    header.extend(["controller", "admissible", "runs", "errors", "settled"].map(String::from));
    for k in METRICS {
        for s in ["mean", "std", "ci95_lo", "ci95_hi"] {
            header.push(format!("{k}_{s}"));
        }
    }
    let mut out = csv_line(&header);
    let settle = METRICS
        .iter()
        .position(|k| *k == "settling_time")
        .expect("settling_time is a metric");
    let chunk = (AGG_ROWS / def.seeds).max(1);
    let mut maps: HashMap<u64, CellAgg> = HashMap::new();
    let want_maps = m.shard.is_none()
        && np == 2
        && def.params.iter().all(|p| {
            p.spec
                .split_once('=')
                .is_some_and(|(_, r)| r.split(':').count() == 3)
                && p.values.len() >= 2
        });
    let mut c0 = 0;
    while c0 < m.cells {
        let c1 = (c0 + chunk).min(m.cells);
        // (cell, seed index) -> (controller, admissible, error?, metrics)
        let mut rows: Vec<ChunkRow> = Vec::new();
        read_rows(
            &rpath,
            &m.columns,
            |rec, id| {
                let cell = id / def.seeds;
                if cell >= c0 && cell < c1 {
                    let metrics = (0..METRICS.len())
                        .map(|k| rec.get(5 + np + k).and_then(|v| v.parse::<f64>().ok()))
                        .collect();
                    rows.push((
                        id,
                        rec.get(2 + np).unwrap_or("").to_string(),
                        rec.get(3 + np) == Some("true"),
                        !rec.get(4 + np).unwrap_or("").is_empty(),
                        metrics,
                    ));
                }
                Ok(())
            },
            def.seeds,
            def.base_seed,
            false,
        )?;
        rows.sort_by_key(|r| r.0);
        let mut cells: Vec<(u64, CellAgg)> = Vec::new();
        for (id, controller, admissible, error, metrics) in rows {
            let cell = id / def.seeds;
            if cells.last().is_none_or(|(c, _)| *c != cell) {
                cells.push((
                    cell,
                    CellAgg {
                        controller,
                        admissible,
                        errors: 0,
                        runs: 0,
                        moments: vec![Moments::default(); METRICS.len()],
                    },
                ));
            }
            let agg = &mut cells.last_mut().expect("pushed above").1;
            agg.runs += 1;
            agg.errors += error as u64;
            for (mo, v) in agg.moments.iter_mut().zip(metrics) {
                if let Some(v) = v {
                    mo.push(v);
                }
            }
        }
        for (cell, c) in cells {
            let idx = def.indices(cell);
            let mut f = vec![cell.to_string()];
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
            if want_maps {
                maps.insert(cell, c);
            }
        }
        c0 = c1;
    }
    write_atomic(&dir.join("cells.csv"), &out)?;
    if want_maps && maps.len() as u64 == m.cells {
        heat_maps(dir, def, &maps)?;
    }
    Ok(())
}

fn heat_maps(dir: &Path, def: &SweepDef, cells: &HashMap<u64, CellAgg>) -> Result<()> {
    let (px, py) = (&def.params[0], &def.params[1]);
    let xs: Vec<f64> = (0..px.values.len()).filter_map(|i| px.number(i)).collect();
    let ys: Vec<f64> = (0..py.values.len()).filter_map(|i| py.number(i)).collect();
    if xs.len() != px.values.len() || ys.len() != py.values.len() {
        return Ok(());
    }
    let maps = [
        ("energy", "mean energy E [V s]"),
        ("settling_time", "mean settling time [s]"),
        ("ss_rms", "mean steady-state RMS error [m]"),
    ];
    for (key, label) in maps {
        let k = METRICS.iter().position(|m| *m == key).expect("a metric");
        let z: Vec<Vec<f64>> = (0..ys.len())
            .map(|iy| {
                (0..xs.len())
                    .map(|ix| {
                        let cell = (ix * ys.len() + iy) as u64;
                        match cells.get(&cell) {
                            Some(c) if c.errors == 0 => {
                                c.moments[k].stats().map(|s| s.mean).unwrap_or(f64::NAN)
                            }
                            _ => f64::NAN,
                        }
                    })
                    .collect()
            })
            .collect();
        let marked: Vec<Vec<bool>> = (0..ys.len())
            .map(|iy| {
                (0..xs.len())
                    .map(|ix| {
                        cells
                            .get(&((ix * ys.len() + iy) as u64))
                            .is_some_and(|c| !c.admissible)
                    })
                    .collect()
            })
            .collect();
        let h = Heatmap {
            title: format!(
                "{label} over {} seeds, scenario \"{}\", seeds from {}",
                def.seeds, def.scenario.name, def.base_seed
            ),
            x_label: px.key.clone(),
            y_label: py.key.clone(),
            z_label: label.into(),
            xs: xs.clone(),
            ys: ys.clone(),
            z,
            masked_label: "invalid or never settled".into(),
            marked,
            marked_label: "inadmissible (eq:2:1:8-10)".into(),
            diverging: false,
            overlay: Vec::new(),
            size: (1000, 760),
        };
        write_atomic(
            &dir.join(format!("map-{key}.svg")),
            plot::svg(&h)?.as_bytes(),
        )?;
        write_atomic(&dir.join(format!("map-{key}.png")), &plot::png(&h)?)?;
    }
    Ok(())
}

/// `smcbench merge DIR… --out DIR`.
pub fn merge(a: MergeArgs) -> Result<()> {
    let mut manifests = Vec::new();
    for d in &a.dirs {
        let p = d.join("manifest.json");
        let text = std::fs::read(&p).map_err(|e| CliError::bad(format!("{}: {e}", p.display())))?;
        let m: Manifest = serde_json::from_slice(&text)
            .map_err(|e| CliError::bad(format!("{}: {e}", p.display())))?;
        let v: serde_json::Value = serde_json::from_slice(&text)
            .map_err(|e| CliError::bad(format!("{}: {e}", p.display())))?;
        manifests.push((m, v));
    }
    let first = manifests[0].0.clone();
    let key = |v: &serde_json::Value| (v.get("sweep").cloned(), v.get("version").cloned());
    let first_key = key(&manifests[0].1);
    for ((_, v), d) in manifests.iter().zip(&a.dirs) {
        if key(v) != first_key {
            return Err(CliError::bad(format!(
                "{}: a different sweep (definition or version) than {}",
                d.display(),
                a.dirs[0].display()
            )));
        }
    }
    let mut merged = first.clone();
    merged.shard = None;
    merged.items = merged.items_total;
    let def = &merged.sweep;
    ensure_dir(&a.out)?;
    let mut seen = Bits::new(merged.items_total);
    let mut out = csv_line(&merged.columns);
    for d in &a.dirs {
        let rpath = d.join("results.csv");
        read_rows(
            &rpath,
            &merged.columns,
            |rec, id| {
                if seen.set(id) {
                    return Err(CliError::bad(format!(
                        "{}: run {id} (cell {}, seed {}) is doubled across the inputs",
                        rpath.display(),
                        id / def.seeds,
                        rec.get(1).unwrap_or("?")
                    )));
                }
                let fields: Vec<String> = rec.iter().map(String::from).collect();
                out.extend(csv_line(&fields));
                Ok(())
            },
            def.seeds,
            def.base_seed,
            false,
        )?;
    }
    let missing: Vec<u64> = (0..merged.items_total)
        .filter(|&id| !seen.get(id))
        .collect();
    if !missing.is_empty() {
        let first: Vec<String> = missing
            .iter()
            .take(5)
            .map(|id| {
                format!(
                    "cell {} seed {}",
                    id / def.seeds,
                    def.base_seed.wrapping_add(id % def.seeds)
                )
            })
            .collect();
        return Err(CliError::bad(format!(
            "{} of {} runs are missing from the inputs (first: {})",
            missing.len(),
            merged.items_total,
            first.join(", ")
        )));
    }
    write_atomic(
        &a.out.join("manifest.json"),
        &serde_json::to_vec_pretty(&merged).map_err(|e| CliError::fail(e.to_string()))?,
    )?;
    write_atomic(&a.out.join("results.csv"), &out)?;
    finalize(&a.out, &merged)?;
    println!(
        "smcbench merge: {} runs from {} directories, none missing or doubled; wrote {}",
        merged.items_total,
        a.dirs.len(),
        a.out.display()
    );
    Ok(())
}
