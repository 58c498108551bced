//! The plants a run can simulate (docs/model.md §2): the voice coil of the paper
//! ([`crate::plant::Plant`], exact flow + Lawson RK4, in SIMD lanes), the built-in second
//! plants ([`dc_motor`], [`pendulum`]) and your own ([`PlantModel`]), the last two integrated by
//! the fixed-step RK4 of [`Ode`].
//!
//! What the engine needs from a plant: a state, one control period under a held input, the
//! position and velocity (metrics, traces), the actuator's output (the trace's `force`), and
//! for the surface and the design formulas its [`Nominal`] model. Every plant kind is one
//! file here with its scenario section, defaults and validation, and one line of
//! [`PlantKind`].

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::disturbance::{Disturbance, DisturbanceBound};
use crate::plant::{Plant, State};
use crate::scenario::{Scenario, ScenarioError};

pub mod dc_motor;
pub mod pendulum;

pub use dc_motor::DcMotorSection;
pub use pendulum::PendulumSection;

/// `plant.kind`: which plant the scenario simulates. Adding one: its file in this folder
/// (section, defaults, validation, right-hand side, nominal model), its section in
/// [`Scenario`], a variant here and its arms in this file's `match`es (the compiler lists
/// them).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlantKind {
    /// The paper's voice-coil actuator, `[plant]` (eq. (28)–(29)).
    #[default]
    VoiceCoil,
    /// A DC motor with armature inductance and back-EMF, `[dc_motor]`.
    DcMotor,
    /// A single-link arm under gravity driven by a lagged torque actuator, `[pendulum]`.
    Pendulum,
}

impl PlantKind {
    /// Every kind, in the order of the docs.
    pub const ALL: [PlantKind; 3] = [Self::VoiceCoil, Self::DcMotor, Self::Pendulum];

    /// The name in scenario files (`"dc-motor"`).
    pub fn name(self) -> &'static str {
        match self {
            Self::VoiceCoil => "voice-coil",
            Self::DcMotor => "dc-motor",
            Self::Pendulum => "pendulum",
        }
    }

    /// The section of its parameters (`"dc_motor"`; the voice coil's is `"plant"`).
    pub fn section(self) -> &'static str {
        match self {
            Self::VoiceCoil => "plant",
            Self::DcMotor => "dc_motor",
            Self::Pendulum => "pendulum",
        }
    }

    /// Whether its position is an angle (rad) rather than a length (m).
    pub fn is_rotary(self) -> bool {
        !self.is_voice_coil()
    }

    /// A unit of the voice coil's (a metric's: `m`, `m/s`, `N`, …) in this plant's position
    /// and force units: `rad`, `rad/s`, `N·m` for the rotary plants; others unchanged.
    pub fn unit(self, si: &str) -> String {
        if !self.is_rotary() {
            return si.to_string();
        }
        match si {
            "m" => "rad",
            "m/s" => "rad/s",
            "N" => "N·m",
            "N s/m" | "N·s/m" => "N·m·s/rad",
            "µm" => "µrad",
            "mm" => "mrad",
            "mm/s" => "mrad/s",
            u => u,
        }
        .to_string()
    }

    /// A figure's axis label in this plant's units: `[mm]` → `[mrad]`, `µm` → `µrad`, … for
    /// the rotary plants.
    pub fn label(self, text: &str) -> String {
        if !self.is_rotary() {
            return text.to_string();
        }
        text.replace("mm", "mrad").replace("µm", "µrad")
    }

    /// The units of its section's keys (`dc_motor.inertia` → `kg·m²`), for reports.
    pub fn section_units(self) -> &'static [(&'static str, &'static str)] {
        match self {
            Self::VoiceCoil => &[],
            Self::DcMotor => dc_motor::UNITS,
            Self::Pendulum => pendulum::UNITS,
        }
    }

    /// Whether this is the voice coil (whose `[plant]` keys are its parameters).
    pub fn is_voice_coil(&self) -> bool {
        *self == Self::VoiceCoil
    }

    /// The built-in ODE plant of a scenario of this kind, `None` for the voice coil.
    fn builtin(self, s: &Scenario) -> Option<Arc<dyn PlantModel>> {
        match self {
            Self::VoiceCoil => None,
            Self::DcMotor => Some(Arc::new(s.dc_motor.clone().unwrap_or_default())),
            Self::Pendulum => Some(Arc::new(s.pendulum.clone().unwrap_or_default())),
        }
    }
}

