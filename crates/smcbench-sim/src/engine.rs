//! The fixed-rate closed loop (docs/model.md §4): at each sample k the sensor reads x(kT_s), the
//! controller computes u_sm from the measured error, u = u_sm + u_gr is held over
//! [kT_s, (k+1)T_s] (ZOH), and the plant is integrated over the period.

use smcbench_core::f32::{AnyController as AnyController32, ControlLoop as ControlLoop32};
use smcbench_core::{AnyController, Branch, ControlLoop, Controller, Step};

use crate::disturbance::DisturbanceBound;
use crate::metrics::{Accumulator, Metrics};
use crate::plants::{Dynamics, Model, Nominal, Ode, PlantModel};
use crate::scenario::{ControllerKind, Precision, ScenarioError, ValidScenario};
use crate::sensor::{RandomForce, Sensor};
pub use crate::summary::RunSummary;

/// One sample of a run: the row of `trace.csv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Sample index k.
    pub k: u64,
    /// Time t = k·T_s \[s\].
    pub t: f64,
    /// True position x \[m\].
    pub x: f64,
    /// True velocity ẋ \[m/s\].
    pub xdot: f64,
    /// Coil force v \[N\].
    pub force: f64,
    /// Measured position \[m\].
    pub x_meas: f64,
    /// Velocity estimate w \[m/s\].
    pub w: f64,
    /// Sliding variable σ \[m\].
    pub sigma: f64,
    /// Last extreme value σ_M \[m\].
    pub sigma_m: f64,
    /// SM control u_sm \[V\].
    pub u_sm: f64,
    /// Total input u = u_sm + u_gr \[V\].
    pub u: f64,
    /// E = T_s·Σ_{j≤k}|u_sm\[j\]| [V·s]: the energy up to the end of this sample's period.
    pub energy: f64,
    /// Which branch of the law fired.
    pub branch: Branch,
    /// σ_M updated at this sample.
    pub sigma_m_updated: bool,
}

/// Receives every sample of a run as it is computed.
pub trait Observer {
    /// One sample.
    fn sample(&mut self, s: &Sample);
}

/// No observer: metrics only.
impl Observer for () {
    #[inline(always)]
    fn sample(&mut self, _: &Sample) {}
}

/// Keep every sample (for plots; mind the memory for long runs).
impl Observer for Vec<Sample> {
    fn sample(&mut self, s: &Sample) {
        self.push(*s);
    }
}

/// A controller the engine can run besides the built-in kinds: any core [`Controller`] that
/// can be cloned (each run starts from a fresh copy) and shared across threads. Every
/// `T: Controller + Clone + Send + Sync + 'static` is one; `Box<dyn DynController>` lets
/// differently typed controllers sit in one list.
pub trait DynController: Controller + Send + Sync {
    /// A boxed copy.
    fn box_clone(&self) -> Box<dyn DynController>;
}

impl<T: Controller + Clone + Send + Sync + 'static> DynController for T {
    fn box_clone(&self) -> Box<dyn DynController> {
        Box::new(self.clone())
    }
}

impl std::fmt::Debug for dyn DynController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("DynController")
    }
}

impl Clone for Box<dyn DynController> {
    fn clone(&self) -> Self {
        (**self).box_clone()
    }
}

impl Controller for Box<dyn DynController> {
    #[inline]
    fn update(&mut self, e: f64, w: f64) -> Step {
        (**self).update(e, w)
    }
    fn reset(&mut self) {
        (**self).reset()
    }
    fn amplitude(&self) -> f64 {
        (**self).amplitude()
    }
}

/// A single-precision control loop outside this process, e.g. a firmware on a board or in an
/// emulator (`smcbench pil`): see [`Engine::run_remote`].
pub trait RemoteLoop {
    /// Why an answer failed (no answer in time, a malformed one, a non-finite output).
    type Error;
    /// The step for sample `k`'s measured error `e`.
    fn update(
        &mut self,
        k: u64,
        e: f32,
    ) -> Result<smcbench_core::controller::Step<f32>, Self::Error>;
}

