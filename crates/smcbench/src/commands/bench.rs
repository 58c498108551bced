//! `smcbench bench`: the library's measurements, printed.

use serde::Serialize;
use smcbench_analysis::bench::{bench, BenchOutput};
use smcbench_analysis::fmt::num;

use crate::cli::BenchArgs;
use crate::error::Result;
use crate::table::count;

/// The ratios to a reference implementation's time for one run, measured in the same sitting
/// (`--reference-ms`): what the speed goals are stated in.
#[derive(Debug, Serialize)]
struct Reference {
    /// The reference's time for one 1 s default run \[ms\].
    c_ms: f64,
    /// One ES-SOSMC run here over the reference's (below 1: faster); null without an
    /// ES-SOSMC run time.
    run_ratio: Option<f64>,
    /// Monte Carlo runs per second on one thread over the reference's 1000 / c_ms.
    runs_per_s_1_ratio: f64,
    /// Monte Carlo runs per second per thread, all threads, over the reference's.
    runs_per_s_all_per_thread_ratio: f64,
}

impl Reference {
    fn of(out: &BenchOutput, c_ms: f64) -> Self {
        let c_runs_per_s = 1000.0 / c_ms;
        Self {
            c_ms,
            run_ratio: out.run_ms.get("es-sosmc").map(|ms| ms / c_ms),
            runs_per_s_1_ratio: out.runs_per_s_1 / c_runs_per_s,
            runs_per_s_all_per_thread_ratio: out.runs_per_s_all
                / out.threads.max(1) as f64
                / c_runs_per_s,
        }
    }
}

/// Runs the command.
pub fn run(a: BenchArgs) -> Result<()> {
    let out = bench(a.quick)?;
    let reference = a.reference_ms.map(|c| Reference::of(&out, c));
    let (threads, reps) = (out.threads, out.reps);
    let (runs_per_s_1, runs_per_s_all, step_ns, accuracy_m) = (
        out.runs_per_s_1,
        out.runs_per_s_all,
        out.step_ns,
        out.accuracy_m,
    );
    if a.json {
        #[derive(Serialize)]
        struct WithReference<'a> {
            #[serde(flatten)]
            bench: &'a BenchOutput,
            #[serde(skip_serializing_if = "Option::is_none")]
            reference: Option<&'a Reference>,
        }
        return super::print_json(&WithReference {
            bench: &out,
            reference: reference.as_ref(),
        });
    }
    let mut text = String::new();
    text += &format!(
        "smcbench bench on {} ({}), smcbench {}\n",
        out.machine,
        count(threads as u64, "thread", "threads"),
        out.version
    );
    for (k, v) in &out.run_ms {
        text += &format!(
            "  1 s default run, {k:<9} {} ms (median of {reps})\n",
            num(*v)
        );
    }
    text += &format!(
        "  single runs, 1 thread     {} runs/s (one at a time)\n",
        num(out.single_runs_per_s_1)
    );
    text += &format!(
        "  Monte Carlo, 1 thread     {} runs/s ({} runs per batch in SIMD lanes, {})\n",
        num(runs_per_s_1),
        out.lanes,
        out.simd
    );
    text += &format!(
        "  Monte Carlo, {:<13}{} runs/s ({:.2}x)\n",
        count(threads as u64, "thread", "threads"),
        num(runs_per_s_all),
        out.speedup
    );
    text += &format!(
        "  ES-SOSMC step             {} ns (estimator + detector + law)\n",
        num(step_ns)
    );
    text += &format!(
        "  integrator accuracy       {} m max |dx| at {} per sample\n",
        num(accuracy_m),
        count(out.substeps as u64, "substep", "substeps")
    );
    let h = &out.halving_m;
    text += &format!(
        "  step halving (no noise)   {} / {} / {} m at 1 / 2 / 4 substeps (ratios {:.1}, {:.1})\n",
        num(h[0].1),
        num(h[1].1),
        num(h[2].1),
        h[0].1 / h[1].1,
        h[1].1 / h[2].1
    );
    if let Some(r) = &reference {
        text += &format!(
            "  against the reference     {} ms a run: one run {}x its time, Monte Carlo {:.2}x its runs/s on 1 thread, {:.2}x per thread on {}\n",
            num(r.c_ms),
            r.run_ratio.map_or("-".into(), |v| format!("{v:.2}")),
            r.runs_per_s_1_ratio,
            r.runs_per_s_all_per_thread_ratio,
            count(threads as u64, "thread", "threads")
        );
    }
    super::print_out(&text)
}
