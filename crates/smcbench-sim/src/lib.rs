//! # smcbench-sim
//!
//! The software rig: plants, disturbances, sensor, the fixed-rate closed loop, metrics and
//! scenarios. Data flows one way: scenario → engine (plant ⇄ controller) → trace → metrics.
//!
//! ```
//! use smcbench_sim::{ControllerKind, Engine, ValidScenario};
//!
//! let scenario = ValidScenario::paper_default();              // the paper's experiment
//! let engine = Engine::new(&scenario, ControllerKind::EsSosmc)?;
//! let summary = engine.summarize(1, &mut ());                 // seed 1, no trace kept
//! assert!(summary.energy < 0.8 && summary.settling_time.is_some());
//! # Ok::<(), smcbench_sim::ScenarioError>(())
//! ```
//!
//! Many seeds of one engine: [`Engine::run_many`] runs them 8 at a time in SIMD lanes
//! ([`batch`]), each bit for bit the single run:
//!
//! ```
//! # use smcbench_sim::{ControllerKind, Engine, ValidScenario};
//! let engine = Engine::new(&ValidScenario::paper_default(), ControllerKind::Tsm)?;
//! let seeds: Vec<u64> = (1..=10).collect();
//! let runs = engine.run_many(&seeds);
//! assert_eq!(format!("{:?}", runs[2]), format!("{:?}", engine.run(3, &mut ())));
//! # Ok::<(), smcbench_sim::ScenarioError>(())
//! ```

pub mod batch;
pub mod controllers;
pub mod disturbance;
pub mod engine;
pub mod fft;
pub mod kernels;
pub mod lanes;
pub mod metrics;
pub mod plant;
pub mod plants;
pub mod rng;
pub mod scenario;
pub mod sections;
pub mod sensor;
pub mod summary;
pub mod trace;

pub use controllers::{ControllerKind, LoopParts};
pub use engine::{
    integrator_accuracy, DynController, Engine, Observer, RemoteLoop, RunSummary, Sample, Stopped,
};
pub use metrics::Metrics;
pub use scenario::{Provenance, Related, Scenario, ScenarioError, ValidScenario, DEFAULT_SCENARIO};
pub use summary::{steady_start, Exists, Facts, MetricDef, Undefined, METRICS};
pub use trace::{trace_values, TraceColumn, TRACE_COLUMNS, TRACE_TAIL};
