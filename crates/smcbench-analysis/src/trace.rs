//! `trace.csv`: one row per control sample, streamed to disk and renamed into place.
//!
//! Columns: t \[s\], x \[m\], xdot \[m/s\], force \[N\], x_meas \[m\], w \[m/s\], sigma \[m\],
//! sigma_m \[m\], u_sm \[V\], u \[V\], energy \[V·s\] (E up to the end of the sample's period),
//! then branch (on/off/modulated/init/invalid), sigma_m_updated (0/1) and the run's seed.

use std::io::Write;

use serde::Serialize;
use smcbench_sim::{Observer, Sample};

use crate::error::{Error, Result};
use crate::output::AtomicFile;

/// One row of `trace.csv`.
#[derive(Serialize)]
struct TraceRow {
    t: f64,
    x: f64,
    xdot: f64,
    force: f64,
    x_meas: f64,
    w: f64,
    sigma: f64,
    sigma_m: f64,
    u_sm: f64,
    u: f64,
    energy: f64,
    branch: &'static str,
    sigma_m_updated: u8,
    seed: u64,
}

/// Streams samples to a CSV file; the first write error is kept and reported at the end.
pub struct CsvTrace {
    writer: csv::Writer<AtomicFile>,
    seed: u64,
    error: Option<csv::Error>,
}

impl CsvTrace {
    /// Starts `path` (atomically: it appears only on [`CsvTrace::finish`]).
    pub fn create(path: &std::path::Path, seed: u64) -> Result<Self> {
        Ok(Self {
            writer: csv::Writer::from_writer(AtomicFile::create(path)?),
            seed,
            error: None,
        })
    }

    /// Flushes and renames the file into place; the first write error is reported here
    /// (naming the file), and the temporary file is removed.
    pub fn finish(self) -> Result<()> {
        if let Some(e) = self.error {
            let target = self.writer.get_ref().target().to_path_buf();
            return Err(Error::io(&target, e));
        }
        let target = self.writer.get_ref().target().to_path_buf();
        let mut f = self
            .writer
            .into_inner()
            .map_err(|e| Error::io(&target, e.error()))?;
        f.flush().map_err(|e| Error::io(f.target(), e))?;
        f.commit()
    }
}

impl Observer for CsvTrace {
    fn sample(&mut self, s: &Sample) {
        if self.error.is_some() {
            return;
        }
        let row = TraceRow {
            t: s.t,
            x: s.x,
            xdot: s.xdot,
            force: s.force,
            x_meas: s.x_meas,
            w: s.w,
            sigma: s.sigma,
            sigma_m: s.sigma_m,
            u_sm: s.u_sm,
            u: s.u,
            energy: s.energy,
            branch: s.branch.name(),
            sigma_m_updated: s.sigma_m_updated as u8,
            seed: self.seed,
        };
        if let Err(e) = self.writer.serialize(row) {
            self.error = Some(e);
        }
    }
}

/// Writes a kept trace to `path` atomically.
pub fn write_trace(path: &std::path::Path, seed: u64, samples: &[Sample]) -> Result<()> {
    let mut t = CsvTrace::create(path, seed)?;
    for s in samples {
        t.sample(s);
    }
    t.finish()
}
