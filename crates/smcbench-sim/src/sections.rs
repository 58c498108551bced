//! The sections of a scenario file (docs/model.md §11): plain serde records in SI units, one
//! per runtime part. Each runtime part is built from its own sections (`setup`), so the parts
//! never see the whole scenario.

use serde::{Deserialize, Serialize};

/// Which sliding surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceKind {
    /// σ = e + δ·w|w|, δ = α·m/(K·U).
    Terminal,
    /// σ = e.
    Position,
    /// σ = e + c·w.
    Linear,
}

/// `[plant]`: which plant (`kind`), where it starts (`x0`, `v0`), and the voice-coil actuator
/// m ẍ = v − G + d, μ v̇ = K(x)u − v (eq. (28)–(29)) whose parameters the other keys are. The
/// other kinds read their own section (`[dc_motor]`, `[pendulum]`) and not these.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSection {
    /// The plant: `"voice-coil"` (default), `"dc-motor"`, `"pendulum"`. Left out of the
    /// serialized form at its default.
    #[serde(
        default,
        skip_serializing_if = "crate::plants::PlantKind::is_voice_coil"
    )]
    pub kind: crate::plants::PlantKind,
    /// Mover mass m \[kg\]. Default 0.538.
    pub mass: f64,
    /// Input gain K \[N/V\]. Default 3.28.
    pub gain: f64,
    /// Gravity load G \[N\], acting against +x. Default 5.27.
    pub gravity: f64,
    /// Coil time constant μ \[s\]; 0 removes the lag. Default 1.2e-3.
    pub lag: f64,
    /// Gravity compensation u_gr \[V\]. Default 1.61.
    pub gravity_compensation: f64,
    /// Initial position x(0) \[m\]. Default 0.
    pub x0: f64,
    /// Initial velocity ẋ(0) \[m/s\]. Default 0.
    pub v0: f64,
}

/// `[disturbance]`: the components of d (docs/model.md §3), each switchable (0 turns it off).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSection {
    /// Coulomb friction F_c \[N\] (−F_c·tanh(ẋ/v_s)). Default 0.25.
    pub coulomb: f64,
    /// Coulomb smoothing velocity v_s \[m/s\]. Default 1e-3.
    pub coulomb_velocity: f64,
    /// Viscous friction b \[N·s/m\]. Default 1.0.
    pub viscous: f64,
    /// Cogging amplitude F_cog \[N\] (F_cog·sin(2πx/p_cog)). Default 0.2.
    pub cogging: f64,
    /// Cogging period p_cog \[m\]. Default 1e-2.
    pub cogging_period: f64,
    /// Input-gain ripple κ [-]: K(x) = K(1 + κ sin(2πx/p_K)). Default 0.
    pub gain_ripple: f64,
    /// Gain-ripple period p_K \[m\]. Default 1e-2.
    pub gain_ripple_period: f64,
    /// Constant load F_0 \[N\]. Default 0.
    pub constant: f64,
    /// Bound of the band-limited random force \[N\]; 0 turns it off. Default 0.
    pub random: f64,
    /// Bandwidth of the random force \[Hz\]. Default 50.
    #[serde(default = "default_random_bandwidth")]
    pub random_bandwidth: f64,
    /// The design bound D of |d| \[N\]. Default 1 (paper, Sec. III-A).
    pub bound: f64,
}

fn default_random_bandwidth() -> f64 {
    50.0
}

/// `[sensor]`: sampling, noise, quantization and delay (docs/model.md §4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSection {
    /// Control and sampling rate f_s \[Hz\]. Default 10 000.
    pub rate: f64,
    /// Standard deviation σ_n of the Gaussian position noise \[m\]. Default 4.58e-5.
    pub noise_std: f64,
    /// Quantization step \[m\]; 0 means none. Default 0.
    pub quantization: f64,
    /// Delay of the measurement in whole samples. Default 0.
    pub delay: u32,
}

/// `[estimator]`: the velocity low-pass (docs/model.md §5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorSection {
    /// Cut-off f_c \[Hz\]. Default 1000.
    pub cutoff: f64,
}

/// `[surface]` (docs/model.md §6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSection {
    /// Surface kind. Default terminal.
    pub kind: SurfaceKind,
    /// Terminal-surface factor α \[-\]. Default 1.2.
    pub alpha: f64,
    /// Linear-surface slope c \[s\]. Default 0.01.
    pub slope: f64,
}

/// `[metrics]` (docs/model.md §8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSection {
    /// Settling band as a fraction of the step |x_r − x0| \[-\]. Default 0.01.
    pub band: f64,
    /// Start t_ss of the steady-state window \[s\]. Default 0.6.
    pub steady_from: f64,
    /// Lowest frequency searched for chattering \[Hz\]. Default 10.
    #[serde(default = "default_chatter_min_freq")]
    pub chatter_min_freq: f64,
}

fn default_chatter_min_freq() -> f64 {
    10.0
}

/// `[integrator]`: the plant integrator between samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSection {
    /// Integration steps per control sample, 1 ..= 1024. Default 1.
    pub substeps: u32,
}

impl Default for IntegratorSection {
    fn default() -> Self {
        Self { substeps: 1 }
    }
}
