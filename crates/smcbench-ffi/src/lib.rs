//! # smcbench-ffi
//!
//! The C ABI of the smcbench control loop (velocity estimator + sliding surface + σ_M
//! detector + law), in double (`SmcLoop`) and single precision (`SmcLoopF32`). The header is
//! `include/smcbench.h`, generated from this file by cbindgen (`crates/smcbench-ffi/check-header.sh`
//! regenerates it and fails when the committed one differs).
//!
//! ```c
//! SmcParams p;
//! smc_params_default(&p);          /* the paper's ES-SOSMC */
//! SmcLoop loop;                    /* caller-owned, fixed size, no allocation */
//! int rc = smc_loop_init(&loop, &p);
//! if (rc != SMC_OK) { puts(smc_error_message(rc)); return 1; }
//! SmcStep s = smc_loop_update(&loop, x_meas - x_ref);   /* in the 10 kHz interrupt */
//! ```
//!
//! Contract of every entry point: a null pointer is refused (an error code, or an invalid
//! step), nothing allocates, nothing panics (there is no indexing, unwrapping or arithmetic
//! that can fail on this side; the core's update is panic-free by design, and an `extern "C"`
//! function aborts rather than unwinds into C). A loop that was not initialized by a
//! successful `smc_loop_init` (its `magic` word is not set) gives invalid steps.
//!
//! A corrupted loop gives invalid steps too, never undefined behaviour: the last word of the
//! storage holds a checksum of the magic word and every other storage word (the controller's
//! tag, its parameters and its state), sealed by `smc_loop_init` and after every update and
//! reset, and checked before the storage is read as a loop. A mismatch (a flipped bit, a stray
//! write, a `memset`) clears the magic word: the loop is uninitialized until the next
//! `smc_loop_init`. The checksum detects accidents, not forgery.
//!
//! The f32 loop is built from the same double-precision `SmcParams`: the f64 loop is built and
//! validated, then every parameter is rounded to f32 once and validated again (as
//! `controller.precision = "f32"` does in the simulator), so both languages and the
//! simulator run the same f32 numbers.
#![no_std]
// Raw pointers from C: this is the one crate of the workspace that needs `unsafe`. Every
// unsafe block dereferences a pointer that was checked for null, into storage whose size and
// alignment are checked at compile time below.
#![allow(unsafe_code)]

// on a host the C library links std's panic runtime (never entered: nothing here panics); on
// a bare-metal target a C firmware, and a Rust one that links this crate, get this halting
// handler
#[cfg(not(target_os = "none"))]
extern crate std;

#[cfg(target_os = "none")]
#[panic_handler]
fn halt(_: &core::panic::PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}

pub mod pil;

use core::ffi::{c_char, c_int, CStr};
use core::mem::{align_of, size_of};

use smcbench_core::controller::{AnyController, ControlLoop};
use smcbench_core::{
    Branch, DetectorKind, EsSosmc, EsSosmcParams, EstimatorParams, Param, ParamError, Pid,
    PidParams, Reason, Smc1, Smc1Params, Sosmc, SosmcParams, SuperTwisting, SuperTwistingParams,
    Surface, Tsm, TsmParams, Twisting, TwistingParams,
};

// The negative codes are written `0 - n` because cbindgen parenthesizes a binary expression:
// `#define SMC_ERR_NULL (0 - 1)` expands safely in any C expression, where `-1` would turn
// `x-SMC_ERR_NULL` into `x--1`.

/// Success.
pub const SMC_OK: i32 = 0;
/// A pointer argument was null.
pub const SMC_ERR_NULL: i32 = 0 - 1;
/// `kind` is not one of the `SMC_KIND_*` values.
pub const SMC_ERR_KIND: i32 = 0 - 2;
/// `surface` is not one of the `SMC_SURFACE_*` values.
pub const SMC_ERR_SURFACE: i32 = 0 - 3;
/// `detector` is not one of the `SMC_DETECTOR_*` values.
pub const SMC_ERR_DETECTOR: i32 = 0 - 4;
/// A parameter is out of range (kept for the ABI: every parameter has its own pair of codes,
/// `SMC_ERR_<PARAM>` and `SMC_ERR_<PARAM>_NOT_FINITE`, -10 and below).
pub const SMC_ERR_PARAM: i32 = 0 - 5;

/// Terminal SM control (u ∈ {−U, U}).
pub const SMC_KIND_TSM: i32 = 0;
/// Sub-optimal SM control.
pub const SMC_KIND_SOSMC: i32 = 1;
/// Energy-saving sub-optimal SM control (u ∈ {−U, 0, U}).
pub const SMC_KIND_ES_SOSMC: i32 = 2;
/// Twisting (peer).
pub const SMC_KIND_TWISTING: i32 = 3;
/// Super-twisting (peer).
pub const SMC_KIND_SUPER_TWISTING: i32 = 4;
/// First-order SM on the linear surface e + slope·w (peer).
pub const SMC_KIND_SMC1: i32 = 5;
/// Saturated PD/PID (peer).
pub const SMC_KIND_PD: i32 = 6;

/// Terminal surface σ = e + δ·w|w| with δ = α·m/(K·U) from `alpha`, `mass`, `gain`, `amplitude`.
pub const SMC_SURFACE_TERMINAL: i32 = 0;
/// Terminal surface with δ given directly (`delta`).
pub const SMC_SURFACE_TERMINAL_DELTA: i32 = 1;
/// σ = e.
pub const SMC_SURFACE_POSITION: i32 = 2;
/// σ = e + slope·w.
pub const SMC_SURFACE_LINEAR: i32 = 3;

/// σ_M at a sign change of the sample difference.
pub const SMC_DETECTOR_SAMPLE: i32 = 0;
/// Peak confirmed after a retreat of more than `hysteresis` (m).
pub const SMC_DETECTOR_HYSTERESIS: i32 = 1;
/// `sample` plus the stall rule (`stall_window`, `stall_band`).
pub const SMC_DETECTOR_STALL: i32 = 2;
/// Hysteresis = `noise_gain` × the online σ-noise estimate, plus the stall rule.
pub const SMC_DETECTOR_ADAPTIVE: i32 = 3;

/// Full amplitude.
pub const SMC_BRANCH_ON: i32 = 0;
/// SOSMC's modulated branch.
pub const SMC_BRANCH_MODULATED: i32 = 1;
/// Control off (ES-SOSMC's zero band).
pub const SMC_BRANCH_OFF: i32 = 2;
/// The initializing phase eq. (13).
pub const SMC_BRANCH_INIT: i32 = 3;
/// The sample was rejected (non-finite input, or the loop is not initialized): u_sm = 0.
pub const SMC_BRANCH_INVALID: i32 = 4;
/// A continuous law inside its limits.
pub const SMC_BRANCH_CONTINUOUS: i32 = 5;
/// A law clipped to ±U.
pub const SMC_BRANCH_SATURATED: i32 = 6;

