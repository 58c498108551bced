//! `plant.kind = "pendulum"`: a single-link arm under gravity driven by a torque actuator
//! with a first-order lag (docs/model.md §2.3), θ from the downward vertical, state
//! y = (θ, ω, τ):
//!
//! ```text
//! J ω̇ = τ − m g l sin θ + d(θ, ω, t)        μ τ̇ = K u − τ
//! ```
//!
//! d is the scenario's `[disturbance]` as a torque (friction, cogging, load, random torque,
//! in N·m and rad). Gravity's torque depends on the position, a
//! nonlinearity the voice coil does not have: the nominal model the surface is designed on
//! (J θ̈ = τ, no gravity) departs from the true plant along the trajectory, by its stiffness
//! m g l cos θ: what robustness studies need. With μ = 0 the torque is K·u at once.

use serde::{Deserialize, Serialize};

use super::{check, sin_range, Nominal, PlantModel};
use crate::disturbance::DisturbanceBound;
use crate::scenario::ScenarioError;

/// `[pendulum]`: the arm and its actuator. Every key has a default (an arm whose nominal
/// model is close to the paper's voice coil in scale).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PendulumSection {
    /// Inertia about the pivot J \[kg·m²\]. Default 0.5.
    pub inertia: f64,
    /// Mass m \[kg\]. Default 1.0.
    pub mass: f64,
    /// Distance l of the centre of mass from the pivot \[m\]. Default 0.5.
    pub length: f64,
    /// Gravitational acceleration g \[m/s²\]. Default 9.81.
    pub gravity: f64,
    /// Actuator gain K \[N·m/V\]. Default 3.0.
    pub gain: f64,
    /// Actuator time constant μ \[s\]; 0 removes the lag. Default 1.2e-3.
    pub lag: f64,
    /// Constant feedforward voltage u_ff added to the controller's output \[V\]. Default 0.
    pub feedforward: f64,
}

/// The unit of each key of `[pendulum]`.
pub const UNITS: &[(&str, &str)] = &[
    ("pendulum.inertia", "kg·m²"),
    ("pendulum.mass", "kg"),
    ("pendulum.length", "m"),
    ("pendulum.gravity", "m/s²"),
    ("pendulum.gain", "N·m/V"),
    ("pendulum.lag", "s"),
    ("pendulum.feedforward", "V"),
];

impl Default for PendulumSection {
    fn default() -> Self {
        Self {
            inertia: 0.5,
            mass: 1.0,
            length: 0.5,
            gravity: 9.81,
            gain: 3.0,
            lag: 1.2e-3,
            feedforward: 0.0,
        }
    }
}

impl PendulumSection {
    /// m·g·l \[N·m\].
    fn weight_torque(&self) -> f64 {
        self.mass * self.gravity * self.length
    }
}

impl PlantModel for PendulumSection {
    fn name(&self) -> &str {
        "pendulum"
    }

    fn dim(&self) -> usize {
        3
    }

    #[inline]
    fn derivative(&self, _t: f64, y: &[f64], u: f64, d: f64, dy: &mut [f64]) {
        let (theta, omega) = (y[0], y[1]);
        let tau = if self.lag > 0.0 { y[2] } else { self.gain * u };
        dy[0] = omega;
        dy[1] = (tau - self.weight_torque() * libm::sin(theta) + d) / self.inertia;
        dy[2] = if self.lag > 0.0 {
            (self.gain * u - tau) / self.lag
        } else {
            0.0
        };
    }

    fn nominal(&self) -> Nominal {
        Nominal {
            mass: self.inertia,
            gain: self.gain,
            lag: self.lag,
            feedforward: self.feedforward,
        }
    }

    /// At x0 with the actuator at rest: τ = 0 (the arm hangs at θ = 0 unloaded).
    fn initial(&self, x0: f64, v0: f64, y: &mut [f64]) {
        y[0] = x0;
        y[1] = v0;
        y[2] = 0.0;
    }

    fn settle(&self, y: &mut [f64], u: f64) {
        if self.lag == 0.0 {
            y[2] = self.gain * u;
        }
    }

    /// The actuator torque τ \[N·m\].
    fn force(&self, y: &[f64], _u: f64) -> f64 {
        y[2]
    }

    /// Gravity less the feedforward's torque over the run's angles.
    fn disturbance_bound(
        &self,
        x_min: f64,
        x_max: f64,
        _v_max: f64,
        _u_max: f64,
    ) -> Option<DisturbanceBound> {
        let (lo, hi) = sin_range(x_min, x_max);
        let ff = self.gain * self.feedforward;
        let w = self.weight_torque();
        let gravity_residual = (w * lo - ff).abs().max((w * hi - ff).abs());
        Some(DisturbanceBound {
            gravity_residual,
            total: gravity_residual,
            ..DisturbanceBound::ZERO
        })
    }

    fn check(&self) -> Result<(), ScenarioError> {
        let pos = |k: &str, v: f64| check(k, v, "(0, inf)", v > 0.0);
        let nonneg = |k: &str, v: f64| check(k, v, "[0, inf)", v >= 0.0);
        pos("pendulum.inertia", self.inertia)?;
        nonneg("pendulum.mass", self.mass)?;
        nonneg("pendulum.length", self.length)?;
        check("pendulum.gravity", self.gravity, "any finite number", true)?;
        pos("pendulum.gain", self.gain)?;
        nonneg("pendulum.lag", self.lag)?;
        check(
            "pendulum.feedforward",
            self.feedforward,
            "any finite number",
            true,
        )
    }
}
