//! Merging the outputs of a sweep's shards into one directory.

use std::io::Write;
use std::path::Path;

use super::results::{csv_line, read_rows, Bits};
use crate::error::{Error, Result};
use crate::output::{write_atomic, AtomicFile, OutputDir};
use crate::sweep::grid::Row;
use crate::sweep::{claim_sweep_dir, finalize, sweep_output, CellAgg, Manifest};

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