/// Every parameter of the control loop. Fill it with `smc_params_default`, change what you
/// need, pass it to `smc_loop_init` (or `smc_loop_init_f32`). SI units.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcParams {
    /// `SMC_KIND_*`.
    pub kind: i32,
    /// `SMC_SURFACE_*` (TSM, SOSMC, ES-SOSMC; the peers use their own surfaces).
    pub surface: i32,
    /// Switching amplitude U (V) > 0.
    pub amplitude: f64,
    /// ES-SOSMC upper threshold β₁ ∈ [0, 1).
    pub beta1: f64,
    /// ES-SOSMC lower threshold β₂ ∈ (−1, β₁].
    pub beta2: f64,
    /// SOSMC anticipation factor β ∈ [0, 1).
    pub beta: f64,
    /// SOSMC modulation factor γ* ≥ 1.
    pub gamma: f64,
    /// Terminal surface α > 0 (`SMC_SURFACE_TERMINAL`).
    pub alpha: f64,
    /// Moving mass m (kg) > 0 (`SMC_SURFACE_TERMINAL`).
    pub mass: f64,
    /// Force gain K (N/V) > 0 (`SMC_SURFACE_TERMINAL`).
    pub gain: f64,
    /// δ (s²/m) > 0 (`SMC_SURFACE_TERMINAL_DELTA`).
    pub delta: f64,
    /// Slope c (s) ≥ 0 of `SMC_SURFACE_LINEAR`.
    pub slope: f64,
    /// Sampling rate f_s (Hz) > 0 (the rate `smc_loop_update` is called at).
    pub rate: f64,
    /// Velocity low-pass cut-off f_c (Hz), 0 < f_c < f_s/2.
    pub cutoff: f64,
    /// `SMC_DETECTOR_*`.
    pub detector: i32,
    /// Nonzero: run the initializing phase eq. (13) until the first extremum.
    pub init_phase: i32,
    /// Stall rule window (samples) ≥ 1 (`SMC_DETECTOR_STALL`, `SMC_DETECTOR_ADAPTIVE`).
    pub stall_window: u32,
    /// Hysteresis ε (m) ≥ 0 (`SMC_DETECTOR_HYSTERESIS`).
    pub hysteresis: f64,
    /// Stall band (m) ≥ 0.
    pub stall_band: f64,
    /// Adaptive detector: ε = noise_gain × σ-noise estimate, ≥ 0.
    pub noise_gain: f64,
    /// Twisting r₁ (V) > r₂.
    pub r1: f64,
    /// Twisting r₂ (V) ∈ (0, r₁).
    pub r2: f64,
    /// Super-twisting k₁ (V/√m) > 0.
    pub k1: f64,
    /// Super-twisting k₂ (V/s) > 0.
    pub k2: f64,
    /// Slope c (s) ≥ 0 of the smc1 and super-twisting surfaces e + c·w.
    pub peer_slope: f64,
    /// PD/PID k_p (V/m) ≥ 0.
    pub kp: f64,
    /// PD/PID k_d (V·s/m) ≥ 0.
    pub kd: f64,
    /// PD/PID k_i (V/(m·s)) ≥ 0.
    pub ki: f64,
}

/// One control step of the double-precision loop.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcStep {
    /// The sliding-mode control u_sm (V) (add your feed-forward, e.g. gravity compensation).
    pub u_sm: f64,
    /// σ (m) (NaN on an invalid sample).
    pub sigma: f64,
    /// The velocity estimate w (m/s) (NaN on an invalid sample).
    pub w: f64,
    /// The last extreme value σ_M (m).
    pub sigma_m: f64,
    /// `SMC_BRANCH_*`.
    pub branch: i32,
    /// 1: a valid sample; 0: rejected (u_sm = 0, states kept).
    pub valid: i32,
    /// 1: σ_M was updated at this sample.
    pub sigma_m_updated: i32,
}

/// One control step of the single-precision loop.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcStepF32 {
    /// u_sm (V).
    pub u_sm: f32,
    /// σ (m).
    pub sigma: f32,
    /// w (m/s).
    pub w: f32,
    /// σ_M (m).
    pub sigma_m: f32,
    /// `SMC_BRANCH_*`.
    pub branch: i32,
    /// 1: a valid sample.
    pub valid: i32,
    /// 1: σ_M was updated at this sample.
    pub sigma_m_updated: i32,
}

/// Storage words of `SmcLoop` (checked at compile time to hold the loop: 248 bytes on
/// x86_64 today, the last word is its checksum).
pub const SMC_LOOP_WORDS: usize = 32;
/// Storage words of `SmcLoopF32` (132 bytes used on x86_64 and thumbv7em today, the last
/// word is its checksum).
pub const SMC_LOOP_F32_WORDS: usize = 36;

/// The double-precision control loop: caller-owned storage of fixed size (a global, a static
/// or a stack variable); initialize it with `smc_loop_init`. Opaque: do not touch the fields
/// (a loop whose storage was changed from outside gives invalid steps until the next init).
#[repr(C)]
pub struct SmcLoop {
    /// Set by a successful `smc_loop_init`, cleared by a failed one and when the storage's
    /// checksum shows it corrupted.
    pub magic: u32,
    /// The loop's state (opaque).
    pub storage: [u64; SMC_LOOP_WORDS],
}

/// The single-precision control loop (`smc_loop_init_f32`). Opaque.
#[repr(C)]
pub struct SmcLoopF32 {
    /// Set by a successful `smc_loop_init_f32`, cleared as `SmcLoop.magic`.
    pub magic: u32,
    /// The loop's state (opaque).
    pub storage: [u32; SMC_LOOP_F32_WORDS],
}

type Loop64 = ControlLoop<AnyController<f64>, f64>;
type Loop32 = ControlLoop<AnyController<f32>, f32>;

const MAGIC_F64: u32 = 0x534d_4336; // "SMC6"
const MAGIC_F32: u32 = 0x534d_4333; // "SMC3"

// The storage holds the loop: size and alignment checked when the crate is compiled, for
// every target (a larger loop fails the build instead of overrunning the caller's struct).
// The last storage word is the checksum (`SEAL64`, `SEAL32`), the loop lies before it.
const _: () = assert!(size_of::<Loop64>() <= SEAL64 * 8);
const _: () = assert!(align_of::<Loop64>() <= align_of::<u64>());
const _: () = assert!(size_of::<Loop32>() <= SEAL32 * 4);
const _: () = assert!(align_of::<Loop32>() <= align_of::<u32>());

/// The index of the checksum word in `SmcLoop.storage` (the words before it are checked).
const SEAL64: usize = SMC_LOOP_WORDS - 1;
/// The index of the checksum word in `SmcLoopF32.storage`.
const SEAL32: usize = SMC_LOOP_F32_WORDS - 1;

// The checksums are the rounds, the four lanes and the final mix of xxHash64 and xxHash32
// over whole words, seeded with the magic word: a word's round is a bijection of the lane's
// accumulator for every word and of the word for every accumulator, the lanes' sum and the
// final mix are bijections of each lane, so a change of any one word always changes the
// checksum; changes of several words collide with a chance of about 2^-64 (f64 loop) or
// 2^-32 (f32 loop). Checked and resealed at every update: 2 × 31 (2 × 35) multiply-rotate
// rounds.
const P64: [u64; 5] = [
    0x9E37_79B1_85EB_CA87,
    0xC2B2_AE3D_27D4_EB4F,
    0x1656_67B1_9E37_79F9,
    0x85EB_CA77_C2B2_AE63,
    0x27D4_EB2F_1656_67C5,
];
const P32: [u32; 5] = [
    0x9E37_79B1,
    0x85EB_CA77,
    0xC2B2_AE3D,
    0x27D4_EB2F,
    0x1656_67B1,
];

/// The checksum of the magic word and of `storage[..SEAL64]`.
/// # Safety
/// `storage` points to the `SMC_LOOP_WORDS` words of a caller-owned `SmcLoop`.
unsafe fn checksum64(magic: u32, storage: *const u64) -> u64 {
    // four lanes, as xxHash64's: four independent multiply chains instead of one
    let seed = P64[4].wrapping_add(magic as u64);
    let mut acc = [
        seed.wrapping_add(P64[0]).wrapping_add(P64[1]),
        seed.wrapping_add(P64[1]),
        seed,
        seed.wrapping_sub(P64[0]),
    ];
    for i in 0..SEAL64 {
        // SAFETY: i < SMC_LOOP_WORDS, inside the caller's storage. Volatile: the checksum is
        // of the bytes in memory, padding of the loop included, whatever the compiler knows
        // about them.
        let w = unsafe { storage.add(i).read_volatile() };
        let a = &mut acc[i % 4];
        *a = a
            .wrapping_add(w.wrapping_mul(P64[1]))
            .rotate_left(31)
            .wrapping_mul(P64[0]);
    }
    // a sum of the lanes (rotated apart): a bijection of each lane for the others
    let mut h = acc[0]
        .rotate_left(1)
        .wrapping_add(acc[1].rotate_left(7))
        .wrapping_add(acc[2].rotate_left(12))
        .wrapping_add(acc[3].rotate_left(18));
    h ^= h >> 33;
    h = h.wrapping_mul(P64[1]);
    h ^= h >> 29;
    h = h.wrapping_mul(P64[2]);
    h ^ (h >> 32)
}

