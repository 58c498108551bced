//! `smcbench config`: print the default scenario, or a loaded and overridden one.

use crate::cli::ConfigArgs;
use crate::error::Result;

/// Prints the embedded default verbatim (with its comments), or the resolved scenario when a
/// file, overrides or a seed are given: the merged result, every key with its unit comment.
/// Either output loads back to the same scenario.
pub fn run(a: ConfigArgs) -> Result<()> {
    let s = &a.scenario;
    if s.scenario.is_none() && s.overrides.is_empty() && s.seed.is_none() {
        super::print_out(smcbench_sim::DEFAULT_SCENARIO)
    } else {
        // the printed scenario is for any controller: every built-in one must build from it
        let v = super::load_scenario(s)?;
        v.check_every_loop()?;
        super::print_out(&v.to_annotated_toml())
    }
}
