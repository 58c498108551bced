//! What `compare` and `sweep` run: a built-in controller kind, or your own controller.

use std::fmt;
use std::sync::Arc;

use crate::arg::Arg;
use smcbench_core::AnyController;
use smcbench_sim::plants::{Nominal, PlantModel};
use smcbench_sim::{
    ControllerKind, DynController, Engine, Metrics, Observer, RunSummary, ScenarioError,
    ValidScenario,
};

type BuildPlant =
    dyn Fn(&ValidScenario) -> Result<Arc<dyn PlantModel>, ScenarioError> + Send + Sync;

/// Your own plant for the benchmark ([`crate::compare::compare_on`]): a name for reports and
/// a function that builds it for a scenario (called once per scenario: the base and each
/// robustness variant, whose `[disturbance]`, sensor and estimator it runs under).
#[derive(Clone)]
pub struct CustomPlant {
    name: String,
    build: Arc<BuildPlant>,
}

impl CustomPlant {
    /// A plant built by `build` for each scenario it runs on; named by its
    /// [`PlantModel::name`].
    pub fn new<P, F>(build: F) -> Self
    where
        P: PlantModel + 'static,
        F: Fn(&ValidScenario) -> Result<P, ScenarioError> + Send + Sync + 'static,
    {
        Self {
            name: String::new(),
            build: Arc::new(move |s| Ok(Arc::new(build(s)?) as Arc<dyn PlantModel>)),
        }
    }

    /// The same plant whatever the scenario.
    pub fn fixed(plant: Arc<dyn PlantModel>) -> Self {
        Self {
            name: plant.name().to_string(),
            build: Arc::new(move |_| Ok(plant.clone())),
        }
    }

    /// The plant for scenario `s`.
    pub fn build(&self, s: &ValidScenario) -> Result<Arc<dyn PlantModel>, ScenarioError> {
        (self.build)(s)
    }

    /// Its name, as [`CustomPlant::fixed`] was given it (empty for [`CustomPlant::new`] until
    /// built: the name is the built plant's).
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl fmt::Debug for CustomPlant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CustomPlant")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

type Build = dyn Fn(&ValidScenario) -> Result<Box<dyn DynController>, ScenarioError> + Send + Sync;

/// Your own controller for the benchmark: a name for reports and a function that builds it
/// for a scenario (it is called once per scenario: the base and each robustness variant).
#[derive(Clone)]
pub struct CustomController {
    name: String,
    build: Arc<Build>,
}

impl CustomController {
    /// A controller named `name` (it must differ from the built-in names), built by `build`
    /// for each scenario it runs on.
    pub fn new<C, F>(name: impl Into<String>, build: F) -> Self
    where
        C: DynController + 'static,
        F: Fn(&ValidScenario) -> Result<C, ScenarioError> + Send + Sync + 'static,
    {
        Self {
            name: name.into(),
            build: Arc::new(move |s| Ok(Box::new(build(s)?) as Box<dyn DynController>)),
        }
    }

    /// Its name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl fmt::Debug for CustomController {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CustomController")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

/// A controller in a benchmark.
#[derive(Clone, Debug)]
pub enum Contender {
    /// One of the built-in kinds, with the scenario's `[controller]` parameters.
    Builtin(ControllerKind),
    /// Your own.
    Custom(CustomController),
}

impl From<ControllerKind> for Contender {
    fn from(k: ControllerKind) -> Self {
        Self::Builtin(k)
    }
}

impl From<CustomController> for Contender {
    fn from(c: CustomController) -> Self {
        Self::Custom(c)
    }
}

impl Contender {
    /// The name in reports and summaries.
    pub fn name(&self) -> &str {
        match self {
            Self::Builtin(k) => k.name(),
            Self::Custom(c) => c.name(),
        }
    }

    /// The built-in kind, if it is one.
    pub fn kind(&self) -> Option<ControllerKind> {
        match self {
            Self::Builtin(k) => Some(*k),
            Self::Custom(_) => None,
        }
    }

    /// The ready-to-run loop on `s`.
    pub fn engine(&self, s: &ValidScenario) -> Result<Runner, ScenarioError> {
        self.engine_on(s, None)
    }

    /// The ready-to-run loop on `s`, on `plant` when one is given (else `s`'s own).
    pub fn engine_on(
        &self,
        s: &ValidScenario,
        plant: Option<&CustomPlant>,
    ) -> Result<Runner, ScenarioError> {
        let plant = plant.map(|p| p.build(s)).transpose()?;
        Ok(match (self, plant) {
            (Self::Builtin(k), None) => Runner::Builtin(Engine::new(s, *k)?),
            (Self::Builtin(k), Some(p)) => Runner::Builtin(Engine::new(s, *k)?.with_plant(p)?),
            (Self::Custom(c), None) => Runner::Custom(Engine::custom(s, &c.name, (c.build)(s)?)?),
            (Self::Custom(c), Some(p)) => {
                Runner::Custom(Engine::custom(s, &c.name, (c.build)(s)?)?.custom_on_plant(p)?)
            }
        })
    }
}

/// Checks a list of contenders: at least one, names unique, custom names not built-in ones.
pub fn check_contenders(list: &[Contender]) -> crate::Result<()> {
    if list.is_empty() {
        return Err(crate::Error::argument(crate::message![
            Arg::Controllers,
            ": name at least one controller"
        ]));
    }
    for (i, c) in list.iter().enumerate() {
        if list[..i].iter().any(|d| d.name() == c.name()) {
            return Err(crate::Error::argument(crate::message![
                Arg::Controllers,
                format!(": {} is listed twice", c.name())
            ]));
        }
        if let Contender::Custom(cc) = c {
            if ControllerKind::parse(cc.name()).is_some() || cc.name().trim().is_empty() {
                return Err(crate::Error::input(format!(
                    "custom controller name `{}`: allowed a non-empty name other than the built-in ones",
                    cc.name()
                )));
            }
        }
    }
    Ok(())
}

/// A built loop, built-in (static dispatch) or custom (boxed).
#[derive(Clone, Debug)]
pub enum Runner {
    /// A built-in kind.
    Builtin(Engine<AnyController>),
    /// A custom controller.
    Custom(Engine<Box<dyn DynController>>),
}

impl Runner {
    /// One run with `seed`.
    pub fn run(&self, seed: u64, observer: &mut impl Observer) -> Metrics {
        match self {
            Self::Builtin(e) => e.run(seed, observer),
            Self::Custom(e) => e.run(seed, observer),
        }
    }

    /// The metrics of one run per seed through the batched engine (bit for bit
    /// [`Runner::run`] per seed; see `smcbench_sim::batch`).
    pub fn run_many(&self, seeds: &[u64]) -> Vec<Metrics> {
        match self {
            Self::Builtin(e) => e.run_many(seeds),
            Self::Custom(e) => e.run_many(seeds),
        }
    }

    /// The summary of a run's metrics.
    pub fn summary(&self, seed: u64, m: &Metrics) -> RunSummary {
        match self {
            Self::Builtin(e) => e.summary(seed, m),
            Self::Custom(e) => e.summary(seed, m),
        }
    }

    /// The plant's nominal model.
    pub fn nominal(&self) -> Nominal {
        match self {
            Self::Builtin(e) => e.nominal(),
            Self::Custom(e) => e.nominal(),
        }
    }

    /// The scenario.
    pub fn scenario(&self) -> &ValidScenario {
        match self {
            Self::Builtin(e) => e.scenario(),
            Self::Custom(e) => e.scenario(),
        }
    }
}
