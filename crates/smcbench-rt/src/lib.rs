//! A real-time runner for a rig (Linux): the scenario's control loop at a fixed period with
//! absolute deadlines, against a [`Rig`] (your I/O: read the position, write the voltage),
//! with the safety a lab expects, and a log `smcbench replay` reads.
//!
//! - **Timing**: each period starts at an absolute time t₀ + k·T (`clock_nanosleep` with
//!   `TIMER_ABSTIME` on `CLOCK_MONOTONIC`), so the loop's own run time never accumulates as
//!   drift. Each period's wake-up lateness is logged; a period whose work (read, control,
//!   write) ends after the next period's start is a deadline miss. Optionally `SCHED_FIFO`,
//!   memory locking and a CPU of its own ([`Realtime`]), each reported when not permitted.
//! - **Safety**: the run stops, puts the output to zero ([`Rig::stop`]) and keeps the log on
//!   SIGINT, a position outside its limits, a command above the voltage limit, a non-finite
//!   position or command, a rig call that fails or takes longer than the watchdog.
//! - **The log** (`log.csv`): `t` (the period's nominal time k·T), `x_meas`, `u_sm`, `u`, as
//!   `trace.csv` has them (so `smcbench replay` reads it as it is), then `branch`, `t_read`
//!   and `t_write` (the rig's time stamps of the read and the write, s from the start),
//!   `lateness` (s) and `missed` (0/1).
//!
//! [`twin`] is a [`Rig`] for tests and demos: the simulated plant in another process
//! (`smcbench twin --socket PATH`), stepped by the runner's messages.

use std::io;
use std::time::Duration;

use serde::Serialize;
use smcbench_core::f32::{AnyController as AnyController32, ControlLoop as ControlLoop32};
use smcbench_core::{AnyController, ControlLoop, Step};
use smcbench_sim::{ControllerKind, ScenarioError, ValidScenario};

mod sys;
pub mod twin;

pub use sys::now;

/// A value from the rig with the time it was taken (the monotonic clock of [`now`], or the
/// rig's own clock mapped onto it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timed<T> {
    /// The value.
    pub value: T,
    /// When it was taken (or applied) \[monotonic time\].
    pub at: Duration,
}

impl<T> Timed<T> {
    /// `value`, stamped now (for a rig without time stamps of its own).
    pub fn now(value: T) -> Self {
        Self { value, at: now() }
    }
}

/// Your rig's I/O. The runner calls `read_position` then `write_voltage` once per period,
/// and `stop` once at the end, however the run ends.
///
/// A call must not block longer than the watchdog: the runner checks each call's duration
/// after it returns, but it cannot interrupt a call that never does, so give blocking I/O
/// a timeout of its own (a DAQ driver's read timeout, a socket's `set_read_timeout`).
pub trait Rig {
    /// The measured position \[m\] and when it was sampled.
    fn read_position(&mut self) -> Result<Timed<f64>, RigError>;
    /// Applies the voltage `u` \[V\]; when it was applied.
    fn write_voltage(&mut self, u: f64) -> Result<Duration, RigError>;
    /// Puts the output to zero and releases the rig (the runner's last call). The default
    /// writes 0 V.
    fn stop(&mut self) -> Result<(), RigError> {
        self.write_voltage(0.0).map(|_| ())
    }
}

/// A failed rig call.
#[derive(Debug)]
pub struct RigError(pub String);

impl std::fmt::Display for RigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RigError {}

impl From<io::Error> for RigError {
    fn from(e: io::Error) -> Self {
        Self(e.to_string())
    }
}

/// The limits of a run; leaving one stops it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Limits {
    /// The allowed positions \[m\]: [min, max].
    pub position: (f64, f64),
    /// The largest |u| commanded \[V\].
    pub voltage: f64,
    /// The longest a rig call may take.
    #[serde(serialize_with = "seconds")]
    pub watchdog: Duration,
}

fn seconds<S: serde::Serializer>(d: &Duration, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(d.as_secs_f64())
}

impl Limits {
    /// Checks the limits themselves.
    pub fn validate(&self) -> Result<(), String> {
        let (lo, hi) = self.position;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(format!(
                "position limits [{lo}, {hi}] m: need finite min < max"
            ));
        }
        if !(self.voltage.is_finite() && self.voltage > 0.0) {
            return Err(format!(
                "voltage limit {} V: allowed (0, inf)",
                self.voltage
            ));
        }
        if self.watchdog.is_zero() {
            return Err("watchdog 0 s: allowed > 0".into());
        }
        Ok(())
    }
}