/// A run stopped at sample `k` (the samples before it were observed) by `error`.
#[derive(Clone, Debug, PartialEq)]
pub struct Stopped<E> {
    /// The sample whose control step failed.
    pub k: u64,
    /// Why.
    pub error: E,
}

/// A validated, ready-to-run closed loop: the scenario's plant, sensor and velocity
/// estimator around a controller, a built-in kind ([`Engine::new`]) or your own
/// ([`Engine::custom`]).
#[derive(Clone, Debug)]
pub struct Engine<C = AnyController> {
    pub(crate) scenario: ValidScenario,
    name: String,
    kind: Option<ControllerKind>,
    pub(crate) plant: Model,
    /// The plant's nominal model (the surface, the gain rules, the feedforward u_gr).
    nominal: Nominal,
    /// Set by [`Engine::with_plant`]: the user plant's name.
    custom_plant: Option<String>,
    pub(crate) control: ControlLoop<C>,
    /// The single-precision loop that replaces `control` when a built-in kind runs with
    /// `controller.precision = "f32"`.
    pub(crate) control32: Option<ControlLoop32<AnyController32>>,
}

impl Engine<AnyController> {
    /// The loop for the built-in `kind` on a validated scenario, in the float type of
    /// `controller.precision`.
    ///
    /// Validation built the scenario's own `controller.kind`; for another `kind` a parameter
    /// its loop rejects is an error that blames the key the user set, as validation's do.
    pub fn new(scenario: &ValidScenario, kind: ControllerKind) -> Result<Self, ScenarioError> {
        let located = |e| {
            let parts = scenario.parts();
            let source = parts.param_source(kind, &e);
            scenario.locate(ScenarioError::from_source(source, e))
        };
        let control32 = match scenario.controller.precision {
            Precision::F64 => None,
            Precision::F32 => Some(kind.control_loop_f32(scenario.parts()).map_err(located)?),
        };
        Ok(Self {
            plant: Model::of(scenario)?,
            nominal: scenario.nominal(),
            custom_plant: None,
            control: kind.control_loop(scenario.parts()).map_err(located)?,
            control32,
            scenario: scenario.clone(),
            name: kind.name().into(),
            kind: Some(kind),
        })
    }

    /// This loop on your own plant instead of the scenario's (`plant.kind` is not used):
    /// integrated by the fixed-step RK4 of [`Ode`] with `integrator.substeps` steps per
    /// period, under the scenario's `[disturbance]`, sensor and estimator. The built-in
    /// controller is rebuilt on the plant's [`PlantModel::nominal`] model (the terminal
    /// surface's δ, the peers' gain rules) and its feedforward replaces
    /// `plant.gravity_compensation`.
    ///
    /// A plant whose state turns non-finite stops the run as diverged at that sample
    /// ([`Metrics::diverged_at`]). Runs on a user plant go one seed at a time (no lanes),
    /// and their summaries carry `custom_plant` (they cannot be rerun from the CLI).
    pub fn with_plant(self, plant: std::sync::Arc<dyn PlantModel>) -> Result<Self, ScenarioError> {
        let nominal = plant.nominal();
        check_nominal(&nominal)?;
        let s = &self.scenario;
        let kind = self.kind();
        let parts = s.parts_with(nominal);
        let nominal_error = |e| ScenarioError::from_param(e);
        let control32 = match s.controller.precision {
            Precision::F64 => None,
            Precision::F32 => Some(kind.control_loop_f32(parts).map_err(nominal_error)?),
        };
        Ok(Self {
            control: kind.control_loop(parts).map_err(nominal_error)?,
            control32,
            ..self.on_plant(plant, nominal)?
        })
    }

    /// The controller kind.
    pub fn kind(&self) -> ControllerKind {
        self.kind.unwrap_or(ControllerKind::EsSosmc)
    }
}

impl<C: Controller + Clone> Engine<C> {
    /// This engine with its plant replaced; the controller is kept as it is.
    fn on_plant(
        self,
        plant: std::sync::Arc<dyn PlantModel>,
        nominal: Nominal,
    ) -> Result<Self, ScenarioError> {
        check_nominal(&nominal)?;
        let name = plant.name().to_string();
        Ok(Self {
            plant: Model::Ode(Ode::new(plant, &self.scenario)?),
            nominal,
            custom_plant: Some(name),
            ..self
        })
    }

