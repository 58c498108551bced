//! `results.csv`: one row per (cell, seed), appended as runs finish, each row with one write
//! system call, so a sweep killed at any moment leaves only complete rows (a torn last line
//! after a machine crash is cut off on resume); read back through one checked reader
//! ([`read_results`], the rules in `sweep/rows.rs`).

use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::Path;

use crate::arg::Arg;
use crate::error::{Error, Result};
use crate::sweep::grid::Row;
use crate::sweep::rows::{check_row, is_diverged, parse_row, Bad, FactsCache};
use crate::sweep::Manifest;

/// One bit per item.
pub(super) struct Bits(Vec<u64>);

impl Bits {
    pub(super) fn new(n: u64) -> Self {
        Self(vec![0; n.div_ceil(64) as usize])
    }
    /// Sets bit `i`; returns whether it was set before.
    pub(super) fn set(&mut self, i: u64) -> bool {
        let (w, b) = ((i / 64) as usize, i % 64);
        let was = self.0[w] >> b & 1 == 1;
        self.0[w] |= 1 << b;
        was
    }
    pub(super) fn get(&self, i: u64) -> bool {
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
pub(super) struct Columns {
    at: HashMap<String, usize>,
    names: Vec<String>,
    /// The column after the last one asked for: a row's fields are mostly asked for in the
    /// header's order, so this is usually the next one, found without hashing its name.
    next: std::cell::Cell<usize>,
}

impl Columns {
    fn of(header: &[String]) -> Self {
        Self {
            at: header
                .iter()
                .enumerate()
                .map(|(i, h)| (h.clone(), i))
                .collect(),
            names: header.to_vec(),
            next: std::cell::Cell::new(0),
        }
    }

    /// The position of column `name`.
    fn index(&self, name: &str) -> Option<usize> {
        let guess = self.next.get();
        let i = if self.names.get(guess).is_some_and(|n| n == name) {
            guess
        } else {
            *self.at.get(name)?
        };
        self.next.set(i + 1);
        Some(i)
    }

    pub(super) fn get<'r>(&self, rec: &'r csv::StringRecord, name: &str) -> Option<&'r str> {
        self.index(name).and_then(|i| rec.get(i))
    }
}

/// The length of `f` up to and including its last line end (0 when it has none), found by
/// reading backwards from the end in blocks, so a torn last line is found without reading the
/// whole file.
pub(super) fn complete_len(f: &mut File, path: &Path) -> Result<u64> {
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
pub(super) fn read_row(
    m: &Manifest,
    cols: &Columns,
    rec: &csv::StringRecord,
    facts: &mut FactsCache,
) -> std::result::Result<(u64, Row), (Option<usize>, String)> {
    let def = &m.sweep;
    let field = |name: &str| cols.get(rec, name).unwrap_or("");
    let at = |b: Bad| (b.column.and_then(|c| cols.index(&c).map(|i| i + 1)), b.what);
    let row = parse_row(def, m.cells, field).map_err(at)?;
    let gain = m.custom_plant.as_ref().map(|p| p.nominal.gain);
    let f = facts.get(def, row.cell, m.controller.as_deref(), gain);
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
pub(super) fn read_rows(
    path: &Path,
    m: &Manifest,
    each: impl FnMut(&ResultRow, &csv::StringRecord) -> Result<()>,
    truncate: bool,
) -> Result<()> {
    read_rows_of(path, m, 0..u64::MAX, each, truncate)
}

/// [`read_rows`] of the rows whose `cell` field is a number in `cells`: a row with another
/// cell number is skipped unread (one whose cell field is not a number is read, and so
/// refused). The aggregation reads `results.csv` once per chunk of cells, and checks each
/// row in full in the pass of its own chunk, not in every pass.
pub(super) fn read_rows_of(
    path: &Path,
    m: &Manifest,
    cells: std::ops::Range<u64>,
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
    let cell_at = cols.index("cell");
    let mut facts = FactsCache::default();
    let mut rec = csv::StringRecord::new();
    while rdr.read_record(&mut rec).map_err(csv_err)? {
        let cell = cell_at.and_then(|i| rec.get(i)?.parse::<u64>().ok());
        if cell.is_some_and(|c| !cells.contains(&c)) {
            continue;
        }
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
pub(super) fn check_item(path: &Path, m: &Manifest, seen: &mut Bits, r: &ResultRow) -> Result<()> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_set_once_and_report_a_second_set() {
        let mut b = Bits::new(130);
        for i in [0, 63, 64, 129] {
            assert!(!b.get(i));
            assert!(!b.set(i), "{i} first");
            assert!(b.set(i), "{i} again");
            assert!(b.get(i));
        }
        assert_eq!((0..130).filter(|&i| b.get(i)).count(), 4);
    }

    #[test]
    fn a_csv_line_quotes_what_needs_it_and_ends_the_line() {
        let f = |v: &[&str]| {
            String::from_utf8(csv_line(
                &v.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
            ))
            .unwrap()
        };
        assert_eq!(f(&["a", "1"]), "a,1\n");
        assert_eq!(f(&["a,b", "say \"x\"", ""]), "\"a,b\",\"say \"\"x\"\"\",\n");
        assert_eq!(f(&["two\nlines"]), "\"two\nlines\"\n");
    }
}
