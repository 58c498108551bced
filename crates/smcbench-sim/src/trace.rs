//! The columns of a run's trace, once: `trace.csv` (smcbench-analysis), Python's
//! `run(...).trace` and `smcbench.TRACE_COLUMNS` take their names, units and values from
//! [`TRACE_COLUMNS`], in its order, then the [`TRACE_TAIL`] columns.

use crate::engine::Sample;

/// A numeric column of a trace: one value per control sample.
#[derive(Clone, Copy, Debug)]
pub struct TraceColumn {
    /// Its name (the header of `trace.csv`, the key of Python's trace).
    pub name: &'static str,
    /// Its SI unit.
    pub unit: &'static str,
    /// What it is.
    pub meaning: &'static str,
    /// Its value at a sample.
    pub value: fn(&Sample) -> f64,
}

/// The numeric columns, in trace order.
pub const TRACE_COLUMNS: [TraceColumn; 11] = [
    TraceColumn {
        name: "t",
        unit: "s",
        meaning: "time k·T_s",
        value: |s| s.t,
    },
    TraceColumn {
        name: "x",
        unit: "m",
        meaning: "true position",
        value: |s| s.x,
    },
    TraceColumn {
        name: "xdot",
        unit: "m/s",
        meaning: "true velocity",
        value: |s| s.xdot,
    },
    TraceColumn {
        name: "force",
        unit: "N",
        meaning: "coil force v",
        value: |s| s.force,
    },
    TraceColumn {
        name: "x_meas",
        unit: "m",
        meaning: "measured position",
        value: |s| s.x_meas,
    },
    TraceColumn {
        name: "w",
        unit: "m/s",
        meaning: "velocity estimate",
        value: |s| s.w,
    },
    TraceColumn {
        name: "sigma",
        unit: "m",
        meaning: "sliding variable",
        value: |s| s.sigma,
    },
    TraceColumn {
        name: "sigma_m",
        unit: "m",
        meaning: "last extreme value sigma_M",
        value: |s| s.sigma_m,
    },
    TraceColumn {
        name: "u_sm",
        unit: "V",
        meaning: "sliding-mode control",
        value: |s| s.u_sm,
    },
    TraceColumn {
        name: "u",
        unit: "V",
        meaning: "total input u_sm + u_gr",
        value: |s| s.u,
    },
    TraceColumn {
        name: "energy",
        unit: "V s",
        meaning: "E up to the end of the sample's period",
        value: |s| s.energy,
    },
];

/// The columns after the numeric ones: the branch of the law that fired
/// (on/off/modulated/init/invalid), whether σ_M was updated (0/1) and the run's seed.
pub const TRACE_TAIL: [&str; 3] = ["branch", "sigma_m_updated", "seed"];

/// The numeric values of `s`, in the order of [`TRACE_COLUMNS`].
#[inline]
pub fn trace_values(s: &Sample) -> [f64; 11] {
    TRACE_COLUMNS.map(|c| (c.value)(s))
}

/// The index of the numeric column `name`.
pub fn trace_column(name: &str) -> Option<usize> {
    TRACE_COLUMNS.iter().position(|c| c.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use smcbench_core::Branch;

    #[test]
    fn each_column_reads_its_own_field_and_names_are_distinct() {
        // every field a distinct value: a column reading another field shows
        let s = Sample {
            k: 7,
            t: 1.0,
            x: 2.0,
            xdot: 3.0,
            force: 4.0,
            x_meas: 5.0,
            w: 6.0,
            sigma: 7.0,
            sigma_m: 8.0,
            u_sm: 9.0,
            u: 10.0,
            energy: 11.0,
            branch: Branch::On,
            sigma_m_updated: true,
        };
        assert_eq!(
            trace_values(&s),
            [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0]
        );
        let mut names: Vec<&str> = TRACE_COLUMNS.iter().map(|c| c.name).collect();
        names.extend(TRACE_TAIL);
        let n = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), n);
        assert_eq!(trace_column("x_meas"), Some(4));
        assert_eq!(trace_column("nope"), None);
    }
}