/// The checksum of the magic word and of `storage[..SEAL32]`.
/// # Safety
/// `storage` points to the `SMC_LOOP_F32_WORDS` words of a caller-owned `SmcLoopF32`.
unsafe fn checksum32(magic: u32, storage: *const u32) -> u32 {
    let seed = P32[4].wrapping_add(magic);
    let mut acc = [
        seed.wrapping_add(P32[0]).wrapping_add(P32[1]),
        seed.wrapping_add(P32[1]),
        seed,
        seed.wrapping_sub(P32[0]),
    ];
    for i in 0..SEAL32 {
        // SAFETY: as checksum64
        let w = unsafe { storage.add(i).read_volatile() };
        let a = &mut acc[i % 4];
        *a = a
            .wrapping_add(w.wrapping_mul(P32[1]))
            .rotate_left(13)
            .wrapping_mul(P32[0]);
    }
    let mut h = acc[0]
        .rotate_left(1)
        .wrapping_add(acc[1].rotate_left(7))
        .wrapping_add(acc[2].rotate_left(12))
        .wrapping_add(acc[3].rotate_left(18));
    h ^= h >> 15;
    h = h.wrapping_mul(P32[1]);
    h ^= h >> 13;
    h = h.wrapping_mul(P32[2]);
    h ^ (h >> 16)
}

// Each parameter has two codes of its own, written out and named in the header: an explicit
// value, never derived from a position, never reused (a new parameter takes the next free
// pair below -57). The values are those of smcbench 0.1.0, where they were positional.
/// `SmcParams.amplitude` is out of range: allowed (0, inf).
pub const SMC_ERR_AMPLITUDE: i32 = 0 - 10;
/// `SmcParams.amplitude` is not finite (NaN or infinite).
pub const SMC_ERR_AMPLITUDE_NOT_FINITE: i32 = 0 - 11;
/// `SmcParams.beta1` is out of range: allowed [0, 1).
pub const SMC_ERR_BETA1: i32 = 0 - 12;
/// `SmcParams.beta1` is not finite (NaN or infinite).
pub const SMC_ERR_BETA1_NOT_FINITE: i32 = 0 - 13;
/// `SmcParams.beta2` is out of range: allowed (-1, beta1].
pub const SMC_ERR_BETA2: i32 = 0 - 14;
/// `SmcParams.beta2` is not finite (NaN or infinite).
pub const SMC_ERR_BETA2_NOT_FINITE: i32 = 0 - 15;
/// `SmcParams.beta` is out of range: allowed [0, 1).
pub const SMC_ERR_BETA: i32 = 0 - 16;
/// `SmcParams.beta` is not finite (NaN or infinite).
pub const SMC_ERR_BETA_NOT_FINITE: i32 = 0 - 17;
/// `SmcParams.gamma` is out of range: allowed [1, inf).
pub const SMC_ERR_GAMMA: i32 = 0 - 18;
/// `SmcParams.gamma` is not finite (NaN or infinite).
pub const SMC_ERR_GAMMA_NOT_FINITE: i32 = 0 - 19;
/// `SmcParams.alpha` is out of range: allowed (0, inf).
pub const SMC_ERR_ALPHA: i32 = 0 - 20;
/// `SmcParams.alpha` is not finite (NaN or infinite).
pub const SMC_ERR_ALPHA_NOT_FINITE: i32 = 0 - 21;
/// `SmcParams.mass` is out of range: allowed (0, inf).
pub const SMC_ERR_MASS: i32 = 0 - 22;
/// `SmcParams.mass` is not finite (NaN or infinite).
pub const SMC_ERR_MASS_NOT_FINITE: i32 = 0 - 23;
/// `SmcParams.gain` is out of range: allowed (0, inf).
pub const SMC_ERR_GAIN: i32 = 0 - 24;
/// `SmcParams.gain` is not finite (NaN or infinite).
pub const SMC_ERR_GAIN_NOT_FINITE: i32 = 0 - 25;
/// `SmcParams.delta` is out of range: allowed (0, inf).
pub const SMC_ERR_DELTA: i32 = 0 - 26;
/// `SmcParams.delta` is not finite (NaN or infinite).
pub const SMC_ERR_DELTA_NOT_FINITE: i32 = 0 - 27;
/// `SmcParams.slope` is out of range: allowed [0, inf).
pub const SMC_ERR_SLOPE: i32 = 0 - 28;
/// `SmcParams.slope` is not finite (NaN or infinite).
pub const SMC_ERR_SLOPE_NOT_FINITE: i32 = 0 - 29;
/// `SmcParams.rate` is out of range: allowed (0, inf).
pub const SMC_ERR_RATE: i32 = 0 - 30;
/// `SmcParams.rate` is not finite (NaN or infinite).
pub const SMC_ERR_RATE_NOT_FINITE: i32 = 0 - 31;
/// `SmcParams.cutoff` is out of range: allowed (0, rate/2).
pub const SMC_ERR_CUTOFF: i32 = 0 - 32;
/// `SmcParams.cutoff` is not finite (NaN or infinite).
pub const SMC_ERR_CUTOFF_NOT_FINITE: i32 = 0 - 33;
/// `SmcParams.stall_window` is out of range: allowed [1, 4294967295] samples.
pub const SMC_ERR_STALL_WINDOW: i32 = 0 - 34;
/// `SmcParams.stall_window` is not finite (NaN or infinite).
pub const SMC_ERR_STALL_WINDOW_NOT_FINITE: i32 = 0 - 35;
/// `SmcParams.hysteresis` is out of range: allowed [0, inf).
pub const SMC_ERR_HYSTERESIS: i32 = 0 - 36;
/// `SmcParams.hysteresis` is not finite (NaN or infinite).
pub const SMC_ERR_HYSTERESIS_NOT_FINITE: i32 = 0 - 37;
/// `SmcParams.stall_band` is out of range: allowed [0, inf).
pub const SMC_ERR_STALL_BAND: i32 = 0 - 38;
/// `SmcParams.stall_band` is not finite (NaN or infinite).
pub const SMC_ERR_STALL_BAND_NOT_FINITE: i32 = 0 - 39;
/// `SmcParams.noise_gain` is out of range: allowed [0, inf).
pub const SMC_ERR_NOISE_GAIN: i32 = 0 - 40;
/// `SmcParams.noise_gain` is not finite (NaN or infinite).
pub const SMC_ERR_NOISE_GAIN_NOT_FINITE: i32 = 0 - 41;
/// `SmcParams.r1` is out of range: allowed (r2, inf).
pub const SMC_ERR_R1: i32 = 0 - 42;
/// `SmcParams.r1` is not finite (NaN or infinite).
pub const SMC_ERR_R1_NOT_FINITE: i32 = 0 - 43;
/// `SmcParams.r2` is out of range: allowed (0, r1).
pub const SMC_ERR_R2: i32 = 0 - 44;
/// `SmcParams.r2` is not finite (NaN or infinite).
pub const SMC_ERR_R2_NOT_FINITE: i32 = 0 - 45;
/// `SmcParams.k1` is out of range: allowed (0, inf).
pub const SMC_ERR_K1: i32 = 0 - 46;
/// `SmcParams.k1` is not finite (NaN or infinite).
pub const SMC_ERR_K1_NOT_FINITE: i32 = 0 - 47;
/// `SmcParams.k2` is out of range: allowed (0, inf).
pub const SMC_ERR_K2: i32 = 0 - 48;
/// `SmcParams.k2` is not finite (NaN or infinite).
pub const SMC_ERR_K2_NOT_FINITE: i32 = 0 - 49;
/// `SmcParams.peer_slope` is out of range: allowed [0, inf).
pub const SMC_ERR_PEER_SLOPE: i32 = 0 - 50;
/// `SmcParams.peer_slope` is not finite (NaN or infinite).
pub const SMC_ERR_PEER_SLOPE_NOT_FINITE: i32 = 0 - 51;
/// `SmcParams.kp` is out of range: allowed [0, inf).
pub const SMC_ERR_KP: i32 = 0 - 52;
/// `SmcParams.kp` is not finite (NaN or infinite).
pub const SMC_ERR_KP_NOT_FINITE: i32 = 0 - 53;
/// `SmcParams.kd` is out of range: allowed [0, inf).
pub const SMC_ERR_KD: i32 = 0 - 54;
/// `SmcParams.kd` is not finite (NaN or infinite).
pub const SMC_ERR_KD_NOT_FINITE: i32 = 0 - 55;
/// `SmcParams.ki` is out of range: allowed [0, inf).
pub const SMC_ERR_KI: i32 = 0 - 56;
/// `SmcParams.ki` is not finite (NaN or infinite).
pub const SMC_ERR_KI_NOT_FINITE: i32 = 0 - 57;

/// The two codes of a parameter and their messages.
struct ParamCode {
    range: i32,
    finite: i32,
    range_message: &'static CStr,
    finite_message: &'static CStr,
}

