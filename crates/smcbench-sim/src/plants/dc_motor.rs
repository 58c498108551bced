//! `plant.kind = "dc-motor"`: the position θ of a DC motor with armature inductance and
//! back-EMF (docs/model.md §2.2), its parameters referred to the output shaft (a geared motor),
//! state y = (θ, ω, i):
//!
//! ```text
//! J ω̇ = K_t i + d(θ, ω, t)        L i̇ = u − R i − K_e ω
//! ```
//!
//! d is the scenario's `[disturbance]` as a torque (its viscous and Coulomb friction −b ω −
//! τ_c tanh(ω/ω_s), cogging, constant load τ_L and random torque, in N·m and rad). The
//! current lags the voltage by L/R, and the back-EMF makes the lag's input depend on the
//! speed: the actuator lag depends on the state. With L = 0 the current is algebraic,
//! i = (u − K_e ω)/R. The nominal model of the design is J θ̈ = v, (L/R) v̇ = (K_t/R) u − v
//! (back-EMF and friction left to the disturbance).

use serde::{Deserialize, Serialize};

use super::{check, Nominal, PlantModel};
use crate::disturbance::DisturbanceBound;
use crate::scenario::ScenarioError;

/// `[dc_motor]`: the motor's parameters, referred to the output shaft. Every key has a
/// default (a geared motor whose nominal model is close to the paper's voice coil in scale,
/// so that the default experiment runs on it as it is).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DcMotorSection {
    /// Inertia J \[kg·m²\]. Default 0.5.
    pub inertia: f64,
    /// Torque constant K_t \[N·m/A\]. Default 3.0.
    pub torque_constant: f64,
    /// Back-EMF constant K_e \[V·s/rad\]. Default 3.0 (= K_t in SI units).
    pub back_emf: f64,
    /// Armature resistance R \[Ω\]. Default 1.0.
    pub resistance: f64,
    /// Armature inductance L \[H\]; 0: the current follows the voltage at once. Default 1.2e-3.
    pub inductance: f64,
    /// Constant feedforward voltage u_ff added to the controller's output \[V\]. Default 0.
    pub feedforward: f64,
}

/// The unit of each key of `[dc_motor]`.
pub const UNITS: &[(&str, &str)] = &[
    ("dc_motor.inertia", "kg·m²"),
    ("dc_motor.torque_constant", "N·m/A"),
    ("dc_motor.back_emf", "V·s/rad"),
    ("dc_motor.resistance", "Ω"),
    ("dc_motor.inductance", "H"),
    ("dc_motor.feedforward", "V"),
];

impl Default for DcMotorSection {
    fn default() -> Self {
        Self {
            inertia: 0.5,
            torque_constant: 3.0,
            back_emf: 3.0,
            resistance: 1.0,
            inductance: 1.2e-3,
            feedforward: 0.0,
        }
    }
}

impl DcMotorSection {
    /// The current with L = 0.
    #[inline]
    fn current(&self, u: f64, omega: f64) -> f64 {
        (u - self.back_emf * omega) / self.resistance
    }
}

impl PlantModel for DcMotorSection {
    fn name(&self) -> &str {
        "dc-motor"
    }

    fn dim(&self) -> usize {
        3
    }

    #[inline]
    fn derivative(&self, _t: f64, y: &[f64], u: f64, d: f64, dy: &mut [f64]) {
        let omega = y[1];
        let i = if self.inductance > 0.0 {
            y[2]
        } else {
            self.current(u, omega)
        };
        dy[0] = omega;
        dy[1] = (self.torque_constant * i + d) / self.inertia;
        dy[2] = if self.inductance > 0.0 {
            (u - self.resistance * i - self.back_emf * omega) / self.inductance
        } else {
            0.0
        };
    }

    fn nominal(&self) -> Nominal {
        Nominal {
            mass: self.inertia,
            gain: self.torque_constant / self.resistance,
            lag: self.inductance / self.resistance,
            feedforward: self.feedforward,
        }
    }

    /// At rest the current is 0 (no torque: the motor holds x0 against no load).
    fn initial(&self, x0: f64, v0: f64, y: &mut [f64]) {
        y[0] = x0;
        y[1] = v0;
        y[2] = if self.inductance > 0.0 {
            0.0
        } else {
            self.current(0.0, v0)
        };
    }

    fn settle(&self, y: &mut [f64], u: f64) {
        if self.inductance == 0.0 {
            y[2] = self.current(u, y[1]);
        }
    }

    /// The motor torque K_t·i \[N·m\].
    fn force(&self, y: &[f64], _u: f64) -> f64 {
        self.torque_constant * y[2]
    }

    /// The back-EMF as a viscous torque K_t·K_e/R·ω of the nominal model, and the
    /// feedforward's torque.
    fn disturbance_bound(
        &self,
        _x_min: f64,
        _x_max: f64,
        v_max: f64,
        _u_max: f64,
    ) -> Option<DisturbanceBound> {
        let viscous = self.torque_constant * self.back_emf / self.resistance * v_max;
        let gravity_residual = (self.torque_constant / self.resistance * self.feedforward).abs();
        Some(DisturbanceBound {
            viscous,
            gravity_residual,
            total: viscous + gravity_residual,
            ..DisturbanceBound::ZERO
        })
    }

    fn check(&self) -> Result<(), ScenarioError> {
        let pos = |k: &str, v: f64| check(k, v, "(0, inf)", v > 0.0);
        let nonneg = |k: &str, v: f64| check(k, v, "[0, inf)", v >= 0.0);
        pos("dc_motor.inertia", self.inertia)?;
        pos("dc_motor.torque_constant", self.torque_constant)?;
        nonneg("dc_motor.back_emf", self.back_emf)?;
        pos("dc_motor.resistance", self.resistance)?;
        nonneg("dc_motor.inductance", self.inductance)?;
        check(
            "dc_motor.feedforward",
            self.feedforward,
            "any finite number",
            true,
        )
    }
}