/// Checks the plant sections of scenario `s`: the section of `plant.kind` (absent: its
/// defaults), and no section of another kind (it would be read by nothing).
pub fn check_sections(s: &Scenario) -> Result<(), ScenarioError> {
    // a section's own values first (the key the user wrote is the one to blame), then
    // whether its plant runs at all
    if let Some(m) = &s.dc_motor {
        m.check()?;
    }
    if let Some(m) = &s.pendulum {
        m.check()?;
    }
    let changed = [
        (PlantKind::DcMotor, s.dc_motor.as_ref().map(first_changed)),
        (PlantKind::Pendulum, s.pendulum.as_ref().map(first_changed)),
    ];
    for (kind, present) in changed {
        let section = kind.section();
        let Some(changed) = present.filter(|_| s.plant.kind != kind) else {
            continue;
        };
        let why = format!("no other plant reads [{section}]");
        return Err(match changed {
            // the key the user moved off its default is the one to blame
            Some((key, value)) => ScenarioError::invalid_relative(
                &format!("{section}.{key}"),
                value,
                format!("a value only with plant.kind = \"{}\" ({why})", kind.name()),
                &["plant.kind"],
            ),
            None => ScenarioError::invalid_relative(
                "plant.kind",
                format!("\"{}\"", s.plant.kind.name()),
                format!(
                    "\"{}\" when a [{section}] section is given ({why})",
                    kind.name()
                ),
                &[section],
            ),
        });
    }
    let Some(model) = s.plant.kind.builtin(s) else {
        return Ok(());
    };
    // the voice coil's keys are read by no other plant: one that is not at its default
    // would be a parameter the user expects to matter, silently ignored
    let vc = crate::scenario::ValidScenario::paper_default();
    let (p, d) = (&s.plant, &vc.plant);
    let own = [
        ("plant.mass", p.mass, d.mass),
        ("plant.gain", p.gain, d.gain),
        ("plant.gravity", p.gravity, d.gravity),
        ("plant.lag", p.lag, d.lag),
        (
            "plant.gravity_compensation",
            p.gravity_compensation,
            d.gravity_compensation,
        ),
    ];
    if let Some((key, v, default)) = own.into_iter().find(|(_, v, d)| v.to_bits() != d.to_bits()) {
        let kind = s.plant.kind;
        return Err(ScenarioError::invalid_relative(
            key,
            crate::scenario::compact(v),
            format!(
                "its default {} when plant.kind = \"{}\" (a voice-coil key: that plant reads [{}])",
                crate::scenario::compact(default),
                kind.name(),
                kind.section()
            ),
            &["plant.kind"],
        ));
    }
    model.check()
}

/// The first key of a section whose value differs from its default, with that value as TOML
/// text (`None`: every key at its default).
fn first_changed<T: Serialize + Default>(section: &T) -> Option<(String, String)> {
    let table = |t: &T| toml::Table::try_from(t).unwrap_or_default();
    let (now, default) = (table(section), table(&T::default()));
    now.into_iter()
        .find(|(k, v)| default.get(k) != Some(v))
        .map(|(k, v)| {
            let text = match v {
                toml::Value::Float(x) => crate::scenario::compact(x),
                v => v.to_string(),
            };
            (k, text)
        })
}

/// Refuses a scenario whose plant is not the voice coil, for `what` (a part of smcbench that
/// models the voice coil only: identification, the digital twin).
pub fn require_voice_coil(s: &Scenario, what: &str) -> Result<(), ScenarioError> {
    if s.plant.kind.is_voice_coil() {
        return Ok(());
    }
    Err(ScenarioError::invalid(
        "plant.kind",
        format!("\"{}\"", s.plant.kind.name()),
        format!("\"voice-coil\" ({what} models the voice coil only)"),
    ))
}

/// Fills in the section of a scenario's `plant.kind` with its defaults where it is absent,
/// so that the scenario records every value its plant runs with.
pub fn fill_sections(s: &mut Scenario) {
    match s.plant.kind {
        PlantKind::VoiceCoil => {}
        PlantKind::DcMotor => {
            s.dc_motor.get_or_insert_with(Default::default);
        }
        PlantKind::Pendulum => {
            s.pendulum.get_or_insert_with(Default::default);
        }
    }
}

