//! The identifiable parameters ([`Parameter`]), what `fix` holds ([`Held`]) and the
//! parameters' fit units.

use smcbench_sim::Scenario;

/// An identifiable parameter of the voice-coil model, in the order of every per-parameter
/// table here ([`PARAMETERS`], [`scenario_parameters`], [`Identification::parameters`](super::Identification::parameters)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Parameter {
    /// The input gain K \[N/V\].
    Gain,
    /// The coil time constant μ \[s\].
    Lag,
    /// K·u_gr − G, the net force at u_sm = 0 \[N\].
    GravityResidual,
    /// The Coulomb friction F_c \[N\].
    Coulomb,
    /// The viscous friction b \[N s/m\].
    Viscous,
    /// The cogging amplitude F_cog \[N\] (its period is held or searched).
    Cogging,
}

use Parameter::{Cogging, Coulomb, Gain, GravityResidual, Lag, Viscous};

impl Parameter {
    /// Every parameter, in table order.
    pub const ALL: [Parameter; 6] = [Gain, Lag, GravityResidual, Coulomb, Viscous, Cogging];

    /// Its place in the per-parameter tables.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Its name (as `fix` takes it and the tables print it).
    pub const fn name(self) -> &'static str {
        match self {
            Gain => "gain",
            Lag => "lag",
            GravityResidual => "gravity_residual",
            Coulomb => "coulomb",
            Viscous => "viscous",
            Cogging => "cogging",
        }
    }

    /// Its unit.
    pub const fn unit(self) -> &'static str {
        match self {
            Gain => "N/V",
            Lag => "s",
            GravityResidual | Coulomb | Cogging => "N",
            Viscous => "N s/m",
        }
    }

    /// What it is, in a few words.
    pub const fn meaning(self) -> &'static str {
        match self {
            Gain => "input gain K",
            Lag => "coil time constant mu",
            GravityResidual => "K u_gr - G, the net force at u_sm = 0",
            Coulomb => "Coulomb friction F_c",
            Viscous => "viscous friction b",
            Cogging => "cogging amplitude F_cog (period held)",
        }
    }

    /// The parameter named `name`.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// Internal scale (the fit works in these units; μ enters as ln(μ/1 ms), so it stays
    /// positive, see [`to_fit`]).
    pub(super) const fn scale(self) -> f64 {
        match self {
            Lag => 1e-3,
            Gain | GravityResidual | Coulomb | Viscous | Cogging => 1.0,
        }
    }

    /// Typical magnitude (in fit units) for the finite-difference steps.
    pub(super) const fn typical(self) -> f64 {
        match self {
            Gain | Lag => 1.0,
            GravityResidual | Coulomb | Viscous | Cogging => 0.1,
        }
    }
}

/// The identifiable parameters: name (for `fix` and the table), unit, meaning, in the order
/// of [`Parameter::ALL`] (from which it is built).
pub const PARAMETERS: [(&str, &str, &str); 6] = {
    let mut t = [("", "", ""); 6];
    let mut i = 0;
    while i < 6 {
        let p = Parameter::ALL[i];
        t[i] = (p.name(), p.unit(), p.meaning());
        i += 1;
    }
    t
};

/// What an identification holds at the scenario's value (`fix`): a parameter, or the
/// measurement delay (held unless searched).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Held {
    /// A model parameter.
    Parameter(Parameter),
    /// The measurement delay, `sensor.delay`.
    Delay,
}

impl std::fmt::Display for Held {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Held::Parameter(p) => p.name(),
            Held::Delay => "delay",
        })
    }
}

impl std::str::FromStr for Held {
    type Err = String;
    /// A parameter's name or `delay`; else why not.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        if s == "delay" {
            return Ok(Held::Delay);
        }
        Parameter::parse(s).map(Held::Parameter).ok_or_else(|| {
            let names: Vec<&str> = Parameter::ALL.iter().map(|p| p.name()).collect();
            format!("not a parameter (allowed: {}, delay)", names.join(", "))
        })
    }
}

/// Parameter j in fit units: value/scale, and ln(μ/1 ms) for the lag.
pub(super) fn to_fit(j: usize, v: f64) -> f64 {
    let p = Parameter::ALL[j];
    if p == Lag {
        (v / p.scale()).ln()
    } else {
        v / p.scale()
    }
}

/// The inverse of [`to_fit`].
pub(super) fn from_fit(j: usize, t: f64) -> f64 {
    let p = Parameter::ALL[j];
    if p == Lag {
        p.scale() * t.exp()
    } else {
        t * p.scale()
    }
}

/// The parameter values of a scenario, in the order of [`PARAMETERS`].
pub fn scenario_parameters(s: &Scenario) -> [f64; 6] {
    Parameter::ALL.map(|p| match p {
        Gain => s.plant.gain,
        Lag => s.plant.lag,
        GravityResidual => s.plant.gain * s.plant.gravity_compensation - s.plant.gravity,
        Coulomb => s.disturbance.coulomb,
        Viscous => s.disturbance.viscous,
        Cogging => s.disturbance.cogging,
    })
}
