//! Python controllers: a callable `f(e, w) -> u` as a core controller, and the contenders of
//! `run` and `compare` (a built-in name or a callable).

use std::panic::resume_unwind;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::cancel::Cancelled;
use smcbench_analysis::{Contender, CustomController};
use smcbench_core::Surface;
use smcbench_core::{Branch, Controller as CoreController, Step};
use smcbench_sim::{ControllerKind, ScenarioError, ValidScenario};

/// A Python callable `f(e, w) -> u` as a core controller: called with the GIL held for every
/// sample (slow: about a microsecond per call instead of nanoseconds). Its output is clipped
/// to ±U; an exception or a non-finite output stops the call and is raised.
#[derive(Clone)]
pub(crate) struct PyController {
    name: String,
    f: Arc<Py<PyAny>>,
    amplitude: f64,
    surface: Surface,
    pub(crate) failed: Arc<AtomicBool>,
    error: Arc<Mutex<Option<PyErr>>>,
}

impl PyController {
    fn fail(&self, e: PyErr) {
        let mut slot = self.error.lock().unwrap_or_else(|p| p.into_inner());
        if slot.is_none() {
            *slot = Some(e);
        }
        self.failed.store(true, Ordering::SeqCst);
    }
}

impl CoreController for PyController {
    fn update(&mut self, e: f64, w: f64) -> Step {
        // a failed sample of another run, or Ctrl-C: stop the whole call now (the unwind is
        // caught by the call, which raises the error or KeyboardInterrupt)
        if self.failed.load(Ordering::Relaxed) {
            resume_unwind(Box::new(Cancelled));
        }
        let sigma = self.surface.eval(e, w);
        if !(e.is_finite() && w.is_finite() && sigma.is_finite()) {
            return Step::invalid(e, w, 0.0);
        }
        let out = Python::with_gil(|py| {
            self.f
                .bind(py)
                .call1((e, w))
                .and_then(|r| r.extract::<f64>())
        });
        match out {
            Ok(u) if u.is_finite() => {
                let c = u.clamp(-self.amplitude, self.amplitude);
                Step {
                    u_sm: c,
                    e,
                    w,
                    sigma,
                    sigma_m: 0.0,
                    branch: if c == u {
                        Branch::Continuous
                    } else {
                        Branch::Saturated
                    },
                    sigma_m_updated: false,
                    valid: true,
                }
            }
            Ok(u) => {
                self.fail(PyValueError::new_err(format!(
                    "controller {}: returned u = {} at e = {e}, w = {w}: allowed a finite number",
                    self.name,
                    smcbench_analysis::fmt::compact(u)
                )));
                Step::invalid(e, w, 0.0)
            }
            Err(err) => {
                self.fail(err);
                Step::invalid(e, w, 0.0)
            }
        }
    }

    fn reset(&mut self) {
        // a stateful callable object may offer reset(); it is called before each run
        let r = Python::with_gil(|py| {
            let f = self.f.bind(py);
            match f.getattr("reset") {
                Ok(m) if m.is_callable() => m.call0().map(|_| ()),
                _ => Ok(()),
            }
        });
        if let Err(e) = r {
            self.fail(e);
        }
    }

    fn amplitude(&self) -> f64 {
        self.amplitude
    }
}

/// A contender from a Python value: a built-in name, a callable, or `(name, callable)`.
pub(crate) enum PyContender {
    Builtin(ControllerKind),
    Python { name: String, f: Arc<Py<PyAny>> },
}

pub(crate) fn controller_names() -> String {
    ControllerKind::ALL.map(|k| k.name()).join(", ")
}

pub(crate) fn contender_of(v: &Bound<'_, PyAny>) -> PyResult<PyContender> {
    if let Ok(s) = v.extract::<String>() {
        return ControllerKind::parse(&s)
            .map(PyContender::Builtin)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "controller {s}: allowed {} or a Python callable f(e, w) -> u",
                    controller_names()
                ))
            });
    }
    if let Ok((name, f)) = v.extract::<(String, Bound<'_, PyAny>)>() {
        if f.is_callable() {
            return Ok(PyContender::Python {
                name,
                f: Arc::new(f.unbind()),
            });
        }
    }
    if v.is_callable() {
        let name = v
            .getattr("__name__")
            .and_then(|n| n.extract::<String>())
            .unwrap_or_else(|_| "python".into());
        return Ok(PyContender::Python {
            name,
            f: Arc::new(v.clone().unbind()),
        });
    }
    Err(PyValueError::new_err(format!(
        "controller {}: allowed {}, a Python callable f(e, w) -> u or (name, callable)",
        v.repr()?,
        controller_names()
    )))
}

/// The error slot shared by the Python controllers of one call.
#[derive(Clone, Default)]
pub(crate) struct Failure {
    pub(crate) failed: Arc<AtomicBool>,
    error: Arc<Mutex<Option<PyErr>>>,
}

impl Failure {
    pub(crate) fn controller(
        &self,
        name: &str,
        f: &Arc<Py<PyAny>>,
        s: &ValidScenario,
    ) -> Result<PyController, ScenarioError> {
        Ok(PyController {
            name: name.into(),
            f: f.clone(),
            amplitude: s.controller.amplitude,
            surface: s.parts().surface().map_err(ScenarioError::from_param)?,
            failed: self.failed.clone(),
            error: self.error.clone(),
        })
    }

    /// The contender of the Python law `f` named `name`, its failures reported here.
    pub(crate) fn contender(&self, name: &str, f: &Arc<Py<PyAny>>) -> Contender {
        let (fl, n, f) = (self.clone(), name.to_string(), f.clone());
        Contender::Custom(CustomController::new(name, move |s: &ValidScenario| {
            fl.controller(&n, &f, s)
        }))
    }

    /// Keeps `e` (the first error of the call) and raises the flag.
    pub(crate) fn fail(&self, e: PyErr) {
        let mut slot = self.error.lock().unwrap_or_else(|p| p.into_inner());
        if slot.is_none() {
            *slot = Some(e);
        }
        self.failed.store(true, Ordering::SeqCst);
    }

    /// Whether a Python callable of this call failed (or Ctrl-C was pressed).
    pub(crate) fn failed(&self) -> bool {
        self.failed.load(Ordering::Relaxed)
    }

    pub(crate) fn take(&self) -> Option<PyErr> {
        self.error.lock().unwrap_or_else(|p| p.into_inner()).take()
    }
}
