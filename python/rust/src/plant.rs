//! Python plants: a `smcbench.Plant` (its ODE `f(t, y, u, d)` a Python callable) as a
//! library `PlantModel`, integrated by the library's fixed-step RK4 like every ODE plant.

use std::sync::Arc;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use smcbench_analysis::CustomPlant;
use smcbench_sim::plants::{Nominal, PlantModel, MAX_DIM};
use smcbench_sim::{ScenarioError, ValidScenario};

use crate::arrays::f64_array;
use crate::contender::Failure;

/// A `smcbench.Plant` read once into Rust: the callables and the checked numbers.
#[derive(Clone)]
pub(crate) struct PyPlant {
    name: String,
    f: Arc<Py<PyAny>>,
    force: Option<Arc<Py<PyAny>>>,
    /// f takes the disturbance d as a fourth argument.
    takes_d: bool,
    y0: Vec<f64>,
    position: usize,
    velocity: usize,
    nominal: Nominal,
    failure: Failure,
}

fn bad(field: &str, what: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("Plant {field}: {what}"))
}

/// The plant of a `smcbench.Plant` object (its attributes, checked: ValueError naming the
/// field otherwise), its failures reported to `failure`.
pub(crate) fn plant_of(obj: &Bound<'_, PyAny>, failure: &Failure) -> PyResult<PyPlant> {
    let f = obj.getattr("f")?;
    if !f.is_callable() {
        return Err(bad("f", "allowed a callable f(t, y, u, d) -> dy"));
    }
    let y0: Vec<f64> = obj
        .getattr("y0")?
        .extract()
        .map_err(|_| bad("y0", "allowed a sequence of floats"))?;
    if !(2..=MAX_DIM).contains(&y0.len()) {
        return Err(bad(
            "y0",
            format!("{} state variables: allowed 2 ..= {MAX_DIM}", y0.len()),
        ));
    }
    if let Some((i, v)) = y0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(bad(
            &format!("y0[{i}]"),
            format!("{v}: allowed a finite number"),
        ));
    }
    let index = |field: &str| -> PyResult<usize> {
        let v: i64 = obj
            .getattr(field)?
            .extract()
            .map_err(|_| bad(field, "allowed an integer index into y"))?;
        if v < 0 || v as usize >= y0.len() {
            return Err(bad(
                field,
                format!("{v} is out of range: allowed 0 ..= {}", y0.len() - 1),
            ));
        }
        Ok(v as usize)
    };
    let (position, velocity) = (index("position")?, index("velocity")?);
    let number = |field: &str| -> PyResult<f64> {
        obj.getattr(field)?
            .extract::<f64>()
            .map_err(|_| bad(field, "allowed a float"))
    };
    let nominal = Nominal {
        mass: number("mass")?,
        gain: number("gain")?,
        lag: number("lag")?,
        feedforward: number("feedforward")?,
    };
    // the library's rule, in Python's words
    if let Some((field, v, allowed)) = nominal.problem() {
        return Err(bad(
            field,
            format!("{v} is out of range: allowed {allowed}"),
        ));
    }
    let name: String = obj
        .getattr("name")?
        .extract()
        .map_err(|_| bad("name", "allowed a str"))?;
    if name.trim().is_empty() {
        return Err(bad("name", "allowed a non-empty name"));
    }
    let force = obj.getattr("force")?;
    let force = if force.is_none() {
        None
    } else if force.is_callable() {
        Some(Arc::new(force.unbind()))
    } else {
        return Err(bad(
            "force",
            "allowed None or a callable force(y, u) -> float",
        ));
    };
    let takes_d: bool = obj.getattr("takes_d")?.extract()?;
    Ok(PyPlant {
        name,
        f: Arc::new(f.unbind()),
        force,
        takes_d,
        y0,
        position,
        velocity,
        nominal,
        failure: failure.clone(),
    })
}

/// Checks a `smcbench.Plant` as its constructor is called (ValueError naming the field).
#[pyfunction]
pub(crate) fn check_plant(plant: &Bound<'_, PyAny>) -> PyResult<()> {
    plant_of(plant, &Failure::default()).map(|_| ())
}