/// Every parameter code (the order is only for the message lookup).
const PARAM_CODES: [ParamCode; 24] = [
    ParamCode {
        range: SMC_ERR_AMPLITUDE,
        finite: SMC_ERR_AMPLITUDE_NOT_FINITE,
        range_message: c"SmcParams.amplitude is out of range: allowed (0, inf)",
        finite_message: c"SmcParams.amplitude is not finite: allowed a finite number in (0, inf)",
    },
    ParamCode {
        range: SMC_ERR_BETA1,
        finite: SMC_ERR_BETA1_NOT_FINITE,
        range_message: c"SmcParams.beta1 is out of range: allowed [0, 1)",
        finite_message: c"SmcParams.beta1 is not finite: allowed a finite number in [0, 1)",
    },
    ParamCode {
        range: SMC_ERR_BETA2,
        finite: SMC_ERR_BETA2_NOT_FINITE,
        range_message: c"SmcParams.beta2 is out of range: allowed (-1, beta1]",
        finite_message: c"SmcParams.beta2 is not finite: allowed a finite number in (-1, beta1]",
    },
    ParamCode {
        range: SMC_ERR_BETA,
        finite: SMC_ERR_BETA_NOT_FINITE,
        range_message: c"SmcParams.beta is out of range: allowed [0, 1)",
        finite_message: c"SmcParams.beta is not finite: allowed a finite number in [0, 1)",
    },
    ParamCode {
        range: SMC_ERR_GAMMA,
        finite: SMC_ERR_GAMMA_NOT_FINITE,
        range_message: c"SmcParams.gamma is out of range: allowed [1, inf)",
        finite_message: c"SmcParams.gamma is not finite: allowed a finite number in [1, inf)",
    },
    ParamCode {
        range: SMC_ERR_ALPHA,
        finite: SMC_ERR_ALPHA_NOT_FINITE,
        range_message: c"SmcParams.alpha is out of range: allowed (0, inf)",
        finite_message: c"SmcParams.alpha is not finite: allowed a finite number in (0, inf)",
    },
    ParamCode {
        range: SMC_ERR_MASS,
        finite: SMC_ERR_MASS_NOT_FINITE,
        range_message: c"SmcParams.mass is out of range: allowed (0, inf)",
        finite_message: c"SmcParams.mass is not finite: allowed a finite number in (0, inf)",
    },
    ParamCode {
        range: SMC_ERR_GAIN,
        finite: SMC_ERR_GAIN_NOT_FINITE,
        range_message: c"SmcParams.gain is out of range: allowed (0, inf)",
        finite_message: c"SmcParams.gain is not finite: allowed a finite number in (0, inf)",
    },
    ParamCode {
        range: SMC_ERR_DELTA,
        finite: SMC_ERR_DELTA_NOT_FINITE,
        range_message: c"SmcParams.delta is out of range: allowed (0, inf)",
        finite_message: c"SmcParams.delta is not finite: allowed a finite number in (0, inf)",
    },
    ParamCode {
        range: SMC_ERR_SLOPE,
        finite: SMC_ERR_SLOPE_NOT_FINITE,
        range_message: c"SmcParams.slope is out of range: allowed [0, inf)",
        finite_message: c"SmcParams.slope is not finite: allowed a finite number in [0, inf)",
    },
    ParamCode {
        range: SMC_ERR_RATE,
        finite: SMC_ERR_RATE_NOT_FINITE,
        range_message: c"SmcParams.rate is out of range: allowed (0, inf)",
        finite_message: c"SmcParams.rate is not finite: allowed a finite number in (0, inf)",
    },
    ParamCode {
        range: SMC_ERR_CUTOFF,
        finite: SMC_ERR_CUTOFF_NOT_FINITE,
        range_message: c"SmcParams.cutoff is out of range: allowed (0, rate/2)",
        finite_message: c"SmcParams.cutoff is not finite: allowed a finite number in (0, rate/2)",
    },
    ParamCode {
        range: SMC_ERR_STALL_WINDOW,
        finite: SMC_ERR_STALL_WINDOW_NOT_FINITE,
        range_message: c"SmcParams.stall_window is out of range: allowed [1, 4294967295] samples",
        finite_message: c"SmcParams.stall_window is not finite: allowed a finite number in [1, 4294967295] samples",
    },
    ParamCode {
        range: SMC_ERR_HYSTERESIS,
        finite: SMC_ERR_HYSTERESIS_NOT_FINITE,
        range_message: c"SmcParams.hysteresis is out of range: allowed [0, inf)",
        finite_message: c"SmcParams.hysteresis is not finite: allowed a finite number in [0, inf)",
    },
    ParamCode {
        range: SMC_ERR_STALL_BAND,
        finite: SMC_ERR_STALL_BAND_NOT_FINITE,
        range_message: c"SmcParams.stall_band is out of range: allowed [0, inf)",
        finite_message: c"SmcParams.stall_band is not finite: allowed a finite number in [0, inf)",
    },
    ParamCode {
        range: SMC_ERR_NOISE_GAIN,
        finite: SMC_ERR_NOISE_GAIN_NOT_FINITE,
        range_message: c"SmcParams.noise_gain is out of range: allowed [0, inf)",
        finite_message: c"SmcParams.noise_gain is not finite: allowed a finite number in [0, inf)",
    },
    ParamCode {
        range: SMC_ERR_R1,
        finite: SMC_ERR_R1_NOT_FINITE,
        range_message: c"SmcParams.r1 is out of range: allowed (r2, inf)",
        finite_message: c"SmcParams.r1 is not finite: allowed a finite number in (r2, inf)",
    },
    ParamCode {
        range: SMC_ERR_R2,
        finite: SMC_ERR_R2_NOT_FINITE,
        range_message: c"SmcParams.r2 is out of range: allowed (0, r1)",
        finite_message: c"SmcParams.r2 is not finite: allowed a finite number in (0, r1)",
    },
    ParamCode {
        range: SMC_ERR_K1,
        finite: SMC_ERR_K1_NOT_FINITE,
        range_message: c"SmcParams.k1 is out of range: allowed (0, inf)",
        finite_message: c"SmcParams.k1 is not finite: allowed a finite number in (0, inf)",
    },
    ParamCode {
        range: SMC_ERR_K2,
        finite: SMC_ERR_K2_NOT_FINITE,
        range_message: c"SmcParams.k2 is out of range: allowed (0, inf)",
        finite_message: c"SmcParams.k2 is not finite: allowed a finite number in (0, inf)",
    },
    ParamCode {
        range: SMC_ERR_PEER_SLOPE,
        finite: SMC_ERR_PEER_SLOPE_NOT_FINITE,
        range_message: c"SmcParams.peer_slope is out of range: allowed [0, inf)",
        finite_message: c"SmcParams.peer_slope is not finite: allowed a finite number in [0, inf)",
    },
    ParamCode {
        range: SMC_ERR_KP,
        finite: SMC_ERR_KP_NOT_FINITE,
        range_message: c"SmcParams.kp is out of range: allowed [0, inf)",
        finite_message: c"SmcParams.kp is not finite: allowed a finite number in [0, inf)",
    },
    ParamCode {
        range: SMC_ERR_KD,
        finite: SMC_ERR_KD_NOT_FINITE,
        range_message: c"SmcParams.kd is out of range: allowed [0, inf)",
        finite_message: c"SmcParams.kd is not finite: allowed a finite number in [0, inf)",
    },
    ParamCode {
        range: SMC_ERR_KI,
        finite: SMC_ERR_KI_NOT_FINITE,
        range_message: c"SmcParams.ki is out of range: allowed [0, inf)",
        finite_message: c"SmcParams.ki is not finite: allowed a finite number in [0, inf)",
    },
];