/// The nominal model of scenario `s`'s plant (see [`Scenario::nominal`]).
pub fn nominal_of(s: &Scenario) -> Nominal {
    match s.plant.kind {
        PlantKind::VoiceCoil => Nominal {
            mass: s.plant.mass,
            gain: s.plant.gain,
            lag: s.plant.lag,
            feedforward: s.plant.gravity_compensation,
        },
        PlantKind::DcMotor => s.dc_motor.clone().unwrap_or_default().nominal(),
        PlantKind::Pendulum => s.pendulum.clone().unwrap_or_default().nominal(),
    }
}

/// The nominal model a plant presents to the surface, the gain rules and the design
/// formulas: the lagged double integrator m·ẍ = v, μ·v̇ = K·u − v. For the voice coil these
/// are `plant.mass`, `plant.gain` and `plant.lag`; a DC motor's are J, K_t/R and L/R.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Nominal {
    /// m: mass or inertia \[kg or kg·m²\].
    pub mass: f64,
    /// K: force or torque per volt \[N/V or N·m/V\].
    pub gain: f64,
    /// μ: the actuator's time constant \[s\] (0: none).
    pub lag: f64,
    /// u_gr: the constant feedforward added to the controller's output \[V\].
    pub feedforward: f64,
}

impl Nominal {
    /// The input gain b = K/m of σ̈ = b·u \[(unit/s²)/V\].
    pub fn input_gain(&self) -> f64 {
        self.gain / self.mass
    }

    /// The first field the design formulas cannot use, as (field, value, allowed range):
    /// m > 0, K > 0, μ ≥ 0, every one finite; `None` for a usable model. The one rule, which
    /// the engine (`plant.nominal.<field>`) and the Python binding (`Plant <field>`) word.
    pub fn problem(&self) -> Option<(&'static str, f64, &'static str)> {
        [
            ("mass", self.mass, "(0, inf)", self.mass > 0.0),
            ("gain", self.gain, "(0, inf)", self.gain > 0.0),
            ("lag", self.lag, "[0, inf)", self.lag >= 0.0),
            ("feedforward", self.feedforward, "any finite number", true),
        ]
        .into_iter()
        .find(|(_, v, _, ok)| !(v.is_finite() && *ok))
        .map(|(field, v, allowed, _)| (field, v, allowed))
    }
}

/// The largest state dimension of an ODE plant.
pub const MAX_DIM: usize = 16;

/// A plant given by its ODE ẏ = f(t, y, u, d): the built-in second plants, or your own,
/// integrated by [`Ode`]'s fixed-step RK4 with the input held over each control period.
///
/// At every evaluation the engine hands `derivative` the input u \[V\] with the scenario's
/// gain ripple applied (u·K(x)/K) and d, the scenario's `[disturbance]` at this state as a
/// force on the position coordinate (friction, cogging, constant load, random force), in
/// the plant's own units; use d where your force balance has it (or ignore it and set the
/// section's components to 0).
///
/// ```
/// use smcbench_sim::plants::{Nominal, PlantModel};
///
/// /// m·ẍ = K·u − c·ẋ + d: a damped double integrator.
/// struct Damped;
/// impl PlantModel for Damped {
///     fn name(&self) -> &str { "damped" }
///     fn dim(&self) -> usize { 2 }
///     fn derivative(&self, _t: f64, y: &[f64], u: f64, d: f64, dy: &mut [f64]) {
///         dy[0] = y[1];
///         dy[1] = (2.0 * u - 0.5 * y[1] + d) / 0.4;
///     }
///     fn nominal(&self) -> Nominal {
///         Nominal { mass: 0.4, gain: 2.0, lag: 0.0, feedforward: 0.0 }
///     }
/// }
/// ```
pub trait PlantModel: Send + Sync {
    /// A name for reports (`"dc-motor"`).
    fn name(&self) -> &str;
    /// The state dimension, 2 ..= [`MAX_DIM`].
    fn dim(&self) -> usize;
    /// dy = f(t, y, u, d): `y` and `dy` have [`PlantModel::dim`] elements.
    fn derivative(&self, t: f64, y: &[f64], u: f64, d: f64, dy: &mut [f64]);
    /// The nominal model for the surface and the design formulas.
    fn nominal(&self) -> Nominal;
    /// The state at rest at position `x0` with velocity `v0` (the scenario's `plant.x0`,
    /// `plant.v0`). Default: y = (x0, v0, 0, …).
    fn initial(&self, x0: f64, v0: f64, y: &mut [f64]) {
        y.fill(0.0);
        y[0] = x0;
        y[1] = v0;
    }
    /// The position, the controlled output. Default y₀.
    fn position(&self, y: &[f64]) -> f64 {
        y[0]
    }
    /// The velocity. Default y₁.
    fn velocity(&self, y: &[f64]) -> f64 {
        y[1]
    }
    /// The actuator's output under the held input `u` (the trace's `force` column). Default:
    /// the nominal force K·u.
    fn force(&self, _y: &[f64], u: f64) -> f64 {
        self.nominal().gain * u
    }
    /// Sets what the integration does not (e.g. an algebraic current when the inductance is
    /// 0) after each period. Default: nothing.
    fn settle(&self, _y: &mut [f64], _u: f64) {}
    /// A bound, by component, of the disturbance the plant itself adds to its nominal model
    /// (|·| as a force) over x ∈ [x_min, x_max], |ẋ| ≤ v_max, |u| ≤ u_max: a DC motor's
    /// back-EMF, a pendulum's gravity. The scenario's `[disturbance]` is added to it for the
    /// summary's `disturbance_bound`. `Some(DisturbanceBound::ZERO)` states that the plant is
    /// its nominal model. Default `None`: not stated, so the summary's `disturbance_bound`,
    /// its components and the `disturbance_exceeds_*` flags are undefined (null): the
    /// scenario's components alone would understate |d| by what the plant adds unseen.
    fn disturbance_bound(
        &self,
        _x_min: f64,
        _x_max: f64,
        _v_max: f64,
        _u_max: f64,
    ) -> Option<DisturbanceBound> {
        None
    }
    /// Checks the plant's parameters (the built-in plants check their section).
    fn check(&self) -> Result<(), ScenarioError> {
        Ok(())
    }
}

