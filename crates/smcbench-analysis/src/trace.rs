//! `trace.csv`: one row per control sample, streamed to disk and renamed into place.
//!
//! Columns: those of the registry [`smcbench_sim::TRACE_COLUMNS`] (t \[s\], x \[m\], xdot
//! \[m/s\], force \[N\], x_meas \[m\], w \[m/s\], sigma \[m\], sigma_m \[m\], u_sm \[V\], u \[V\],
//! energy \[V·s\]: E up to the end of the sample's period), then
//! [`smcbench_sim::TRACE_TAIL`]: branch (on/off/modulated/init/invalid), sigma_m_updated (0/1)
//! and the run's seed.

use std::io::Write;

use smcbench_sim::{trace_values, Observer, Sample, TRACE_COLUMNS, TRACE_TAIL};

use crate::error::{Error, Result};
use crate::output::AtomicFile;

/// Streams samples to a CSV file; the first write error is kept and reported at the end.
pub struct CsvTrace {
    writer: csv::Writer<AtomicFile>,
    seed: u64,
    error: Option<csv::Error>,
}

impl CsvTrace {
    /// Starts `path` (atomically: it appears only on [`CsvTrace::finish`]) with the header.
    pub fn create(path: &std::path::Path, seed: u64) -> Result<Self> {
        let mut writer = csv::Writer::from_writer(AtomicFile::create(path)?);
        let header = TRACE_COLUMNS.iter().map(|c| c.name).chain(TRACE_TAIL);
        let error = writer.write_record(header).err();
        Ok(Self {
            writer,
            seed,
            error,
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
        let [t, x, xdot, force, x_meas, w, sigma, sigma_m, u_sm, u, energy] = trace_values(s);
        // one record through the serializer the numbers always took (shortest round-trip)
        let row = (
            (
                t, x, xdot, force, x_meas, w, sigma, sigma_m, u_sm, u, energy,
            ),
            s.branch.name(),
            s.sigma_m_updated as u8,
            self.seed,
        );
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

#[cfg(test)]
mod tests {
    use super::*;
    use smcbench_sim::{ControllerKind, Engine, ValidScenario};

    #[test]
    fn trace_csv_is_the_column_registry_row_by_row() {
        let mut s = ValidScenario::paper_default().into_inner();
        s.duration = 0.01;
        s.metrics.steady_from = 0.005;
        let vs = s.validate().unwrap();
        let mut samples: Vec<Sample> = Vec::new();
        Engine::new(&vs, ControllerKind::EsSosmc)
            .unwrap()
            .summarize(7, &mut samples);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trace.csv");
        write_trace(&path, 7, &samples).unwrap();
        let mut rd = csv::Reader::from_path(&path).unwrap();
        let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
        let want: Vec<&str> = TRACE_COLUMNS
            .iter()
            .map(|c| c.name)
            .chain(TRACE_TAIL)
            .collect();
        assert_eq!(header, want);
        let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
        assert_eq!(rows.len(), samples.len());
        for (row, q) in rows.iter().zip(&samples) {
            let values: Vec<f64> = (0..TRACE_COLUMNS.len())
                .map(|i| row[i].parse().unwrap())
                .collect();
            // bit for bit: the text is the shortest round-trip of the registry's value
            assert_eq!(values, trace_values(q));
            assert_eq!(&row[TRACE_COLUMNS.len()], q.branch.name());
            assert_eq!(
                &row[TRACE_COLUMNS.len() + 1],
                if q.sigma_m_updated { "1" } else { "0" }
            );
            assert_eq!(&row[TRACE_COLUMNS.len() + 2], "7");
        }
    }
}