/// The code pair of a core parameter error on kind `kind`: a `match` over every core
/// parameter, which the compiler checks.
fn param_code(kind: i32, param: Param) -> (i32, i32) {
    match param {
        Param::Amplitude => (SMC_ERR_AMPLITUDE, SMC_ERR_AMPLITUDE_NOT_FINITE),
        Param::Beta1 => (SMC_ERR_BETA1, SMC_ERR_BETA1_NOT_FINITE),
        Param::Beta2 => (SMC_ERR_BETA2, SMC_ERR_BETA2_NOT_FINITE),
        Param::Beta => (SMC_ERR_BETA, SMC_ERR_BETA_NOT_FINITE),
        Param::Gamma => (SMC_ERR_GAMMA, SMC_ERR_GAMMA_NOT_FINITE),
        Param::Alpha => (SMC_ERR_ALPHA, SMC_ERR_ALPHA_NOT_FINITE),
        Param::Mass => (SMC_ERR_MASS, SMC_ERR_MASS_NOT_FINITE),
        Param::Gain => (SMC_ERR_GAIN, SMC_ERR_GAIN_NOT_FINITE),
        Param::Delta => (SMC_ERR_DELTA, SMC_ERR_DELTA_NOT_FINITE),
        // the peers' own linear surfaces
        Param::Slope if matches!(kind, SMC_KIND_SMC1 | SMC_KIND_SUPER_TWISTING) => {
            (SMC_ERR_PEER_SLOPE, SMC_ERR_PEER_SLOPE_NOT_FINITE)
        }
        Param::Slope => (SMC_ERR_SLOPE, SMC_ERR_SLOPE_NOT_FINITE),
        Param::Rate => (SMC_ERR_RATE, SMC_ERR_RATE_NOT_FINITE),
        Param::Cutoff => (SMC_ERR_CUTOFF, SMC_ERR_CUTOFF_NOT_FINITE),
        // the core names the stall window by the scenario key it comes from
        Param::StallTime => (SMC_ERR_STALL_WINDOW, SMC_ERR_STALL_WINDOW_NOT_FINITE),
        Param::Hysteresis => (SMC_ERR_HYSTERESIS, SMC_ERR_HYSTERESIS_NOT_FINITE),
        Param::StallBand => (SMC_ERR_STALL_BAND, SMC_ERR_STALL_BAND_NOT_FINITE),
        Param::NoiseGain => (SMC_ERR_NOISE_GAIN, SMC_ERR_NOISE_GAIN_NOT_FINITE),
        Param::R1 => (SMC_ERR_R1, SMC_ERR_R1_NOT_FINITE),
        Param::R2 => (SMC_ERR_R2, SMC_ERR_R2_NOT_FINITE),
        Param::K1 => (SMC_ERR_K1, SMC_ERR_K1_NOT_FINITE),
        Param::K2 => (SMC_ERR_K2, SMC_ERR_K2_NOT_FINITE),
        Param::Kp => (SMC_ERR_KP, SMC_ERR_KP_NOT_FINITE),
        Param::Kd => (SMC_ERR_KD, SMC_ERR_KD_NOT_FINITE),
        Param::Ki => (SMC_ERR_KI, SMC_ERR_KI_NOT_FINITE),
    }
}

/// The error code of a core parameter error on kind `kind`: by its typed reason.
fn code_of(kind: i32, e: &ParamError) -> i32 {
    let (range, finite) = param_code(kind, e.param);
    match e.reason {
        Reason::NotFinite => finite,
        Reason::OutOfRange { .. } | Reason::Relative { .. } => range,
    }
}

fn detector(p: &SmcParams) -> Result<DetectorKind, i32> {
    Ok(match p.detector {
        SMC_DETECTOR_SAMPLE => DetectorKind::Sample,
        SMC_DETECTOR_HYSTERESIS => DetectorKind::Hysteresis {
            epsilon: p.hysteresis,
        },
        SMC_DETECTOR_STALL => DetectorKind::Stall {
            window: p.stall_window,
            band: p.stall_band,
        },
        SMC_DETECTOR_ADAPTIVE => DetectorKind::Adaptive {
            gain: p.noise_gain,
            window: p.stall_window,
            band: p.stall_band,
        },
        _ => return Err(SMC_ERR_DETECTOR),
    })
}

fn surface(p: &SmcParams) -> Result<Surface, i32> {
    let s = match p.surface {
        SMC_SURFACE_TERMINAL => Surface::terminal(p.alpha, p.mass, p.gain, p.amplitude),
        SMC_SURFACE_TERMINAL_DELTA => Surface::terminal_delta(p.delta),
        SMC_SURFACE_POSITION => Ok(Surface::Position),
        SMC_SURFACE_LINEAR => Surface::linear(p.slope),
        _ => return Err(SMC_ERR_SURFACE),
    };
    s.map_err(|e| code_of(p.kind, &e))
}

/// Builds and validates the double-precision loop from C parameters.
fn build(p: &SmcParams) -> Result<Loop64, i32> {
    let code = |e: ParamError| code_of(p.kind, &e);
    let u = p.amplitude;
    let controller = match p.kind {
        SMC_KIND_TSM => {
            AnyController::Tsm(Tsm::new(TsmParams { amplitude: u }, surface(p)?).map_err(code)?)
        }
        SMC_KIND_SOSMC => AnyController::Sosmc(
            Sosmc::new(
                SosmcParams {
                    amplitude: u,
                    beta: p.beta,
                    gamma: p.gamma,
                    detector: detector(p)?,
                    init_phase: p.init_phase != 0,
                },
                surface(p)?,
            )
            .map_err(code)?,
        ),
        SMC_KIND_ES_SOSMC => AnyController::EsSosmc(
            EsSosmc::new(
                EsSosmcParams {
                    amplitude: u,
                    beta1: p.beta1,
                    beta2: p.beta2,
                    detector: detector(p)?,
                    init_phase: p.init_phase != 0,
                },
                surface(p)?,
            )
            .map_err(code)?,
        ),
        SMC_KIND_TWISTING => AnyController::Twisting(
            Twisting::new(TwistingParams {
                amplitude: u,
                r1: p.r1,
                r2: p.r2,
            })
            .map_err(code)?,
        ),
        SMC_KIND_SUPER_TWISTING => AnyController::SuperTwisting(
            SuperTwisting::new(SuperTwistingParams {
                amplitude: u,
                k1: p.k1,
                k2: p.k2,
                slope: p.peer_slope,
                rate: p.rate,
            })
            .map_err(code)?,
        ),
        SMC_KIND_SMC1 => AnyController::Smc1(
            Smc1::new(Smc1Params {
                amplitude: u,
                slope: p.peer_slope,
            })
            .map_err(code)?,
        ),
        SMC_KIND_PD => AnyController::Pid(
            Pid::new(PidParams {
                amplitude: u,
                kp: p.kp,
                kd: p.kd,
                ki: p.ki,
                rate: p.rate,
            })
            .map_err(code)?,
        ),
        _ => return Err(SMC_ERR_KIND),
    };
    ControlLoop::new(
        EstimatorParams {
            rate: p.rate,
            cutoff: p.cutoff,
        },
        controller,
    )
    .map_err(code)
}

/// The single-precision loop `smc_loop_init_f32` builds from `p` (or its error code), for
/// Rust: the f64 loop, then every parameter rounded to f32 once and validated again.
pub fn loop_f32(p: &SmcParams) -> Result<ControlLoop<AnyController<f32>, f32>, i32> {
    build_f32(p)
}

/// Builds the single-precision loop: the f64 loop, then every parameter rounded to f32 once
/// and validated again.
fn build_f32(p: &SmcParams) -> Result<Loop32, i32> {
    build(p)?.cast::<f32>().map_err(|e| code_of(p.kind, &e))
}