/// An ODE plant with its fixed-step RK4: one control period split into `substeps` steps,
/// the scenario's disturbance evaluated at every stage.
#[derive(Clone)]
pub struct Ode {
    model: Arc<dyn PlantModel>,
    dim: usize,
    substeps: u32,
    period: f64,
    h: f64,
    disturbance: Disturbance,
}

impl std::fmt::Debug for Ode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ode")
            .field("plant", &self.model.name())
            .field("dim", &self.dim)
            .field("substeps", &self.substeps)
            .finish()
    }
}

/// The state of an ODE plant (on the stack, [`MAX_DIM`] slots).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdeState {
    /// The state; the first `dim` elements are used.
    pub y: [f64; MAX_DIM],
    /// Time t \[s\] at the start of the next period.
    pub t: f64,
    /// The actuator's output over the last period (trace `force`).
    pub force: f64,
}

impl Ode {
    /// `model` in scenario `s`: its rate, `integrator.substeps` RK4 steps per period and
    /// its `[disturbance]`. The dimension must be 2 ..= [`MAX_DIM`] and the plant's own
    /// check must pass.
    pub fn new(model: Arc<dyn PlantModel>, s: &Scenario) -> Result<Self, ScenarioError> {
        let dim = model.dim();
        if !(2..=MAX_DIM).contains(&dim) {
            return Err(ScenarioError::invalid(
                "plant.dim",
                dim,
                format!("2 ..= {MAX_DIM} state variables"),
            ));
        }
        model.check()?;
        let substeps = s.integrator.substeps.max(1);
        Ok(Self {
            model,
            dim,
            substeps,
            period: 1.0 / s.sensor.rate,
            h: 1.0 / s.sensor.rate / substeps as f64,
            disturbance: Disturbance::new(s),
        })
    }

    /// The same plant with `substeps` RK4 steps per period (convergence studies).
    pub fn with_substeps(&self, substeps: u32) -> Self {
        let substeps = substeps.max(1);
        Self {
            substeps,
            h: self.period / substeps as f64,
            ..self.clone()
        }
    }

    /// The plant.
    pub fn model(&self) -> &dyn PlantModel {
        &*self.model
    }

    /// The initial state at (x0, v0).
    pub fn initial(&self, x0: f64, v0: f64) -> OdeState {
        let mut y = [0.0; MAX_DIM];
        self.model.initial(x0, v0, &mut y[..self.dim]);
        OdeState {
            y,
            t: 0.0,
            force: self.model.force(&y[..self.dim], 0.0),
        }
    }

