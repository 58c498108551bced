//! # smcbench-sim
//!
//! The software rig: plants, disturbances, sensor, the fixed-rate closed loop, metrics and
//! scenarios. Data flows one way: scenario → engine (plant ⇄ controller) → trace → metrics.

pub mod disturbance;
pub mod plant;
pub mod rng;
pub mod scenario;
pub mod setup;
pub mod sweep;

pub use scenario::{ControllerKind, Scenario, ScenarioError, DEFAULT_SCENARIO};
pub mod engine;
pub mod metrics;
pub mod sensor;

pub use engine::{integrator_accuracy, Engine, Observer, RunSummary, Sample};
pub use metrics::Metrics;