/// The C parameters of a built double-precision loop: the inverse of `smc_loop_init`, so
/// that a loop built on the host (the simulator's, from a scenario) is rebuilt identically
/// elsewhere (the firmware of `smcbench pil`, from these parameters over a byte link):
/// building from `params_of(l)` gives `l` back, field for field (tested for every kind,
/// surface and detector). The fields the loop does not use keep [`paper_params`]' values.
pub fn params_of(l: &ControlLoop<AnyController>) -> SmcParams {
    let mut p = paper_params();
    let est = l.estimator();
    (p.rate, p.cutoff) = (est.rate, est.cutoff);
    let mut surface = |s: Surface| match s {
        Surface::Terminal { delta } => (p.surface, p.delta) = (SMC_SURFACE_TERMINAL_DELTA, delta),
        Surface::Position => p.surface = SMC_SURFACE_POSITION,
        Surface::Linear { slope } => (p.surface, p.slope) = (SMC_SURFACE_LINEAR, slope),
    };
    let mut detector = |d: DetectorKind, init_phase: bool| {
        p.init_phase = init_phase as i32;
        match d {
            DetectorKind::Sample => p.detector = SMC_DETECTOR_SAMPLE,
            DetectorKind::Hysteresis { epsilon } => {
                (p.detector, p.hysteresis) = (SMC_DETECTOR_HYSTERESIS, epsilon)
            }
            DetectorKind::Stall { window, band } => {
                (p.detector, p.stall_window, p.stall_band) = (SMC_DETECTOR_STALL, window, band)
            }
            DetectorKind::Adaptive { gain, window, band } => {
                (p.detector, p.noise_gain, p.stall_window, p.stall_band) =
                    (SMC_DETECTOR_ADAPTIVE, gain, window, band)
            }
        }
    };
    match l.controller() {
        AnyController::Tsm(c) => {
            surface(c.surface());
            (p.kind, p.amplitude) = (SMC_KIND_TSM, c.params().amplitude);
        }
        AnyController::Sosmc(c) => {
            surface(c.surface());
            let q = c.params();
            detector(q.detector, q.init_phase);
            (p.kind, p.amplitude, p.beta, p.gamma) = (SMC_KIND_SOSMC, q.amplitude, q.beta, q.gamma);
        }
        AnyController::EsSosmc(c) => {
            surface(c.surface());
            let q = c.params();
            detector(q.detector, q.init_phase);
            (p.kind, p.amplitude, p.beta1, p.beta2) =
                (SMC_KIND_ES_SOSMC, q.amplitude, q.beta1, q.beta2);
        }
        AnyController::Twisting(c) => {
            let q = c.params();
            (p.kind, p.amplitude, p.r1, p.r2) = (SMC_KIND_TWISTING, q.amplitude, q.r1, q.r2);
        }
        AnyController::SuperTwisting(c) => {
            let q = c.params();
            (p.kind, p.amplitude, p.k1, p.k2, p.peer_slope) =
                (SMC_KIND_SUPER_TWISTING, q.amplitude, q.k1, q.k2, q.slope);
            // the law's own rate (the estimator's in every loop the simulator builds)
            p.rate = q.rate;
        }
        AnyController::Smc1(c) => {
            let q = c.params();
            (p.kind, p.amplitude, p.peer_slope) = (SMC_KIND_SMC1, q.amplitude, q.slope);
        }
        AnyController::Pid(c) => {
            let q = c.params();
            (p.kind, p.amplitude, p.kp, p.kd, p.ki) = (SMC_KIND_PD, q.amplitude, q.kp, q.kd, q.ki);
            p.rate = q.rate;
        }
    }
    p
}

/// The paper's parameters (Ruderman, IEEE VSS 2024, Sec. IV), as `scenarios/default.toml`:
/// the core's defaults for the laws and the estimator, the voice-coil rig (m = 0.538 kg,
/// K = 3.28 N/V, μ = 1.2 ms, D = 1 N, a 15 mm step) for the terminal surface and for the
/// peers' gain rules.
pub fn paper_params() -> SmcParams {
    use smcbench_core::paper;
    let (mass, gain, lag) = (paper::MASS, paper::GAIN, paper::LAG);
    let (bound, step) = (paper::DISTURBANCE_BOUND, paper::STEP);
    let (alpha, linear_slope) = (paper::ALPHA, paper::LINEAR_SLOPE);
    let es = EsSosmcParams::default();
    let sos = SosmcParams::default();
    let est = EstimatorParams::default();
    let u = es.amplitude;
    let tw = TwistingParams::rule(u);
    let peer_slope = Smc1Params::rule(u, mass, gain, bound, step).slope;
    let st = SuperTwistingParams::rule(u, peer_slope, mass, gain, bound, est.rate);
    let pd = PidParams::rule(u, mass, gain, lag, est.rate);
    SmcParams {
        kind: SMC_KIND_ES_SOSMC,
        surface: SMC_SURFACE_TERMINAL,
        amplitude: u,
        beta1: es.beta1,
        beta2: es.beta2,
        beta: sos.beta,
        gamma: sos.gamma,
        alpha,
        mass,
        gain,
        delta: alpha * mass / (gain * u),
        slope: linear_slope,
        rate: est.rate,
        cutoff: est.cutoff,
        // the simulator's default: the stall rule over 10 ms (100 samples), ±0.5 mm
        detector: SMC_DETECTOR_STALL,
        init_phase: 0,
        stall_window: 100,
        hysteresis: 0.0,
        stall_band: 5e-4,
        noise_gain: 3.0,
        r1: tw.r1,
        r2: tw.r2,
        k1: st.k1,
        k2: st.k2,
        peer_slope,
        kp: pd.kp,
        kd: pd.kd,
        ki: 0.0,
    }
}

// the header's constants are the core's codes
const _: () = {
    assert!(Branch::On.code() == SMC_BRANCH_ON);
    assert!(Branch::Modulated.code() == SMC_BRANCH_MODULATED);
    assert!(Branch::Off.code() == SMC_BRANCH_OFF);
    assert!(Branch::Init.code() == SMC_BRANCH_INIT);
    assert!(Branch::Invalid.code() == SMC_BRANCH_INVALID);
    assert!(Branch::Continuous.code() == SMC_BRANCH_CONTINUOUS);
    assert!(Branch::Saturated.code() == SMC_BRANCH_SATURATED);
};

const INVALID_STEP: SmcStep = SmcStep {
    u_sm: 0.0,
    sigma: f64::NAN,
    w: f64::NAN,
    sigma_m: 0.0,
    branch: SMC_BRANCH_INVALID,
    valid: 0,
    sigma_m_updated: 0,
};

const INVALID_STEP_F32: SmcStepF32 = SmcStepF32 {
    u_sm: 0.0,
    sigma: f32::NAN,
    w: f32::NAN,
    sigma_m: 0.0,
    branch: SMC_BRANCH_INVALID,
    valid: 0,
    sigma_m_updated: 0,
};

/// Fills `p` with the paper's ES-SOSMC (U = 0.8 V, β₁ = 0.85, β₂ = 0.1, terminal surface
/// α = 1.2 on m = 0.538 kg, K = 3.28 N/V, 10 kHz, 1 kHz cut-off, stall detector 100 samples /
/// 0.5 mm) and defaults for the other kinds' fields. Does nothing when `p` is null.
/// # Safety
/// `p` is null or points to writable storage for one `SmcParams`.
#[no_mangle]
pub unsafe extern "C" fn smc_params_default(p: *mut SmcParams) {
    if p.is_null() {
        return;
    }
    // SAFETY: p is non-null and points to caller-owned SmcParams (the C contract); write does
    // not read the possibly uninitialized old value.
    unsafe { p.write(paper_params()) }
}

/// The two loops of the C ABI, double and single precision: one body for init, the checked
/// access to the storage, update and reset ([`init`], [`with_loop`], [`seal`]); the
/// `extern "C"` functions are one-line shims over them, listed one by one in the header.
trait CLoop {
    /// The loop the storage holds.
    type Loop;
    /// A storage word (the checksum is one).
    type Word: Copy + PartialEq;
    /// The loop's number type.
    type Float;
    /// One step as C receives it.
    type Step;
    /// The magic word of an initialized loop.
    const MAGIC: u32;
    /// The index of the checksum word in the storage.
    const SEAL: usize;
    /// The step of an uninitialized or corrupted loop.
    const INVALID: Self::Step;
    /// Builds and validates the loop from C parameters.
    fn build(p: &SmcParams) -> Result<Self::Loop, i32>;
    /// The checksum of `magic` and of `storage[..SEAL]`.
    /// # Safety
    /// `storage` points to the storage words of a caller-owned loop.
    unsafe fn checksum(magic: u32, storage: *const Self::Word) -> Self::Word;
    /// The magic word and the storage of `l`, as raw pointers (no reference is made).
    /// # Safety
    /// `l` is non-null and points to a caller-owned loop.
    unsafe fn parts(l: *mut Self) -> (*mut u32, *mut Self::Word);
    /// One update, as C receives it.
    fn update(c: &mut Self::Loop, e: Self::Float) -> Self::Step;
}

/// A core step as the C step of either precision.
macro_rules! c_step {
    ($t:ident, $s:expr) => {{
        let s = $s;
        $t {
            u_sm: s.u_sm,
            sigma: s.sigma,
            w: s.w,
            sigma_m: s.sigma_m,
            branch: s.branch.code(),
            valid: s.valid as i32,
            sigma_m_updated: s.sigma_m_updated as i32,
        }
    }};
}