    /// Position, velocity and the actuator's output.
    #[inline]
    pub fn observe(&self, s: &OdeState) -> (f64, f64, f64) {
        let y = &s.y[..self.dim];
        (self.model.position(y), self.model.velocity(y), s.force)
    }

    /// Whether every state variable is finite.
    #[inline]
    pub fn finite(&self, s: &OdeState) -> bool {
        s.y[..self.dim].iter().all(|v| v.is_finite())
    }

    /// f at (t, y) with the input u and random force `fr` held.
    #[inline]
    fn eval(&self, t: f64, y: &[f64], u: f64, fr: f64, dy: &mut [f64]) {
        let m = &*self.model;
        let x = m.position(y);
        let d = self.disturbance.force(x, m.velocity(y)) + fr;
        m.derivative(t, y, u * self.disturbance.gain_factor(x), d, dy);
    }

    /// One control period with u and the random force `fr` held: `substeps` classical
    /// RK4 steps.
    pub fn step(&self, s: &mut OdeState, u: f64, fr: f64) {
        let n = self.dim;
        let h = self.h;
        let mut k = [[0.0; MAX_DIM]; 4];
        let mut tmp = [0.0; MAX_DIM];
        let t0 = s.t;
        for i in 0..self.substeps {
            let t = t0 + i as f64 * h;
            let y = s.y;
            self.eval(t, &y[..n], u, fr, &mut k[0][..n]);
            for j in 0..n {
                tmp[j] = y[j] + 0.5 * h * k[0][j];
            }
            self.eval(t + 0.5 * h, &tmp[..n], u, fr, &mut k[1][..n]);
            for j in 0..n {
                tmp[j] = y[j] + 0.5 * h * k[1][j];
            }
            self.eval(t + 0.5 * h, &tmp[..n], u, fr, &mut k[2][..n]);
            for j in 0..n {
                tmp[j] = y[j] + h * k[2][j];
            }
            self.eval(t + h, &tmp[..n], u, fr, &mut k[3][..n]);
            for j in 0..n {
                s.y[j] = y[j] + h / 6.0 * (k[0][j] + 2.0 * k[1][j] + 2.0 * k[2][j] + k[3][j]);
            }
        }
        s.t = t0 + self.substeps as f64 * h;
        self.model.settle(&mut s.y[..n], u);
        s.force = self.model.force(&s.y[..n], u);
    }
}

/// The plant of an engine: the voice coil with its own integrator, or an ODE plant.
#[derive(Clone, Debug)]
pub enum Model {
    /// The voice coil (and the double integrator, its special case).
    VoiceCoil(Plant),
    /// A built-in second plant or your own.
    Ode(Ode),
}

impl Model {
    /// The plant of a validated scenario (`plant.kind`).
    pub fn of(s: &Scenario) -> Result<Self, ScenarioError> {
        Ok(match s.plant.kind.builtin(s) {
            None => Self::VoiceCoil(Plant::new(s)),
            Some(m) => Self::Ode(Ode::new(m, s)?),
        })
    }

    /// The plant's name (`"voice-coil"`, a user plant's own).
    pub fn name(&self) -> &str {
        match self {
            Self::VoiceCoil(_) => PlantKind::VoiceCoil.name(),
            Self::Ode(o) => o.model.name(),
        }
    }
}

/// The state the engine keeps for either kind of plant.
pub(crate) trait Dynamics {
    type State: Copy;
    fn start(&self, s: &Scenario) -> Self::State;
    fn finite(&self, y: &Self::State) -> bool;
    /// (x, ẋ, force)
    fn observe(&self, y: &Self::State) -> (f64, f64, f64);
    fn advance(&self, y: &mut Self::State, u: f64, d: f64);
}

impl Dynamics for Plant {
    type State = State;
    #[inline(always)]
    fn start(&self, s: &Scenario) -> State {
        Plant::initial_state(s)
    }
    #[inline(always)]
    fn finite(&self, y: &State) -> bool {
        y.x.is_finite() && y.xdot.is_finite() && y.v.is_finite()
    }
    #[inline(always)]
    fn observe(&self, y: &State) -> (f64, f64, f64) {
        (y.x, y.xdot, y.v)
    }
    #[inline(always)]
    fn advance(&self, y: &mut State, u: f64, d: f64) {
        self.step(y, u, d)
    }
}