/// What the process asks of the operating system before the loop; each is reported, and a
/// refusal (no permission) is a note, not an error: the run goes on without it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Realtime {
    /// `SCHED_FIFO` at this priority (1–99).
    pub fifo: Option<i32>,
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)`.
    pub lock_memory: bool,
    /// Pin the loop's thread to this CPU.
    pub cpu: Option<usize>,
}

impl Realtime {
    /// Applies what is asked to the calling thread; one line per request saying what it got.
    pub fn apply(&self) -> Vec<String> {
        let mut notes = Vec::new();
        let mut say = |what: String, r: io::Result<()>| {
            notes.push(match r {
                Ok(()) => format!("{what}: yes"),
                Err(e) => format!("{what}: not permitted here ({e}); running without it"),
            })
        };
        if let Some(p) = self.fifo {
            say(format!("SCHED_FIFO priority {p}"), sys::set_fifo(p));
        }
        if self.lock_memory {
            say("memory locked (mlockall)".into(), sys::lock_memory());
        }
        if let Some(c) = self.cpu {
            say(format!("pinned to CPU {c}"), sys::pin_to_cpu(c));
        }
        notes
    }
}

/// The scenario's control loop, in its `controller.precision`, as the simulator runs it.
#[derive(Clone, Debug)]
pub enum ScenarioLoop {
    /// Double precision.
    F64(ControlLoop<AnyController>),
    /// Single precision (each error rounded to f32 once, the step widened exactly).
    F32(ControlLoop32<AnyController32>),
}

impl ScenarioLoop {
    /// The loop of `kind` on `scenario`.
    pub fn new(scenario: &ValidScenario, kind: ControllerKind) -> Result<Self, ScenarioError> {
        // the engine builds and checks it the same way; its errors blame the scenario's keys
        smcbench_sim::Engine::new(scenario, kind)?;
        let parts = scenario.parts();
        let located = ScenarioError::from_param;
        Ok(match scenario.controller.precision {
            smcbench_sim::scenario::Precision::F64 => {
                Self::F64(kind.control_loop(parts).map_err(located)?)
            }
            smcbench_sim::scenario::Precision::F32 => {
                Self::F32(kind.control_loop_f32(parts).map_err(located)?)
            }
        })
    }

    /// One sample of the measured error.
    pub fn update(&mut self, e: f64) -> Step {
        match self {
            Self::F64(c) => c.update(e),
            Self::F32(c) => c.update(e as f32).cast::<f64>(),
        }
    }
}

/// The most periods one run logs (its log is allocated before the loop: 72 bytes a period,
/// 720 MB at the most; 1000 s at 10 kHz).
pub const MAX_PERIODS: u64 = 10_000_000;

/// What the runner needs besides the rig and the loop.
#[derive(Clone, Copy, Debug)]
pub struct Config {
    /// The control rate \[Hz\].
    pub rate: f64,
    /// Periods to run.
    pub samples: u64,
    /// The reference x_r \[m\]: e = x_meas − x_r.
    pub reference: f64,
    /// The feed-forward added to u_sm (the scenario's gravity compensation u_gr) \[V\].
    pub feedforward: f64,
    /// The limits.
    pub limits: Limits,
}

impl Config {
    /// Checks what the scenario asks of the runner: at most [`MAX_PERIODS`] periods.
    pub fn validate(&self) -> Result<(), String> {
        if self.samples > MAX_PERIODS {
            return Err(format!(
                "{} periods ({} s at {} Hz): the runner logs at most {MAX_PERIODS} in memory; shorten duration",
                self.samples,
                self.samples as f64 / self.rate,
                self.rate
            ));
        }
        self.limits.validate()
    }

    /// The runner's settings for `scenario`, with `limits`.
    pub fn of(scenario: &ValidScenario, limits: Limits) -> Self {
        Self {
            rate: scenario.sensor.rate,
            samples: scenario.samples(),
            reference: scenario.reference,
            feedforward: scenario.nominal().feedforward,
            limits,
        }
    }
}

/// One period of the log.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// The nominal time k·T \[s\].
    pub t: f64,
    /// The position read \[m\].
    pub x_meas: f64,
    /// The SM control \[V\].
    pub u_sm: f64,
    /// The command u = u_sm + u_gr \[V\].
    pub u: f64,
    /// The branch's code ([`smcbench_core::Branch::code`]).
    pub branch: i32,
    /// The read's time stamp \[s from the start\].
    pub t_read: f64,
    /// The write's time stamp \[s from the start\].
    pub t_write: f64,
    /// How late the period woke \[s\].
    pub lateness: f64,
    /// The period's work ended after the next period's start.
    pub missed: bool,
}

/// Why a run stopped early.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum StopReason {
    /// SIGINT (Ctrl-C).
    Interrupted,
    /// The position left its limits.
    PositionLimit {
        /// The position read \[m\].
        x: f64,
    },
    /// The command exceeded the voltage limit.
    VoltageLimit {
        /// The command \[V\].
        u: f64,
    },
    /// The position read is not finite.
    NonFinitePosition {
        /// What was read (as text: NaN and inf are not JSON numbers).
        x: String,
    },
    /// The command is not finite.
    NonFiniteControl {
        /// The command (as text).
        u: String,
    },
    /// A rig call took longer than the watchdog.
    Watchdog {
        /// `read_position` or `write_voltage`.
        call: &'static str,
        /// How long it took \[s\].
        took: f64,
    },
    /// A rig call failed.
    Rig {
        /// `read_position` or `write_voltage`.
        call: &'static str,
        /// The rig's error.
        error: String,
    },
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use smcbench_analysis::fmt::compact;
        match self {
            Self::Interrupted => f.write_str("interrupted (SIGINT)"),
            Self::PositionLimit { x } => write!(f, "the position {x} m left its limits"),
            Self::VoltageLimit { u } => write!(f, "the command {u} V exceeds the voltage limit"),
            Self::NonFinitePosition { x } => write!(f, "the rig read a non-finite position {x}"),
            Self::NonFiniteControl { u } => {
                write!(f, "the control computed a non-finite command {u}")
            }
            Self::Watchdog { call, took } => write!(
                f,
                "the rig's {call} took {} ms, longer than the watchdog",
                compact(took * 1e3)
            ),
            Self::Rig { call, error } => write!(f, "the rig's {call} failed: {error}"),
        }
    }
}

/// How a run ended early: at which period, why, and whether the output was put to zero.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stop {
    /// The period at which it stopped (the log has the periods before it).
    pub sample: u64,
    /// Why.
    pub reason: StopReason,
}

/// The lateness of the periods' wake-ups: statistics and a histogram.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Lateness {
    /// Periods run.
    pub periods: u64,
    /// Periods whose work ended after the next period's start.
    pub deadline_misses: u64,
    /// Smallest, mean, 99th percentile and largest wake-up lateness \[µs\] (null without
    /// periods).
    pub min_us: Option<f64>,
    /// Mean \[µs\].
    pub mean_us: Option<f64>,
    /// 99th percentile \[µs\].
    pub p99_us: Option<f64>,
    /// Largest \[µs\].
    pub max_us: Option<f64>,
    /// Counts per bin: `[lo, hi)` in µs, the last bin open.
    pub histogram: Vec<Bin>,
}

/// One histogram bin.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Bin {
    /// Lower edge \[µs\].
    pub from_us: f64,
    /// Upper edge \[µs\] (null: open).
    pub to_us: Option<f64>,
    /// Periods in the bin.
    pub count: u64,
}

/// The bins' edges \[µs\].
pub const BIN_EDGES_US: [f64; 9] = [0.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 10_000.0];

impl Lateness {
    /// The statistics of `rows`.
    pub fn of(rows: &[Row]) -> Self {
        let mut us: Vec<f64> = rows.iter().map(|r| r.lateness * 1e6).collect();
        us.sort_by(f64::total_cmp);
        let n = us.len();
        let mut histogram: Vec<Bin> = BIN_EDGES_US
            .iter()
            .enumerate()
            .map(|(i, &lo)| Bin {
                from_us: lo,
                to_us: BIN_EDGES_US.get(i + 1).copied(),
                count: 0,
            })
            .collect();
        for &v in &us {
            let i = BIN_EDGES_US.partition_point(|&e| e <= v).max(1) - 1;
            histogram[i].count += 1;
        }
        let at = |q: f64| us[((q * n as f64).ceil() as usize).clamp(1, n) - 1];
        Self {
            periods: n as u64,
            deadline_misses: rows.iter().filter(|r| r.missed).count() as u64,
            min_us: (n > 0).then(|| us[0]),
            mean_us: (n > 0).then(|| us.iter().sum::<f64>() / n as f64),
            p99_us: (n > 0).then(|| at(0.99)),
            max_us: (n > 0).then(|| us[n - 1]),
            histogram,
        }
    }

    /// The statistics and the histogram for a terminal.
    pub fn render(&self) -> String {
        let f = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.1}"));
        let mut out = format!(
            "{} periods, {} deadline misses; wake-up lateness min {} / mean {} / p99 {} / max {} µs\n",
            self.periods,
            self.deadline_misses,
            f(self.min_us),
            f(self.mean_us),
            f(self.p99_us),
            f(self.max_us)
        );
        let most = self
            .histogram
            .iter()
            .map(|b| b.count)
            .max()
            .unwrap_or(0)
            .max(1);
        for b in &self.histogram {
            let label = match b.to_us {
                Some(hi) => format!("{:>6} – {:<6} µs", b.from_us, hi),
                None => format!("{:>6} µs and more  ", b.from_us),
            };
            let bar = "#".repeat(((40 * b.count).div_ceil(most)) as usize);
            out += &format!("  {label} {:>8}  {bar}\n", b.count);
        }
        out
    }
}

/// A run's record: the log, how it ended, the timing.
#[derive(Clone, Debug)]
pub struct Record {
    /// One row per completed period.
    pub rows: Vec<Row>,
    /// Why it stopped early (none: it ran every period).
    pub stop: Option<Stop>,
    /// Whether the output was put to zero at the end (the error of [`Rig::stop`] if not).
    pub zeroed: Result<(), String>,
    /// The timing.
    pub lateness: Lateness,
}

/// Runs `control` against `rig` for `cfg.samples` periods (at most [`MAX_PERIODS`]: check
/// with [`Config::validate`]) or until a stop, and puts the output to zero at the end. SIGINT is caught for the run's duration (the process is not
/// killed: the loop stops at the next period).
pub fn run<R: Rig>(cfg: &Config, control: &mut ScenarioLoop, rig: &mut R) -> Record {
    // the log's memory up front: no allocation in the loop
    let mut rows = Vec::with_capacity(cfg.samples.min(MAX_PERIODS) as usize);
    let caught = sys::catch_sigint();
    // best effort: without it a normal thread wakes up to 50 µs late
    let _ = sys::tight_timer_slack();
    let period = Duration::from_secs_f64(1.0 / cfg.rate);
    // each release from k directly (no accumulated rounding): t₀ + round(k·10⁹/f_s) ns
    let release_of = |k: u64| Duration::from_nanos((k as f64 * 1e9 / cfg.rate).round() as u64);
    let ts = 1.0 / cfg.rate;
    let lim = cfg.limits;
    let t0 = now() + Duration::from_millis(1);
    let since = |t: Duration| t.saturating_sub(t0).as_secs_f64();
    let mut stop = None;
    for k in 0..cfg.samples.min(MAX_PERIODS) {
        let release = t0 + release_of(k);
        if let Err(e) = sys::sleep_until(release) {
            stop = Some((
                k,
                StopReason::Rig {
                    call: "clock_nanosleep",
                    error: e.to_string(),
                },
            ));
            break;
        }
        if caught.is_ok() && sys::interrupted() {
            stop = Some((k, StopReason::Interrupted));
            break;
        }
        let woke = now();
        let read = rig.read_position();
        let after_read = now();
        let x = match read {
            Ok(x) => x,
            Err(e) => {
                stop = Some((
                    k,
                    StopReason::Rig {
                        call: "read_position",
                        error: e.0,
                    },
                ));
                break;
            }
        };
        if after_read - woke > lim.watchdog {
            let took = (after_read - woke).as_secs_f64();
            stop = Some((
                k,
                StopReason::Watchdog {
                    call: "read_position",
                    took,
                },
            ));
            break;
        }
        if !x.value.is_finite() {
            stop = Some((
                k,
                StopReason::NonFinitePosition {
                    x: x.value.to_string(),
                },
            ));
            break;
        }
        if !(lim.position.0..=lim.position.1).contains(&x.value) {
            stop = Some((k, StopReason::PositionLimit { x: x.value }));
            break;
        }
        let step = control.update(x.value - cfg.reference);
        let u = step.u_sm + cfg.feedforward;
        if !u.is_finite() {
            stop = Some((k, StopReason::NonFiniteControl { u: u.to_string() }));
            break;
        }
        if u.abs() > lim.voltage {
            stop = Some((k, StopReason::VoltageLimit { u }));
            break;
        }
        let before_write = now();
        let written = rig.write_voltage(u);
        let done = now();
        let at = match written {
            Ok(at) => at,
            Err(e) => {
                stop = Some((
                    k,
                    StopReason::Rig {
                        call: "write_voltage",
                        error: e.0,
                    },
                ));
                break;
            }
        };
        if done - before_write > lim.watchdog {
            let took = (done - before_write).as_secs_f64();
            stop = Some((
                k,
                StopReason::Watchdog {
                    call: "write_voltage",
                    took,
                },
            ));
            break;
        }
        rows.push(Row {
            t: k as f64 * ts,
            x_meas: x.value,
            u_sm: step.u_sm,
            u,
            branch: step.branch.code(),
            t_read: since(x.at),
            t_write: since(at),
            lateness: woke.saturating_sub(release).as_secs_f64(),
            missed: done > release + period,
        });
    }
    let zeroed = rig.stop().map_err(|e| e.0);
    let lateness = Lateness::of(&rows);
    Record {
        rows,
        stop: stop.map(|(sample, reason)| Stop { sample, reason }),
        zeroed,
        lateness,
    }
}

/// The log's columns.
pub const LOG_COLUMNS: [&str; 10] = [
    "t", "x_meas", "u_sm", "u", "branch", "t_read", "t_write", "lateness", "missed", "seed",
];

/// Writes the log of `rows` to `path` (atomically: it appears complete or not at all), the
/// run's seed in every row as `trace.csv` has it.
pub fn write_log(path: &std::path::Path, rows: &[Row], seed: u64) -> smcbench_analysis::Result<()> {
    use std::io::Write;
    let file = smcbench_analysis::output::AtomicFile::create(path)?;
    let io = |e: csv::Error| smcbench_analysis::Error::io(path, e);
    let mut w = csv::Writer::from_writer(file);
    w.write_record(LOG_COLUMNS).map_err(io)?;
    for r in rows {
        w.serialize((
            r.t,
            r.x_meas,
            r.u_sm,
            r.u,
            r.branch,
            r.t_read,
            r.t_write,
            r.lateness,
            r.missed as u8,
            seed,
        ))
        .map_err(io)?;
    }
    let mut f = w
        .into_inner()
        .map_err(|e| smcbench_analysis::Error::io(path, e.error()))?;
    f.flush()
        .map_err(|e| smcbench_analysis::Error::io(path, e))?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(lateness_us: f64, missed: bool) -> Row {
        Row {
            t: 0.0,
            x_meas: 0.0,
            u_sm: 0.0,
            u: 0.0,
            branch: 0,
            t_read: 0.0,
            t_write: 0.0,
            lateness: lateness_us * 1e-6,
            missed,
        }
    }

    #[test]
    fn lateness_statistics_and_bins() {
        let rows: Vec<Row> = [5.0, 15.0, 15.0, 60.0, 20_000.0]
            .iter()
            .map(|&v| row(v, v > 100.0))
            .collect();
        let l = Lateness::of(&rows);
        assert_eq!(l.periods, 5);
        assert_eq!(l.deadline_misses, 1);
        assert_eq!(l.max_us, Some(20_000.0));
        assert_eq!(l.p99_us, Some(20_000.0));
        let counts: Vec<u64> = l.histogram.iter().map(|b| b.count).collect();
        assert_eq!(counts, [1, 2, 0, 1, 0, 0, 0, 0, 1]);
        assert_eq!(l.histogram.last().unwrap().to_us, None);
        assert!(l.render().contains("1 deadline misses"));
        // no periods: undefined, not zero
        let e = Lateness::of(&[]);
        assert_eq!((e.min_us, e.mean_us, e.max_us), (None, None, None));
    }

    #[test]
    fn limits_are_checked() {
        let ok = Limits {
            position: (-0.01, 0.03),
            voltage: 10.0,
            watchdog: Duration::from_millis(1),
        };
        assert!(ok.validate().is_ok());
        for bad in [
            Limits {
                position: (0.03, -0.01),
                ..ok
            },
            Limits {
                position: (f64::NAN, 0.0),
                ..ok
            },
            Limits { voltage: 0.0, ..ok },
            Limits {
                voltage: f64::INFINITY,
                ..ok
            },
            Limits {
                watchdog: Duration::ZERO,
                ..ok
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }
}