impl CLoop for SmcLoop {
    type Loop = Loop64;
    type Word = u64;
    type Float = f64;
    type Step = SmcStep;
    const MAGIC: u32 = MAGIC_F64;
    const SEAL: usize = SEAL64;
    const INVALID: SmcStep = INVALID_STEP;
    #[inline(always)]
    fn build(p: &SmcParams) -> Result<Loop64, i32> {
        build(p)
    }
    #[inline(always)]
    unsafe fn checksum(magic: u32, storage: *const u64) -> u64 {
        // SAFETY: the caller's contract, passed on
        unsafe { checksum64(magic, storage) }
    }
    #[inline(always)]
    unsafe fn parts(l: *mut Self) -> (*mut u32, *mut u64) {
        // SAFETY: the caller's contract: raw places of a live SmcLoop
        unsafe {
            (
                core::ptr::addr_of_mut!((*l).magic),
                core::ptr::addr_of_mut!((*l).storage).cast::<u64>(),
            )
        }
    }
    #[inline(always)]
    fn update(c: &mut Loop64, e: f64) -> SmcStep {
        c_step!(SmcStep, c.update(e))
    }
}

impl CLoop for SmcLoopF32 {
    type Loop = Loop32;
    type Word = u32;
    type Float = f32;
    type Step = SmcStepF32;
    const MAGIC: u32 = MAGIC_F32;
    const SEAL: usize = SEAL32;
    const INVALID: SmcStepF32 = INVALID_STEP_F32;
    #[inline(always)]
    fn build(p: &SmcParams) -> Result<Loop32, i32> {
        build_f32(p)
    }
    #[inline(always)]
    unsafe fn checksum(magic: u32, storage: *const u32) -> u32 {
        // SAFETY: the caller's contract, passed on
        unsafe { checksum32(magic, storage) }
    }
    #[inline(always)]
    unsafe fn parts(l: *mut Self) -> (*mut u32, *mut u32) {
        // SAFETY: the caller's contract: raw places of a live SmcLoopF32
        unsafe {
            (
                core::ptr::addr_of_mut!((*l).magic),
                core::ptr::addr_of_mut!((*l).storage).cast::<u32>(),
            )
        }
    }
    #[inline(always)]
    fn update(c: &mut Loop32, e: f32) -> SmcStepF32 {
        c_step!(SmcStepF32, c.update(e))
    }
}

/// `smc_loop_init` of either precision: builds the loop into the storage and seals it, or
/// leaves the loop uninitialized and returns the code.
/// # Safety
/// `l` and `p` are null or point to a caller-owned loop and parameters.
#[inline(always)]
unsafe fn init<L: CLoop>(l: *mut L, p: *const SmcParams) -> c_int {
    if l.is_null() || p.is_null() {
        return SMC_ERR_NULL;
    }
    // SAFETY: both non-null, caller-owned and properly aligned (the C types).
    unsafe {
        let (magic, storage) = L::parts(l);
        magic.write(0);
        match L::build(&*p) {
            Ok(c) => {
                // the storage is large and aligned enough for the loop (compile-time asserts)
                storage.cast::<L::Loop>().write(c);
                magic.write(L::MAGIC);
                seal(l);
                SMC_OK
            }
            Err(code) => code,
        }
    }
}

/// Writes the checksum of the magic word and the storage into the storage's last word.
/// # Safety
/// `l` is a live caller-owned loop; no reference to its storage is alive.
#[inline(always)]
unsafe fn seal<L: CLoop>(l: *mut L) {
    // SAFETY: the caller's contract; raw pointers only
    unsafe {
        let (magic, storage) = L::parts(l);
        let h = L::checksum(magic.read(), storage);
        storage.add(L::SEAL).write_volatile(h);
    }
}

/// `smc_loop_update` of either precision: the step, or the invalid step when `l` is null,
/// uninitialized or corrupted.
/// # Safety
/// `l` is null or points to a caller-owned loop.
#[inline(always)]
unsafe fn update<L: CLoop>(l: *mut L, e: L::Float) -> L::Step {
    // SAFETY: the caller's contract, passed on
    unsafe { with_loop(l, |c| L::update(c, e)) }.unwrap_or(L::INVALID)
}

/// Runs `f` on the loop in `l` and reseals it; `None` when `l` is null, uninitialized, or
/// corrupted (its checksum does not match: it is then uninitialized until the next init).
/// # Safety
/// `l` is null or points to a caller-owned loop.
#[inline(always)]
unsafe fn with_loop<L: CLoop, R>(l: *mut L, f: impl FnOnce(&mut L::Loop) -> R) -> Option<R> {
    if l.is_null() {
        return None;
    }
    // SAFETY: non-null caller-owned loop. Its storage holds the loop written by `init` when
    // the magic word says so and the checksum over the magic word and the storage matches;
    // the reference to it ends before the storage is sealed again.
    unsafe {
        let (magic, storage) = L::parts(l);
        if magic.read() != L::MAGIC {
            return None;
        }
        if storage.add(L::SEAL).read_volatile() != L::checksum(L::MAGIC, storage) {
            magic.write(0);
            return None;
        }
        let r = f(&mut *storage.cast::<L::Loop>());
        seal(l);
        Some(r)
    }
}

/// Validates `p` and initializes `l` with the double-precision loop. Returns `SMC_OK`, or a
/// negative code (`smc_error_message` names the parameter and its range) and leaves `l`
/// uninitialized (its updates give invalid steps).
/// # Safety
/// `l` is null or points to a writable `SmcLoop`; `p` is null or points to a readable
/// `SmcParams`.
#[no_mangle]
pub unsafe extern "C" fn smc_loop_init(l: *mut SmcLoop, p: *const SmcParams) -> c_int {
    // SAFETY: the caller's contract, passed on
    unsafe { init(l, p) }
}

/// The single-precision twin of `smc_loop_init`: the same double-precision parameters,
/// rounded to f32 once after validation (a parameter that does not survive the rounding is
/// an error naming it).
/// # Safety
/// `l` is null or points to a writable `SmcLoopF32`; `p` is null or points to a readable
/// `SmcParams`.
#[no_mangle]
pub unsafe extern "C" fn smc_loop_init_f32(l: *mut SmcLoopF32, p: *const SmcParams) -> c_int {
    // SAFETY: the caller's contract, passed on
    unsafe { init(l, p) }
}

/// One sample of the measured error e = x_meas − x_ref (m). A non-finite e, a null, an
/// uninitialized or a corrupted loop give an invalid step (u_sm = 0, `valid` = 0, states
/// kept; a corrupted loop stays uninitialized until `smc_loop_init`).
/// # Safety
/// `l` is null or points to a writable `SmcLoop` (initialized or not).
#[no_mangle]
pub unsafe extern "C" fn smc_loop_update(l: *mut SmcLoop, e: f64) -> SmcStep {
    // SAFETY: the caller's contract, passed on
    unsafe { update(l, e) }
}

/// The single-precision twin of `smc_loop_update`.
/// # Safety
/// `l` is null or points to a writable `SmcLoopF32` (initialized or not).
#[no_mangle]
pub unsafe extern "C" fn smc_loop_update_f32(l: *mut SmcLoopF32, e: f32) -> SmcStepF32 {
    // SAFETY: the caller's contract, passed on
    unsafe { update(l, e) }
}

/// Back to the state after `smc_loop_init` (estimator and controller). Null, uninitialized
/// or corrupted: nothing (a corrupted loop stays uninitialized until `smc_loop_init`).
/// # Safety
/// As `smc_loop_update`.
#[no_mangle]
pub unsafe extern "C" fn smc_loop_reset(l: *mut SmcLoop) {
    // SAFETY: the caller's contract, passed on
    unsafe { with_loop(l, |c| c.reset()) };
}

/// The single-precision twin of `smc_loop_reset`.
/// # Safety
/// As `smc_loop_update_f32`.
#[no_mangle]
pub unsafe extern "C" fn smc_loop_reset_f32(l: *mut SmcLoopF32) {
    // SAFETY: the caller's contract, passed on
    unsafe { with_loop(l, |c| c.reset()) };
}

/// A static, NUL-terminated message for a return code of `smc_loop_init`: the parameter and
/// its allowed range for a parameter code. Never null.
#[no_mangle]
pub extern "C" fn smc_error_message(code: c_int) -> *const c_char {
    error_message(code).as_ptr()
}

