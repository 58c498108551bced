//! `smcbench bench`: the library's measurements, printed.

use smcbench_analysis::bench::bench;
use smcbench_analysis::fmt::num;

use crate::cli::BenchArgs;
use crate::error::Result;
use crate::table::count;

/// Runs the command.
pub fn run(a: BenchArgs) -> Result<()> {
    let out = bench(a.quick)?;
    let (threads, reps) = (out.threads, out.reps);
    let (runs_per_s_1, runs_per_s_all, step_ns, accuracy_m) = (
        out.runs_per_s_1,
        out.runs_per_s_all,
        out.step_ns,
        out.accuracy_m,
    );
    if a.json {
        return super::print_json(&out);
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
    super::print_out(&text)
}
