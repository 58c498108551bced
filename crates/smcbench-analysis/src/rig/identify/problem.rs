//! The least-squares problem: multiple-shooting windows over the logs (each window's
//! initial position and velocity fitted beside the physical parameters), the residuals of
//! the simulated against the measured position, and their Jacobian.

use super::parameter::Parameter::{Cogging, Coulomb, Gain, GravityResidual, Lag, Viscous};
use levenberg_marquardt::LeastSquaresProblem;
use nalgebra::{storage::Owned, DMatrix, DVector, Dyn};
use rayon::prelude::*;
use smcbench_sim::plant::{Plant, State};
use smcbench_sim::Scenario;

use crate::arg::Arg;
use crate::error::{Error, Result};
use crate::rig::log::Log;

use super::*;

/// Nuisance units: mm and mm/s.
pub(super) const NUISANCE_SCALE: [f64; 2] = [1e-3, 1e-3];
/// Residual unit: µm.
pub(super) const RESIDUAL_SCALE: f64 = 1e6;

pub(super) struct LogData {
    pub(super) x: Vec<f64>,
    pub(super) u: Vec<f64>,
    pub(super) plant_base: Scenario,
}

#[derive(Clone, Copy)]
pub(super) struct Window {
    pub(super) log: usize,
    pub(super) k0: usize,
    pub(super) k1: usize,
    pub(super) offset: usize,
}

pub(super) struct Problem<'a> {
    pub(super) logs: &'a [LogData],
    pub(super) windows: Vec<Window>,
    pub(super) base: [f64; 6],
    pub(super) free: Vec<usize>,
    pub(super) nuisance_free: bool,
    pub(super) theta: DVector<f64>,
    pub(super) nuisance: Vec<f64>,
    pub(super) physical_free: bool,
    pub(super) m: usize,
    pub(super) template: &'a Scenario,
    pub(super) mass: f64,
}

impl Problem<'_> {
    /// The physical parameters (SI) and the nuisance vector (fit units) of `theta`.
    pub(super) fn split(&self, theta: &DVector<f64>) -> ([f64; 6], Vec<f64>) {
        let mut p = self.base;
        let mut i = 0;
        if self.physical_free {
            for &j in &self.free {
                p[j] = from_fit(j, theta[i]);
                i += 1;
            }
        }
        let nu = if self.nuisance_free {
            theta.as_slice()[i..].to_vec()
        } else {
            self.nuisance.clone()
        };
        (p, nu)
    }

    fn scenario(&self, p: &[f64; 6], rate: f64) -> Scenario {
        params_to_scenario(self.template, self.mass, p, rate)
    }

    /// Residuals of window `w` into `out` (fit units).
    fn window_residuals(&self, nu: &[f64], w: usize, plant: &Plant, v0: f64, out: &mut [f64]) {
        let win = self.windows[w];
        let l = &self.logs[win.log];
        let mut st = State {
            x: nu[2 * w] * NUISANCE_SCALE[0],
            xdot: nu[2 * w + 1] * NUISANCE_SCALE[1],
            v: v0,
        };
        for (i, k) in (win.k0..win.k1).enumerate() {
            out[i] = (l.x[k] - st.x) * RESIDUAL_SCALE;
            plant.step(&mut st, l.u[k], 0.0);
            if !st.x.is_finite() {
                // a blown-up trial: a huge but finite residual keeps the optimizer away
                st.x = 1e3;
                st.xdot = 0.0;
            }
        }
    }

    /// The coil force v at every sample of log `li` for parameters `p`.
    fn coil_force(&self, p: &[f64; 6], li: usize, s: &Scenario) -> Vec<f64> {
        let l = &self.logs[li];
        let ts = 1.0 / s.sensor.rate;
        let (gain, lag) = (p[Gain.index()], p[Lag.index()]);
        let a = if lag > 0.0 { (-ts / lag).exp() } else { 0.0 };
        let mut v = s.plant.gravity;
        let mut out = Vec::with_capacity(l.u.len());
        for &u in &l.u {
            out.push(v);
            v = a * v + (1.0 - a) * gain * u;
        }
        out
    }

    /// The simulated position and velocity (fit units) at the first sample of each of
    /// `windows` (windows of the same logs), from the window of `self` that holds it: the
    /// initial states of a second pass.
    pub(super) fn states_at(&self, theta: &DVector<f64>, windows: &[Window]) -> Vec<f64> {
        let (p, nu) = self.split(theta);
        let mut out = Vec::with_capacity(2 * windows.len());
        for lw in windows {
            let l = &self.logs[lw.log];
            let held = self
                .windows
                .iter()
                .position(|w| w.log == lw.log && w.k0 <= lw.k0 && lw.k0 < w.k1);
            let Some(w) = held else {
                // not reached: the windows of a log cover it; the data's own guess then
                let (x0, v0) = initial_guess(&l.x[lw.k0..lw.k1], 1.0 / l.plant_base.sensor.rate);
                out.extend([x0, v0]);
                continue;
            };
            let win = self.windows[w];
            let s = self.scenario(&p, l.plant_base.sensor.rate);
            let plant = Plant::new(&s);
            let force = self.coil_force(&p, win.log, &s);
            let mut st = State {
                x: nu[2 * w] * NUISANCE_SCALE[0],
                xdot: nu[2 * w + 1] * NUISANCE_SCALE[1],
                v: force[win.k0],
            };
            for k in win.k0..lw.k0 {
                plant.step(&mut st, l.u[k], 0.0);
            }
            out.extend([st.x / NUISANCE_SCALE[0], st.xdot / NUISANCE_SCALE[1]]);
        }
        out
    }

    pub(super) fn all_residuals(&self, theta: &DVector<f64>) -> DVector<f64> {
        let (p, nu) = self.split(theta);
        let mut out = DVector::zeros(self.m);
        let mut forces = Vec::with_capacity(self.logs.len());
        let mut plants = Vec::with_capacity(self.logs.len());
        for (li, l) in self.logs.iter().enumerate() {
            let s = self.scenario(&p, l.plant_base.sensor.rate);
            forces.push(self.coil_force(&p, li, &s));
            plants.push(Plant::new(&s));
        }
        let slice = out.as_mut_slice();
        for (w, win) in self.windows.iter().enumerate() {
            let n = win.k1 - win.k0;
            let v0 = forces[win.log][win.k0];
            self.window_residuals(
                &nu,
                w,
                &plants[win.log],
                v0,
                &mut slice[win.offset..win.offset + n],
            );
        }
        out
    }
}