/// The message of `smc_error_message`, for Rust.
pub fn error_message(code: c_int) -> &'static CStr {
    match code {
        SMC_OK => c"ok",
        SMC_ERR_NULL => c"a pointer argument is null",
        SMC_ERR_KIND => c"SmcParams.kind is unknown: allowed SMC_KIND_TSM (0) .. SMC_KIND_PD (6)",
        SMC_ERR_SURFACE => {
            c"SmcParams.surface is unknown: allowed SMC_SURFACE_TERMINAL (0) .. SMC_SURFACE_LINEAR (3)"
        }
        SMC_ERR_DETECTOR => {
            c"SmcParams.detector is unknown: allowed SMC_DETECTOR_SAMPLE (0) .. SMC_DETECTOR_ADAPTIVE (3)"
        }
        SMC_ERR_PARAM => c"a parameter is out of range",
        c => match PARAM_CODES.iter().find(|p| p.range == c || p.finite == c) {
            Some(p) if p.range == c => p.range_message,
            Some(p) => p.finite_message,
            None => c"unknown error code",
        },
    }
}

/// The library's major version (semantic versioning: a change of the ABI raises it).
pub const SMC_VERSION_MAJOR: i32 = 0;
/// The library's minor version.
pub const SMC_VERSION_MINOR: i32 = 1;
/// The library's patch version.
pub const SMC_VERSION_PATCH: i32 = 0;

/// The version of the linked library as a static NUL-terminated string, e.g. `"0.1.0"`:
/// compare it with the `SMC_VERSION_*` macros of the header compiled against. Never null.
#[no_mangle]
pub extern "C" fn smc_version() -> *const c_char {
    const V: &CStr =
        match CStr::from_bytes_with_nul(concat!(env!("CARGO_PKG_VERSION"), "\0").as_bytes()) {
            Ok(v) => v,
            Err(_) => panic!("the package version has no NUL"),
        };
    V.as_ptr()
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::ffi::CStr;
    use std::string::{String, ToString};

    fn msg(code: i32) -> String {
        // SAFETY: smc_error_message returns a static NUL-terminated string
        unsafe { CStr::from_ptr(smc_error_message(code)) }
            .to_str()
            .unwrap()
            .to_string()
    }

    #[test]
    fn error_messages_are_never_null_for_any_code() {
        for c in [
            i32::MIN,
            -1000,
            -57,
            -56,
            -11,
            -10,
            -6,
            -5,
            -4,
            -1,
            0,
            1,
            i32::MAX,
        ] {
            assert!(!msg(c).is_empty());
        }
        assert_eq!(msg(-1000), "unknown error code");
        assert_eq!(msg(1), "unknown error code");
    }

    #[test]
    fn every_parameter_code_is_explicit_distinct_and_named() {
        // the pinned values: a code never changes meaning
        assert_eq!(
            (SMC_ERR_AMPLITUDE, SMC_ERR_AMPLITUDE_NOT_FINITE),
            (-10, -11)
        );
        assert_eq!((SMC_ERR_BETA2, SMC_ERR_BETA2_NOT_FINITE), (-14, -15));
        assert_eq!((SMC_ERR_KI, SMC_ERR_KI_NOT_FINITE), (-56, -57));
        let mut seen = std::vec::Vec::new();
        for p in &PARAM_CODES {
            for c in [p.range, p.finite] {
                assert!(c <= -10 && !seen.contains(&c), "code {c} reused");
                seen.push(c);
            }
            assert_eq!(msg(p.range), p.range_message.to_str().unwrap());
            assert_eq!(msg(p.finite), p.finite_message.to_str().unwrap());
        }
        // every core parameter on every kind has its pair, whose messages name it
        for kind in SMC_KIND_TSM..=SMC_KIND_PD {
            for param in Param::ALL {
                let (range, finite) = param_code(kind, param);
                assert_ne!(range, finite);
                let name = match param {
                    Param::StallTime => "stall_window",
                    Param::Slope if matches!(kind, SMC_KIND_SMC1 | SMC_KIND_SUPER_TWISTING) => {
                        "peer_slope"
                    }
                    p => p.name(),
                };
                let m = msg(range);
                assert!(m.starts_with(&std::format!("SmcParams.{name} ")), "{m}");
                assert!(msg(finite).contains("not finite"), "{param:?}");
            }
        }
        // and the header names each code
        let header = include_str!("../../../include/smcbench.h");
        for p in &PARAM_CODES {
            let name = p.range_message.to_str().unwrap()["SmcParams.".len()..]
                .split(' ')
                .next()
                .unwrap()
                .to_uppercase();
            let range = std::format!("#define SMC_ERR_{name} (0 - {})", -p.range);
            let finite = std::format!("#define SMC_ERR_{name}_NOT_FINITE (0 - {})", -p.finite);
            assert!(header.contains(&range), "{range}");
            assert!(header.contains(&finite), "{finite}");
        }
    }

    /// Every kind × surface × detector × init phase, and each parameter changed on its own
    /// from the defaults: building from `params_of` of a built loop gives the same loop, in
    /// both precisions (a parameter the loop reads that `params_of` dropped would come back
    /// at its default and differ).
    #[test]
    fn params_of_a_built_loop_rebuild_it_field_for_field() {
        let base = paper_params();
        let mut variants = std::vec::Vec::new();
        for kind in SMC_KIND_TSM..=SMC_KIND_PD {
            for surface in SMC_SURFACE_TERMINAL..=SMC_SURFACE_LINEAR {
                for detector in SMC_DETECTOR_SAMPLE..=SMC_DETECTOR_ADAPTIVE {
                    for init_phase in [0, 1] {
                        let p = SmcParams {
                            kind,
                            surface,
                            detector,
                            init_phase,
                            ..base
                        };
                        // each parameter moved off its default (the others at theirs)
                        let moved: [fn(&mut SmcParams); 22] = [
                            |p| p.amplitude *= 1.25,
                            |p| p.beta1 = 0.7,
                            |p| p.beta2 = -0.2,
                            |p| p.beta = 0.5,
                            |p| p.gamma = 2.0,
                            |p| p.alpha = 0.9,
                            |p| p.mass *= 1.5,
                            |p| p.gain *= 0.75,
                            |p| p.delta *= 2.0,
                            |p| p.slope = 0.03,
                            |p| p.rate = 5e3,
                            |p| p.cutoff = 300.0,
                            |p| p.stall_window = 37,
                            |p| p.hysteresis = 2e-5,
                            |p| p.stall_band = 1e-3,
                            |p| p.noise_gain = 4.5,
                            |p| p.r1 *= 1.5,
                            |p| p.r2 *= 0.5,
                            |p| p.k1 *= 1.1,
                            |p| p.k2 *= 0.9,
                            |p| p.peer_slope *= 2.0,
                            |p| (p.kp, p.kd, p.ki) = (p.kp * 1.2, p.kd * 0.8, 3.0),
                        ];
                        variants.push(p);
                        for m in moved {
                            let mut q = p;
                            m(&mut q);
                            variants.push(q);
                        }
                    }
                }
            }
        }
        let mut built = 0;
        for p in variants {
            let Ok(l) = build(&p) else { continue };
            built += 1;
            let q = params_of(&l);
            assert_eq!(build(&q), Ok(l), "{p:?}");
            assert_eq!(build_f32(&q), build_f32(&p), "{p:?}");
        }
        // all but the invalid combinations built (e.g. beta2 = -0.2 is valid, r2 > r1 is not)
        assert!(built > 2500, "{built}");
    }

    #[test]
    fn the_version_is_the_packages() {
        let v = |k: &str| k.parse::<i32>().unwrap();
        assert_eq!(SMC_VERSION_MAJOR, v(env!("CARGO_PKG_VERSION_MAJOR")));
        assert_eq!(SMC_VERSION_MINOR, v(env!("CARGO_PKG_VERSION_MINOR")));
        assert_eq!(SMC_VERSION_PATCH, v(env!("CARGO_PKG_VERSION_PATCH")));
        // SAFETY: smc_version returns a static NUL-terminated string
        let s = unsafe { CStr::from_ptr(smc_version()) }.to_str().unwrap();
        assert_eq!(s, env!("CARGO_PKG_VERSION"));
        let header = include_str!("../../../include/smcbench.h");
        for (k, n) in [
            ("MAJOR", SMC_VERSION_MAJOR),
            ("MINOR", SMC_VERSION_MINOR),
            ("PATCH", SMC_VERSION_PATCH),
        ] {
            assert!(
                header.contains(&std::format!("#define SMC_VERSION_{k} {n}\n")),
                "{k}"
            );
        }
        assert!(header.contains("const char *smc_version(void);"));
    }
}