impl PyPlant {
    /// The library's plant of this one, for every scenario whose `plant.x0` is where it
    /// starts (the settling band is a fraction of |reference − x0|: a plant that starts
    /// elsewhere would be measured against the wrong step).
    pub(crate) fn custom(self) -> CustomPlant {
        CustomPlant::new(move |s: &ValidScenario| {
            if !self.takes_d {
                let d = &s.disturbance;
                let acting = [
                    ("disturbance.coulomb", d.coulomb),
                    ("disturbance.viscous", d.viscous),
                    ("disturbance.cogging", d.cogging),
                    ("disturbance.constant", d.constant),
                    ("disturbance.random", d.random),
                ];
                if let Some((key, v)) = acting.into_iter().find(|(_, v)| *v != 0.0) {
                    return Err(ScenarioError::invalid(
                        key,
                        smcbench_sim::scenario::compact(v),
                        "0 for a Python plant f(t, y, u), which takes no disturbance d (give f a fourth argument d, or set the scenario's disturbance to 0)",
                    ));
                }
            }
            let start = self.y0[self.position];
            if start != s.plant.x0 {
                return Err(ScenarioError::invalid_relative(
                    "plant.x0",
                    smcbench_sim::scenario::compact(s.plant.x0),
                    format!(
                        "the Python plant's start y0[{}] = {} (the settling band is a fraction of |reference - plant.x0|)",
                        self.position,
                        smcbench_sim::scenario::compact(start)
                    ),
                    &["reference"],
                ));
            }
            Ok(self.clone())
        })
    }

    fn fail(&self, e: PyErr) {
        self.failure.fail(e);
    }
}

impl PlantModel for PyPlant {
    fn name(&self) -> &str {
        &self.name
    }

    fn dim(&self) -> usize {
        self.y0.len()
    }

    /// One call of f with the GIL held; an exception or a wrong answer is kept (and raised
    /// when the call returns) and the state set non-finite, which stops the run.
    fn derivative(&self, t: f64, y: &[f64], u: f64, d: f64, dy: &mut [f64]) {
        if self.failure.failed() {
            dy.fill(f64::NAN);
            return;
        }
        let n = y.len();
        let out: PyResult<Vec<f64>> = Python::with_gil(|py| {
            let arr = f64_array(py, y)?;
            let f = self.f.bind(py);
            let r = if self.takes_d {
                f.call1((t, arr, u, d))?
            } else {
                f.call1((t, arr, u))?
            };
            r.extract::<Vec<f64>>().map_err(|_| {
                bad(
                    "f",
                    format!(
                        "returned {} at t = {t}: allowed a sequence of {n} floats",
                        r.repr().map(|s| s.to_string()).unwrap_or_default()
                    ),
                )
            })
        });
        match out {
            Ok(v) if v.len() == n => dy.copy_from_slice(&v),
            Ok(v) => {
                self.fail(bad(
                    "f",
                    format!(
                        "returned {} values at t = {t}: allowed {n} (len(y0))",
                        v.len()
                    ),
                ));
                dy.fill(f64::NAN);
            }
            Err(e) => {
                self.fail(e);
                dy.fill(f64::NAN);
            }
        }
    }

    fn nominal(&self) -> Nominal {
        self.nominal
    }

    fn initial(&self, _x0: f64, _v0: f64, y: &mut [f64]) {
        y.copy_from_slice(&self.y0);
    }

    fn position(&self, y: &[f64]) -> f64 {
        y[self.position]
    }

    fn velocity(&self, y: &[f64]) -> f64 {
        y[self.velocity]
    }

    fn force(&self, y: &[f64], u: f64) -> f64 {
        let Some(force) = &self.force else {
            return self.nominal.gain * u;
        };
        if self.failure.failed() {
            return f64::NAN;
        }
        let out = Python::with_gil(|py| {
            let arr = f64_array(py, y)?;
            force.bind(py).call1((arr, u))?.extract::<f64>()
        });
        out.unwrap_or_else(|e| {
            self.fail(e);
            f64::NAN
        })
    }
}