    /// A custom controller's loop on your own plant (see [`Engine::with_plant`]; the
    /// controller carries its own parameters, so only the feedforward comes from the plant).
    pub fn custom_on_plant(
        self,
        plant: std::sync::Arc<dyn PlantModel>,
    ) -> Result<Self, ScenarioError> {
        let nominal = plant.nominal();
        self.on_plant(plant, nominal)
    }

    /// The plant's nominal model.
    pub fn nominal(&self) -> Nominal {
        self.nominal
    }

    /// The plant's name: a `plant.kind` or a user plant's.
    pub fn plant_name(&self) -> &str {
        self.plant.name()
    }

    /// Whether the plant is the voice coil (the runs of [`Engine::run_many`] go in lanes).
    pub fn on_voice_coil(&self) -> bool {
        matches!(self.plant, Model::VoiceCoil(_))
    }
}

/// A user plant's nominal model must be usable by the design formulas.
fn check_nominal(n: &Nominal) -> Result<(), ScenarioError> {
    match n.problem() {
        None => Ok(()),
        Some((field, v, allowed)) => Err(ScenarioError::invalid(
            &format!("plant.nominal.{field}"),
            crate::scenario::compact(v),
            allowed,
        )),
    }
}

impl<C: Controller + Clone> Engine<C> {
    /// The loop around your own `controller`, named `name` in summaries and reports. The
    /// scenario's estimator feeds it (e, w) each sample; its `[controller]` section is not
    /// used (the controller carries its own parameters, and computes in `f64`:
    /// `controller.precision` applies to the built-in kinds).
    pub fn custom(
        scenario: &ValidScenario,
        name: &str,
        controller: C,
    ) -> Result<Self, ScenarioError> {
        Ok(Self {
            plant: Model::of(scenario)?,
            nominal: scenario.nominal(),
            custom_plant: None,
            control: ControlLoop::new(scenario.parts().estimator(), controller)
                .map_err(ScenarioError::from_param)?,
            control32: None,
            scenario: scenario.clone(),
            name: name.into(),
            kind: None,
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &ValidScenario {
        &self.scenario
    }

    /// The controller's name (a built-in kind's name, or the custom name).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The built-in kind, `None` for a custom controller.
    pub fn builtin(&self) -> Option<ControllerKind> {
        self.kind
    }

    /// One run with `seed`; every sample goes to `observer`.
    ///
    /// The run stops at the first sample whose plant state (x, ẋ, v) is not finite: the
    /// metrics then carry [`Metrics::diverged_at`] and the observer has seen every sample
    /// before it.
    pub fn run(&self, seed: u64, observer: &mut impl Observer) -> Metrics {
        let mut control = self.control.clone();
        control.reset();
        let mut control32 = self.control32;
        if let Some(c) = &mut control32 {
            c.reset();
        }
        let step = |_, e: f64| {
            Ok::<_, std::convert::Infallible>(match &mut control32 {
                // the measured error rounded to f32 once, the outputs widened exactly
                Some(c) => c.update(e as f32).cast::<f64>(),
                None => control.update(e),
            })
        };
        match self.closed_loop(seed, observer, step) {
            Ok(m) => m,
            Err(stop) => match stop.error {},
        }
    }

    /// One run with `seed` whose control loop runs outside this process: `remote` gets each
    /// sample's measured error rounded to `f32` (as `controller.precision = "f32"` rounds
    /// it) and answers the single-precision step, which is widened exactly and applied. With
    /// the scenario's own loop on the other side (a firmware built from
    /// `smcbench_ffi::params_of` of it), the run equals [`Engine::run`] in `f32`, bit for bit.
    ///
    /// A failed answer stops the run at that sample: the observer has seen every sample
    /// before it, and the error says which.
    pub fn run_remote<R: RemoteLoop>(
        &self,
        seed: u64,
        observer: &mut impl Observer,
        remote: &mut R,
    ) -> Result<Metrics, Stopped<R::Error>> {
        self.closed_loop(seed, observer, |k, e: f64| {
            remote.update(k, e as f32).map(|s| s.cast::<f64>())
        })
    }

    /// The loop of every run: sensor, `control` (sample index, measured error), ZOH, plant.
    #[inline(always)]
    fn closed_loop<E>(
        &self,
        seed: u64,
        observer: &mut impl Observer,
        control: impl FnMut(u64, f64) -> Result<Step, E>,
    ) -> Result<Metrics, Stopped<E>> {
        match &self.plant {
            Model::VoiceCoil(p) => self.closed_loop_on(p, seed, observer, control),
            Model::Ode(p) => self.closed_loop_on(p, seed, observer, control),
        }
    }

    #[inline(always)]
    fn closed_loop_on<P: Dynamics, E>(
        &self,
        plant: &P,
        seed: u64,
        observer: &mut impl Observer,
        mut control: impl FnMut(u64, f64) -> Result<Step, E>,
    ) -> Result<Metrics, Stopped<E>> {
        let s = &self.scenario;
        let n = s.samples();
        let rate = s.sensor.rate;
        let ts = 1.0 / rate;
        let x_r = s.reference;
        let u_gr = self.nominal.feedforward;
        let mut sensor = Sensor::new(s, seed);
        let mut random = RandomForce::new(s, seed);
        let mut state = plant.start(s);
        let band = s.metrics.band * s.step_size();
        let mut acc = Accumulator::new(
            n,
            rate,
            x_r,
            band,
            s.metrics.steady_from,
            s.metrics.chatter_min_freq,
        );
        for k in 0..n {
            if !plant.finite(&state) {
                acc.diverge(k);
                break;
            }
            let (x, xdot, force) = plant.observe(&state);
            let x_meas = sensor.measure(x);
            let e = x_meas - x_r;
            let step = control(k, e).map_err(|error| Stopped { k, error })?;
            let u = step.u_sm + u_gr;
            acc.push(
                k,
                x,
                xdot,
                x_meas,
                step.u_sm,
                u,
                step.sigma_m_updated,
                step.valid,
            );
            observer.sample(&Sample {
                k,
                t: k as f64 * ts,
                x,
                xdot,
                force,
                x_meas,
                w: step.w,
                sigma: step.sigma,
                sigma_m: step.sigma_m,
                u_sm: step.u_sm,
                u,
                energy: acc.energy(),
                branch: step.branch,
                sigma_m_updated: step.sigma_m_updated,
            });
            plant.advance(&mut state, u, random.next_force());
        }
        Ok(acc.finish(rate))
    }

    /// The summary of metrics `m` of a run of this engine with `seed`.
    pub fn summary(&self, seed: u64, m: &Metrics) -> RunSummary {
        let s = &self.scenario;
        let bound =
            DisturbanceBound::of_model(s, &self.plant, m.x_min, m.x_max, m.speed_max, m.u_max);
        RunSummary::with_bound(
            s,
            &self.name,
            self.kind,
            seed,
            m,
            bound,
            self.nominal.gain,
            self.custom_plant.clone(),
        )
    }

    /// One run with `seed` and its JSON summary.
    pub fn summarize(&self, seed: u64, observer: &mut impl Observer) -> RunSummary {
        let m = self.run(seed, observer);
        self.summary(seed, &m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;

    #[test]
    fn energy_equals_ts_sum_of_abs_u_sm() {
        let s = Scenario::paper_default();
        let e = Engine::new(&s.validate().unwrap(), ControllerKind::EsSosmc).unwrap();
        let mut trace = Vec::new();
        let m = e.run(1, &mut trace);
        let sum: f64 = trace.iter().map(|x| x.u_sm.abs()).sum::<f64>() * 1e-4;
        // The same sum in the same order: equal to rounding of the final scaling.
        assert!(
            (m.energy - sum).abs() <= 1e-12 * sum,
            "{} vs {sum}",
            m.energy
        );
        assert_eq!(trace.last().unwrap().energy, m.energy);
        assert_eq!(trace.len(), 10_000);
        // u_sm ∈ {−U, 0, U} along the whole run
        assert!(trace.iter().all(|x| [0.0, 0.8, -0.8].contains(&x.u_sm)));
    }

    #[test]
    fn same_seed_same_run_bit_for_bit_and_seeds_differ() {
        let s = Scenario::paper_default();
        let e = Engine::new(&s.validate().unwrap(), ControllerKind::Tsm).unwrap();
        let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
        e.run(3, &mut a);
        e.run(3, &mut b);
        e.run(4, &mut c);
        assert!(a == b);
        assert!(a != c);
    }

    /// The loop of `run_remote` is `run`'s: the scenario's own f32 loop on the far side
    /// gives the f32 run bit for bit; a failed answer stops the run at its sample.
    #[test]
    fn run_remote_with_the_scenarios_loop_is_the_f32_run_and_stops_where_it_fails() {
        struct Far(ControlLoop32<AnyController32>, u64);
        impl RemoteLoop for Far {
            type Error = &'static str;
            fn update(
                &mut self,
                k: u64,
                e: f32,
            ) -> Result<smcbench_core::controller::Step<f32>, &'static str> {
                if k == self.1 {
                    return Err("no answer");
                }
                Ok(self.0.update(e))
            }
        }
        let mut s = Scenario::paper_default();
        s.controller.precision = Precision::F32;
        let v = s.validate().unwrap();
        let engine = Engine::new(&v, ControllerKind::EsSosmc).unwrap();
        let far = || ControllerKind::EsSosmc.control_loop_f32(v.parts()).unwrap();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let m = engine.run(3, &mut a);
        let r = engine
            .run_remote(3, &mut b, &mut Far(far(), u64::MAX))
            .unwrap();
        assert_eq!(a, b);
        assert_eq!(m.energy.to_bits(), r.energy.to_bits());
        let mut c = Vec::new();
        let stop = engine
            .run_remote(3, &mut c, &mut Far(far(), 250))
            .unwrap_err();
        assert_eq!(
            stop,
            Stopped {
                k: 250,
                error: "no answer"
            }
        );
        assert_eq!(c[..], a[..250]);
    }

    #[test]
    fn precision_f32_runs_the_paper_benchmark_and_differs_slightly_from_f64() {
        let f64_run = Scenario::paper_default().validate().unwrap();
        let mut s = Scenario::paper_default();
        s.controller.precision = Precision::F32;
        let f32_run = s.validate().unwrap();
        for kind in ControllerKind::ALL {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            let ma = Engine::new(&f64_run, kind).unwrap().run(1, &mut a);
            let mb = Engine::new(&f32_run, kind).unwrap().run(1, &mut b);
            // the f32 controller is a different computation: its trace is not the f64 one
            assert!(a != b, "{kind:?}: f32 trace equals the f64 trace");
            // every output of the f32 loop is an f32 number widened exactly
            assert!(b.iter().all(|x| (x.u_sm as f32) as f64 == x.u_sm));
            // but the same closed loop: a relay decision flipped by rounding changes the
            // trajectory a little; energy within 5 % and settling within 20 ms (200 samples)
            assert!(
                (ma.energy - mb.energy).abs() <= 0.05 * ma.energy,
                "{kind:?}: energy {} vs {}",
                ma.energy,
                mb.energy
            );
            let (ta, tb) = (ma.settling_time.unwrap(), mb.settling_time.unwrap());
            assert!((ta - tb).abs() <= 0.02, "{kind:?}: settling {ta} vs {tb}");
            assert_eq!(mb.diverged_at, None);
        }
    }

    #[test]
    fn precision_f64_is_the_plain_f64_loop_bit_for_bit() {
        // an explicit "f64" runs exactly the loop without the key
        let s = Scenario::paper_default().validate().unwrap();
        let explicit =
            Scenario::from_toml("[controller]\nprecision = \"f64\"\n", "t", &[]).unwrap();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        Engine::new(&s, ControllerKind::EsSosmc)
            .unwrap()
            .run(1, &mut a);
        Engine::new(&explicit, ControllerKind::EsSosmc)
            .unwrap()
            .run(1, &mut b);
        assert!(a == b);
    }

    #[test]
    fn both_controllers_reach_the_reference() {
        let s = Scenario::paper_default();
        for kind in [ControllerKind::Tsm, ControllerKind::EsSosmc] {
            let m = Engine::new(&s.validate().unwrap(), kind)
                .unwrap()
                .run(1, &mut ());
            let ts = m.settling_time.unwrap_or(f64::NAN);
            assert!(ts > 0.05 && ts < 0.6, "{kind:?} settling {ts}");
            // steady-state accuracy well inside the 150 µm band
            let ss_max = m.ss_max.unwrap_or(f64::NAN);
            assert!(ss_max < 1.5e-4, "{kind:?} ss_max {ss_max}");
            assert_eq!(m.diverged_at, None);
        }
    }
}

/// The integrator's accuracy on a run: the closed loop's input sequence (u and the random
/// force, per sample) is recorded once, then replayed open loop through the plant at each
/// `substeps` setting and at `reference` substeps; the result is max_k |x_k − x_k,ref| \[m\]
/// per setting.
///
/// Replaying the inputs measures the integration error alone: in closed loop, a relay
/// decision flipped by a 1e-15 m difference changes the trajectory by far more than the
/// integration error, so comparing closed-loop runs would measure the loop's sensitivity.
pub fn integrator_accuracy<C: Controller + Clone>(
    engine: &Engine<C>,
    seed: u64,
    substeps: &[u32],
    reference: u32,
) -> Vec<(u32, f64)> {
    struct Inputs(Vec<f64>);
    impl Observer for Inputs {
        fn sample(&mut self, s: &Sample) {
            self.0.push(s.u);
        }
    }
    let s = &engine.scenario;
    let mut inputs = Inputs(Vec::with_capacity(s.samples() as usize));
    engine.run(seed, &mut inputs);
    let mut random = RandomForce::new(s, seed);
    let forces: Vec<f64> = (0..inputs.0.len()).map(|_| random.next_force()).collect();
    fn replay<P: Dynamics>(p: &P, s: &ValidScenario, inputs: &[f64], forces: &[f64]) -> Vec<f64> {
        let mut y = p.start(s);
        inputs
            .iter()
            .zip(forces)
            .map(|(&u, &f)| {
                p.advance(&mut y, u, f);
                p.observe(&y).0
            })
            .collect()
    }
    let replay = |sub: u32| -> Vec<f64> {
        match &engine.plant {
            Model::VoiceCoil(_) => replay(
                &crate::plant::Plant::with_substeps(s, sub),
                s,
                &inputs.0,
                &forces,
            ),
            Model::Ode(o) => replay(&o.with_substeps(sub), s, &inputs.0, &forces),
        }
    };
    let xref = replay(reference);
    substeps
        .iter()
        .map(|&sub| {
            let err = replay(sub)
                .iter()
                .zip(&xref)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            (sub, err)
        })
        .collect()
}

#[cfg(test)]
mod accuracy_tests {
    use super::*;
    use crate::Scenario;

    #[test]
    fn step_halving_on_the_default_scenario_without_noise() {
        let mut s = Scenario::paper_default();
        s.sensor.noise_std = 0.0;
        for kind in [ControllerKind::EsSosmc, ControllerKind::Tsm] {
            let e = Engine::new(&s.validate().unwrap(), kind).unwrap();
            let r = integrator_accuracy(&e, 1, &[1, 2, 4], 64);
            let (e1, e2, e4) = (r[0].1, r[1].1, r[2].1);
            // fourth order: each halving divides the error by ~16 (accept > 10: the error
            // is a max over a switching input sequence, not a smooth asymptotic constant)
            assert!(
                e1 / e2 > 10.0 && e2 / e4 > 10.0,
                "{kind:?}: {e1:e} {e2:e} {e4:e}"
            );
            // the default setting (1 substep) is accurate to 1e-9 m
            assert!(e1 <= 1e-9, "{kind:?}: max |dx| = {e1:e}");
        }
    }
}

#[cfg(test)]
mod divergence_tests {
    use super::*;
    use crate::Scenario;

    #[test]
    fn a_diverging_run_stops_at_the_first_non_finite_state() {
        let mut s = Scenario::paper_default();
        s.disturbance.viscous = 2e4; // explicit integration of a stiff load blows up
        for kind in [ControllerKind::EsSosmc, ControllerKind::Tsm] {
            let e = Engine::new(&s.validate().unwrap(), kind).unwrap();
            let mut trace = Vec::new();
            let m = e.run(1, &mut trace);
            let t = m.diverged_at.expect("diverges");
            assert!(m.diverged());
            // stopped early: every observed sample has a finite state, the next one did not
            assert!((trace.len() as u64) < s.samples(), "{kind:?}");
            assert!(trace.iter().all(|q| q.x.is_finite() && q.xdot.is_finite()));
            assert_eq!(t, trace.len() as f64 / s.sensor.rate);
            assert_eq!(m.settling_time, None, "never counted as settled");
            assert_eq!((m.ss_rms, m.ss_max, m.final_error), (None, None, None));
            assert_eq!(m.chatter_amp, None);
            let r = e.summary(1, &m);
            assert!(r.diverged() && r.diverged_at == Some(t));
            let json = serde_json::to_value(&r).unwrap();
            assert_eq!(json["diverged_at"].as_f64(), Some(t));
            assert!(json["settling_time"].is_null());
        }
    }

    #[test]
    fn a_finite_run_serializes_no_diverged_at() {
        let s = Scenario::paper_default();
        let e = Engine::new(&s.validate().unwrap(), ControllerKind::EsSosmc).unwrap();
        let r = e.summarize(1, &mut ());
        assert!(!r.diverged());
        let json = serde_json::to_value(&r).unwrap();
        assert!(json.get("diverged_at").is_none());
        // and it reads back (the key is optional)
        let back: RunSummary = serde_json::from_value(json).unwrap();
        assert_eq!(back, r);
        assert!(crate::MetricDef::find("diverged_at").is_some_and(|m| m.unit == "s"));
    }
}

#[cfg(test)]
mod detector_tests {
    use super::*;
    use crate::scenario::DetectorName;
    use crate::Scenario;

    #[test]
    fn recommended_detector_settles_without_noise() {
        let mut s = Scenario::paper_default();
        assert_eq!(
            s.controller.detector,
            DetectorName::Stall,
            "the recommended default"
        );
        s.sensor.noise_std = 0.0;
        let m = Engine::new(&s.validate().unwrap(), ControllerKind::EsSosmc)
            .unwrap()
            .run(1, &mut ());
        let ts = m.settling_time.expect("settles");
        assert!(ts < 0.5, "settling {ts}");
        // the paper's sample detector stalls here: the hazard is real
        s.controller.detector = DetectorName::Sample;
        let m = Engine::new(&s.validate().unwrap(), ControllerKind::EsSosmc)
            .unwrap()
            .run(1, &mut ());
        assert_eq!(m.settling_time, None);
    }

    #[test]
    fn recommended_detector_is_no_worse_than_sample_with_noise() {
        let s = Scenario::paper_default();
        let mut t = s.clone();
        t.controller.detector = DetectorName::Sample;
        let (stall, sample) = (
            Engine::new(&s.validate().unwrap(), ControllerKind::EsSosmc).unwrap(),
            Engine::new(&t.validate().unwrap(), ControllerKind::EsSosmc).unwrap(),
        );
        let (mut e1, mut e2, mut t1, mut t2) = (0.0, 0.0, 0.0, 0.0);
        for seed in 1..=32 {
            let (a, b) = (stall.run(seed, &mut ()), sample.run(seed, &mut ()));
            e1 += a.energy;
            e2 += b.energy;
            t1 += a.settling_time.unwrap_or(f64::INFINITY);
            t2 += b.settling_time.unwrap_or(f64::INFINITY);
        }
        assert!(
            e1 <= e2 && t1 <= t2,
            "energy {e1} vs {e2}, settling {t1} vs {t2}"
        );
    }
}
