//! Progress reports and thread pools for the long calls.

/// How far a long call is.
#[derive(Clone, Copy, Debug)]
pub struct Progress<'a> {
    /// What is running (`compare`, a robustness variant's id, `sweep`).
    pub phase: &'a str,
    /// Units done so far (seeds or runs).
    pub done: u64,
    /// Units in this phase.
    pub total: u64,
}

/// The largest thread count accepted.
pub const MAX_THREADS: usize = 1024;

/// Runs `f` on a pool of `threads` workers (`None`: the global pool, all cores).
pub fn in_pool<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> crate::Result<T> {
    match threads {
        None => Ok(f()),
        Some(t) if t == 0 || t > MAX_THREADS => Err(crate::Error::Analysis(
            crate::AnalysisError::new("threads", t as f64, format!("1 ..= {MAX_THREADS}")),
        )),
        Some(t) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|e| crate::Error::Failed(e.to_string()))?;
            Ok(pool.install(f))
        }
    }
}