pub(super) fn params_to_scenario(
    template: &Scenario,
    mass: f64,
    p: &[f64; 6],
    rate: f64,
) -> Scenario {
    let mut s = template.clone();
    s.sensor.rate = rate;
    s.plant.mass = mass;
    s.plant.gain = p[Gain.index()];
    s.plant.lag = p[Lag.index()].max(1e-7);
    s.plant.gravity = p[Gain.index()] * s.plant.gravity_compensation - p[GravityResidual.index()];
    s.disturbance.coulomb = p[Coulomb.index()];
    s.disturbance.viscous = p[Viscous.index()];
    s.disturbance.cogging = p[Cogging.index()];
    s
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.theta.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.theta.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let r = self.all_residuals(&self.theta);
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        Some(self.jacobian_at(&self.theta))
    }
}

impl Problem<'_> {
    fn n_physical(&self) -> usize {
        if self.physical_free {
            self.free.len()
        } else {
            0
        }
    }

    pub(super) fn jacobian_at(&self, theta: &DVector<f64>) -> DMatrix<f64> {
        let n = theta.len();
        let np = self.n_physical();
        let mut j = DMatrix::zeros(self.m, n);
        // physical columns: central differences of the whole residual vector, in parallel
        let cols: Vec<DVector<f64>> = (0..np)
            .into_par_iter()
            .map(|c| {
                let pj = self.free[c];
                let h = 1e-5 * theta[c].abs().max(Parameter::ALL[pj].typical());
                let mut a = theta.clone();
                let mut b = theta.clone();
                a[c] += h;
                b[c] -= h;
                (self.all_residuals(&a) - self.all_residuals(&b)) / (2.0 * h)
            })
            .collect();
        for (c, col) in cols.into_iter().enumerate() {
            j.set_column(c, &col);
        }
        if !self.nuisance_free {
            return j;
        }
        // nuisance columns: only their own window changes
        let (p, nu) = self.split(theta);
        let mut forces = Vec::new();
        let mut plants = Vec::new();
        for (li, l) in self.logs.iter().enumerate() {
            let s = self.scenario(&p, l.plant_base.sensor.rate);
            forces.push(self.coil_force(&p, li, &s));
            plants.push(Plant::new(&s));
        }
        let blocks: Vec<(usize, Vec<f64>, Vec<f64>)> = (0..self.windows.len())
            .into_par_iter()
            .map(|w| {
                let win = self.windows[w];
                let len = win.k1 - win.k0;
                let v0 = forces[win.log][win.k0];
                let mut res = [vec![0.0; len], vec![0.0; len]];
                let mut cols = Vec::new();
                for q in 0..2 {
                    let h = 1e-5 * nu[2 * w + q].abs().max(1.0);
                    let mut a = nu.clone();
                    let mut b = nu.clone();
                    a[2 * w + q] += h;
                    b[2 * w + q] -= h;
                    self.window_residuals(&a, w, &plants[win.log], v0, &mut res[0]);
                    self.window_residuals(&b, w, &plants[win.log], v0, &mut res[1]);
                    cols.push(
                        res[0]
                            .iter()
                            .zip(&res[1])
                            .map(|(x, y)| (x - y) / (2.0 * h))
                            .collect::<Vec<f64>>(),
                    );
                }
                let c1 = cols.pop().unwrap_or_default();
                let c0 = cols.pop().unwrap_or_default();
                (w, c0, c1)
            })
            .collect();
        for (w, c0, c1) in blocks {
            let win = self.windows[w];
            for (i, (a, b)) in c0.iter().zip(&c1).enumerate() {
                j[(win.offset + i, np + 2 * w)] = *a;
                j[(win.offset + i, np + 2 * w + 1)] = *b;
            }
        }
        j
    }
}

