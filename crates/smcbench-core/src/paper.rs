//! The paper's experiment (the voice-coil rig of its Section IV): the one place its numbers
//! live in code. The C ABI's `smc_paper_params`, the default gain of `smcbench chatter` and of
//! Python's `chatter`, and the tests that need the rig take them from here;
//! `scenarios/default.toml` holds the same values for the simulator, and a test of
//! `smcbench-sim` (`the_paper_constants_are_the_default_scenario`) checks each against it.
//! The laws' own defaults (U, β₁, β₂, β, γ, the estimator) are their parameter types'
//! `Default`s.

/// Mover mass m \[kg\].
pub const MASS: f64 = 0.538;
/// Input gain K \[N/V\].
pub const GAIN: f64 = 3.28;
/// Coil time constant μ \[s\].
pub const LAG: f64 = 0.0012;
/// Gravity force G \[N\], acting against +x.
pub const GRAVITY: f64 = 5.27;
/// Gravity feed-forward u_gr \[V\].
pub const GRAVITY_COMPENSATION: f64 = 1.61;
/// Design bound D of the disturbance \[N\].
pub const DISTURBANCE_BOUND: f64 = 1.0;
/// The reference step x_r from rest \[m\].
pub const STEP: f64 = 0.015;
/// The terminal surface's α (δ = α·m/(K·U)).
pub const ALPHA: f64 = 1.2;
/// The linear surface's slope \[s\].
pub const LINEAR_SLOPE: f64 = 0.01;
/// The control rate f_s \[Hz\].
pub const RATE: f64 = 10_000.0;
/// The sensor noise σ_n \[m\].
pub const NOISE_STD: f64 = 4.58e-5;
/// The plant gain of the harmonic balance, g = K/m \[(m/s²)/V\].
pub const CHATTER_GAIN: f64 = GAIN / MASS;