impl Dynamics for Ode {
    type State = OdeState;
    fn start(&self, s: &Scenario) -> OdeState {
        self.initial(s.plant.x0, s.plant.v0)
    }
    #[inline]
    fn finite(&self, y: &OdeState) -> bool {
        Ode::finite(self, y)
    }
    #[inline]
    fn observe(&self, y: &OdeState) -> (f64, f64, f64) {
        Ode::observe(self, y)
    }
    #[inline]
    fn advance(&self, y: &mut OdeState, u: f64, d: f64) {
        self.step(y, u, d)
    }
}

/// A finite value in its range, or the error naming the key, the value and the range.
pub(crate) fn check(key: &str, v: f64, allowed: &str, ok: bool) -> Result<(), ScenarioError> {
    if !v.is_finite() {
        return Err(ScenarioError::invalid(
            key,
            crate::scenario::compact(v),
            "a finite number",
        ));
    }
    if !ok {
        return Err(ScenarioError::invalid(
            key,
            crate::scenario::compact(v),
            allowed,
        ));
    }
    Ok(())
}

/// The range [min, max] of sin over [a, b].
pub(crate) fn sin_range(a: f64, b: f64) -> (f64, f64) {
    use std::f64::consts::{FRAC_PI_2, TAU};
    let (a, b) = (a.min(b), a.max(b));
    let contains = |c: f64| ((a - c) / TAU).ceil() * TAU + c <= b;
    let (sa, sb) = (libm::sin(a), libm::sin(b));
    let max = if contains(FRAC_PI_2) { 1.0 } else { sa.max(sb) };
    let min = if contains(-FRAC_PI_2) {
        -1.0
    } else {
        sa.min(sb)
    };
    (min, max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_range_cases() {
        assert_eq!(sin_range(0.0, 2.0).1, 1.0);
        assert_eq!(sin_range(0.0, 2.0).0, 0.0);
        assert_eq!(sin_range(4.0, 5.0).0, -1.0);
        let (lo, hi) = sin_range(-0.1, 0.2);
        assert!((lo - (-0.1f64).sin()).abs() < 1e-15 && (hi - 0.2f64.sin()).abs() < 1e-15);
        assert_eq!(sin_range(7.0, 8.0).1, 1.0); // π/2 + 2π ≈ 7.85
    }

    /// ẍ = u: RK4 is exact for a cubic in t, so a held input gives the closed form.
    #[test]
    fn rk4_is_exact_on_the_double_integrator() {
        struct Di;
        impl PlantModel for Di {
            fn name(&self) -> &str {
                "di"
            }
            fn dim(&self) -> usize {
                2
            }
            fn derivative(&self, _: f64, y: &[f64], u: f64, d: f64, dy: &mut [f64]) {
                dy[0] = y[1];
                dy[1] = u + d;
            }
            fn nominal(&self) -> Nominal {
                Nominal {
                    mass: 1.0,
                    gain: 1.0,
                    lag: 0.0,
                    feedforward: 0.0,
                }
            }
        }
        let mut sc = Scenario::paper_default();
        sc.disturbance.coulomb = 0.0;
        sc.disturbance.viscous = 0.0;
        sc.disturbance.cogging = 0.0;
        sc.integrator.substeps = 3;
        let ode = Ode::new(Arc::new(Di), &sc).unwrap();
        let mut s = ode.initial(0.0, 0.1);
        for _ in 0..1000 {
            ode.step(&mut s, -0.5, 0.0);
        }
        assert!((s.y[0] - (0.01 - 0.0025)).abs() < 1e-14, "{}", s.y[0]);
        assert!((s.y[1] - 0.05).abs() < 1e-13);
        assert!((s.t - 0.1).abs() < 1e-12);
        assert_eq!(s.force, -0.5);
    }

    #[test]
    fn a_dimension_out_of_range_is_refused() {
        struct Big;
        impl PlantModel for Big {
            fn name(&self) -> &str {
                "big"
            }
            fn dim(&self) -> usize {
                17
            }
            fn derivative(&self, _: f64, _: &[f64], _: f64, _: f64, _: &mut [f64]) {}
            fn nominal(&self) -> Nominal {
                Nominal {
                    mass: 1.0,
                    gain: 1.0,
                    lag: 0.0,
                    feedforward: 0.0,
                }
            }
        }
        let e = Ode::new(Arc::new(Big), &Scenario::paper_default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("plant.dim") && e.contains("17") && e.contains("2 ..= 16"),
            "{e}"
        );
    }
}