/// Position and velocity at the start of a window by a least-squares quadratic through its
/// first samples (the initial guess of the nuisance parameters), in mm and mm/s.
pub(super) fn initial_guess(x: &[f64], ts: f64) -> (f64, f64) {
    let n = x.len().min(100);
    let mut a = DMatrix::zeros(n, 3);
    let mut b = DVector::zeros(n);
    for k in 0..n {
        let t = k as f64 * ts;
        a[(k, 0)] = 1.0;
        a[(k, 1)] = t;
        a[(k, 2)] = t * t;
        b[k] = x[k];
    }
    match a.svd(true, true).solve(&b, 1e-12) {
        Ok(c) => (c[0] / NUISANCE_SCALE[0], c[1] / NUISANCE_SCALE[1]),
        Err(_) => (x[0] / NUISANCE_SCALE[0], 0.0),
    }
}

/// The multiple-shooting windows of `logs` for a window of `window` seconds, refused when a
/// window would hold fewer than [`MIN_WINDOW_SAMPLES`] samples or the logs more than
/// [`MAX_WINDOWS`] windows.
pub(super) fn make_windows(logs: &[Log], window: f64, arg: Arg) -> Result<Vec<Window>> {
    crate::check(arg.name(), window, "> 0 s", window > 0.0)?;
    let c = crate::fmt::compact;
    for l in logs {
        let w = (window * l.rate).round();
        if w < MIN_WINDOW_SAMPLES as f64 {
            return Err(Error::argument(crate::message![
                (arg, format!("{} s", c(window))),
                format!(
                    " is {} samples at the {} Hz of {}: a window needs at least {MIN_WINDOW_SAMPLES} samples (",
                    c(w),
                    c(l.rate),
                    l.origin,
                ),
                arg,
                format!(" >= {} s at this rate)", c(MIN_WINDOW_SAMPLES as f64 / l.rate)),
            ]));
        }
        if l.len() < MIN_WINDOW_SAMPLES {
            return Err(Error::input(format!(
                "{}: {} samples: identify needs at least {MIN_WINDOW_SAMPLES} samples per log (one window)",
                l.origin,
                l.len()
            )));
        }
    }
    let mut windows = Vec::new();
    let mut offset = 0;
    for (li, l) in logs.iter().enumerate() {
        let w = (window * l.rate).round() as usize;
        let n = l.len();
        let mut k0 = 0;
        while k0 < n {
            let mut k1 = k0.saturating_add(w).min(n);
            if n - k1 < w / 2 {
                k1 = n; // no short tail window
            }
            windows.push(Window {
                log: li,
                k0,
                k1,
                offset,
            });
            offset += k1 - k0;
            k0 = k1;
            if windows.len() > MAX_WINDOWS {
                let total: f64 = logs.iter().map(|l| l.duration()).sum();
                return Err(Error::argument(crate::message![
                    (arg, format!("{} s", c(window))),
                    format!(
                        " cuts the logs ({} s in all) into more than {MAX_WINDOWS} windows, the most identify fits (each adds two fitted values); use ",
                        c(total),
                    ),
                    arg,
                    format!(" >= {} s", c(total / MAX_WINDOWS as f64)),
                ]));
            }
        }
    }
    Ok(windows)
}
