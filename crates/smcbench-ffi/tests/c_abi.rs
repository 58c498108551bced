//! The C entry points, called as C would call them (raw pointers, caller-owned storage).
#![allow(unsafe_code)]

use std::ffi::CStr;
use std::mem::MaybeUninit;

use smcbench_core::controller::{AnyController, ControlLoop};
use smcbench_core::{
    DetectorKind, EsSosmc, EsSosmcParams, EstimatorParams, Surface, Tsm, TsmParams,
};
use smcbench_ffi::*;

// Safe wrappers over the C entry points (they shadow the glob import): every pointer the
// tests pass is null or points to a live local.
fn smc_params_default(p: *mut SmcParams) {
    unsafe { smcbench_ffi::smc_params_default(p) }
}
fn smc_loop_init(l: *mut SmcLoop, p: *const SmcParams) -> i32 {
    unsafe { smcbench_ffi::smc_loop_init(l, p) }
}
fn smc_loop_init_f32(l: *mut SmcLoopF32, p: *const SmcParams) -> i32 {
    unsafe { smcbench_ffi::smc_loop_init_f32(l, p) }
}
fn smc_loop_update(l: *mut SmcLoop, e: f64) -> SmcStep {
    unsafe { smcbench_ffi::smc_loop_update(l, e) }
}
fn smc_loop_update_f32(l: *mut SmcLoopF32, e: f32) -> SmcStepF32 {
    unsafe { smcbench_ffi::smc_loop_update_f32(l, e) }
}
fn smc_loop_reset(l: *mut SmcLoop) {
    unsafe { smcbench_ffi::smc_loop_reset(l) }
}
fn smc_loop_reset_f32(l: *mut SmcLoopF32) {
    unsafe { smcbench_ffi::smc_loop_reset_f32(l) }
}

fn msg(code: i32) -> String {
    // SAFETY: smc_error_message returns a static NUL-terminated string, never null
    unsafe { CStr::from_ptr(smc_error_message(code)) }
        .to_str()
        .unwrap()
        .to_string()
}

fn defaults() -> SmcParams {
    let mut p = MaybeUninit::<SmcParams>::uninit();
    smc_params_default(p.as_mut_ptr());
    // SAFETY: smc_params_default writes every field
    unsafe { p.assume_init() }
}

fn new_loop() -> SmcLoop {
    SmcLoop {
        magic: 0,
        storage: [0; SMC_LOOP_WORDS],
    }
}

fn new_loop32() -> SmcLoopF32 {
    SmcLoopF32 {
        magic: 0,
        storage: [0; SMC_LOOP_F32_WORDS],
    }
}

/// The error sequence of a damped oscillation with a deterministic pseudo-noise.
fn signal(k: u32) -> f64 {
    let t = k as f64 * 1e-4;
    let noise = ((k.wrapping_mul(2_654_435_761) >> 16) as f64 / 65_536.0 - 0.5) * 8e-5;
    -0.015 * (-5.0 * t).exp() * (300.0 * t).cos() + noise
}

fn paper_core_loop() -> ControlLoop<AnyController<f64>, f64> {
    let law = EsSosmc::new(
        EsSosmcParams {
            detector: DetectorKind::Stall {
                window: 100,
                band: 5e-4,
            },
            ..EsSosmcParams::default()
        },
        // the paper's rig from its one source (checked against scenarios/default.toml in
        // smcbench-sim), not a copy of its literals
        Surface::terminal(
            smcbench_core::paper::ALPHA,
            smcbench_core::paper::MASS,
            smcbench_core::paper::GAIN,
            EsSosmcParams::default().amplitude,
        )
        .unwrap(),
    )
    .unwrap();
    ControlLoop::new(EstimatorParams::default(), AnyController::EsSosmc(law)).unwrap()
}

#[test]
fn default_params_run_the_papers_es_sosmc_bit_for_bit_as_the_core() {
    let p = defaults();
    assert_eq!(
        (p.kind, p.amplitude, p.beta1, p.beta2),
        (SMC_KIND_ES_SOSMC, 0.8, 0.85, 0.1)
    );
    let mut l = new_loop();
    assert_eq!(smc_loop_init(&mut l, &p), SMC_OK);
    let mut core = paper_core_loop();
    let mut off = 0;
    for k in 0..20_000 {
        let e = signal(k);
        let (c, r) = (smc_loop_update(&mut l, e), core.update(e));
        assert_eq!(c.u_sm.to_bits(), r.u_sm.to_bits(), "u_sm at {k}");
        assert_eq!(c.sigma.to_bits(), r.sigma.to_bits(), "sigma at {k}");
        assert_eq!(c.w.to_bits(), r.w.to_bits(), "w at {k}");
        assert_eq!(c.sigma_m.to_bits(), r.sigma_m.to_bits(), "sigma_m at {k}");
        assert_eq!((c.valid, c.sigma_m_updated), (1, r.sigma_m_updated as i32));
        off += (c.branch == SMC_BRANCH_OFF) as u32;
    }
    assert!(off > 0, "the zero band of ES-SOSMC never fired");
}

#[test]
fn f32_twin_runs_the_cores_f32_loop_bit_for_bit() {
    let p = defaults();
    let mut l = new_loop32();
    assert_eq!(smc_loop_init_f32(&mut l, &p), SMC_OK);
    let mut core = paper_core_loop().cast::<f32>().unwrap();
    for k in 0..20_000 {
        let e = signal(k) as f32;
        let (c, r) = (smc_loop_update_f32(&mut l, e), core.update(e));
        assert_eq!(c.u_sm.to_bits(), r.u_sm.to_bits(), "u_sm at {k}");
        assert_eq!(c.sigma.to_bits(), r.sigma.to_bits(), "sigma at {k}");
        assert_eq!(c.w.to_bits(), r.w.to_bits(), "w at {k}");
        assert_eq!(c.sigma_m.to_bits(), r.sigma_m.to_bits(), "sigma_m at {k}");
    }
}

#[test]
fn reset_restarts_the_loop_from_its_initial_state() {
    let p = defaults();
    let (mut l, mut fresh) = (new_loop(), new_loop());
    assert_eq!(smc_loop_init(&mut l, &p), SMC_OK);
    assert_eq!(smc_loop_init(&mut fresh, &p), SMC_OK);
    for k in 0..777 {
        smc_loop_update(&mut l, signal(k));
    }
    smc_loop_reset(&mut l);
    for k in 0..3000 {
        let (a, b) = (
            smc_loop_update(&mut l, signal(k)),
            smc_loop_update(&mut fresh, signal(k)),
        );
        assert_eq!(a.u_sm.to_bits(), b.u_sm.to_bits());
        assert_eq!(a.sigma.to_bits(), b.sigma.to_bits());
    }
    let (mut l32, mut f32l) = (new_loop32(), new_loop32());
    assert_eq!(smc_loop_init_f32(&mut l32, &p), SMC_OK);
    assert_eq!(smc_loop_init_f32(&mut f32l, &p), SMC_OK);
    for k in 0..777 {
        smc_loop_update_f32(&mut l32, signal(k) as f32);
    }
    smc_loop_reset_f32(&mut l32);
    for k in 0..3000 {
        let e = signal(k) as f32;
        let (a, b) = (
            smc_loop_update_f32(&mut l32, e),
            smc_loop_update_f32(&mut f32l, e),
        );
        assert_eq!(a.u_sm.to_bits(), b.u_sm.to_bits());
    }
}

#[test]
fn every_kind_surface_and_detector_initializes_from_the_defaults() {
    for kind in SMC_KIND_TSM..=SMC_KIND_PD {
        for surface in SMC_SURFACE_TERMINAL..=SMC_SURFACE_LINEAR {
            for detector in SMC_DETECTOR_SAMPLE..=SMC_DETECTOR_ADAPTIVE {
                let p = SmcParams {
                    kind,
                    surface,
                    detector,
                    ..defaults()
                };
                let (mut l, mut l32) = (new_loop(), new_loop32());
                assert_eq!(
                    smc_loop_init(&mut l, &p),
                    SMC_OK,
                    "{kind} {surface} {detector}"
                );
                assert_eq!(smc_loop_init_f32(&mut l32, &p), SMC_OK);
                for k in 0..2000 {
                    let s = smc_loop_update(&mut l, signal(k));
                    assert!(s.valid == 1 && s.u_sm.abs() <= 0.8 + 1e-12, "{kind} at {k}");
                    let s = smc_loop_update_f32(&mut l32, signal(k) as f32);
                    assert!(s.valid == 1 && s.u_sm.abs() <= 0.8 + 1e-6, "{kind} at {k}");
                }
            }
        }
    }
    // a kind the core builds equals its own construction (TSM on the position surface)
    let p = SmcParams {
        kind: SMC_KIND_TSM,
        surface: SMC_SURFACE_POSITION,
        ..defaults()
    };
    let mut l = new_loop();
    assert_eq!(smc_loop_init(&mut l, &p), SMC_OK);
    let tsm = Tsm::new(TsmParams { amplitude: 0.8 }, Surface::Position).unwrap();
    let mut core = ControlLoop::new(EstimatorParams::default(), AnyController::Tsm(tsm)).unwrap();
    for k in 0..3000 {
        assert_eq!(
            smc_loop_update(&mut l, signal(k)).u_sm.to_bits(),
            core.update(signal(k)).u_sm.to_bits()
        );
    }
}

/// Sets one field of the defaults (kind chosen so that the field is read).
fn with(field: &str, v: f64) -> SmcParams {
    let mut p = defaults();
    match field {
        "amplitude" => p.amplitude = v,
        "beta1" => p.beta1 = v,
        "beta2" => p.beta2 = v,
        "beta" => (p.kind, p.beta) = (SMC_KIND_SOSMC, v),
        "gamma" => (p.kind, p.gamma) = (SMC_KIND_SOSMC, v),
        "alpha" => p.alpha = v,
        "mass" => p.mass = v,
        "gain" => p.gain = v,
        "delta" => (p.surface, p.delta) = (SMC_SURFACE_TERMINAL_DELTA, v),
        "slope" => (p.surface, p.slope) = (SMC_SURFACE_LINEAR, v),
        "rate" => p.rate = v,
        "cutoff" => p.cutoff = v,
        "hysteresis" => (p.detector, p.hysteresis) = (SMC_DETECTOR_HYSTERESIS, v),
        "stall_band" => p.stall_band = v,
        "noise_gain" => (p.detector, p.noise_gain) = (SMC_DETECTOR_ADAPTIVE, v),
        "r1" => (p.kind, p.r1) = (SMC_KIND_TWISTING, v),
        "r2" => (p.kind, p.r2) = (SMC_KIND_TWISTING, v),
        "k1" => (p.kind, p.k1) = (SMC_KIND_SUPER_TWISTING, v),
        "k2" => (p.kind, p.k2) = (SMC_KIND_SUPER_TWISTING, v),
        "peer_slope" => (p.kind, p.peer_slope) = (SMC_KIND_SMC1, v),
        "kp" => (p.kind, p.kp) = (SMC_KIND_PD, v),
        "kd" => (p.kind, p.kd) = (SMC_KIND_PD, v),
        "ki" => (p.kind, p.ki) = (SMC_KIND_PD, v),
        _ => panic!("no field {field}"),
    }
    p
}

#[test]
fn every_parameter_error_names_the_parameter_and_its_range() {
    let cases: &[(&str, f64, &str)] = &[
        ("amplitude", 0.0, "(0, inf)"),
        ("beta1", 1.0, "[0, 1)"),
        ("beta2", 0.9, "(-1, beta1]"),
        ("beta", -0.1, "[0, 1)"),
        ("gamma", 0.5, "[1, inf)"),
        ("alpha", 0.0, "(0, inf)"),
        ("mass", -1.0, "(0, inf)"),
        ("gain", 0.0, "(0, inf)"),
        ("delta", 0.0, "(0, inf)"),
        ("slope", -1.0, "[0, inf)"),
        ("rate", 0.0, "(0, inf)"),
        ("cutoff", 6000.0, "(0, rate/2)"),
        ("hysteresis", -1.0, "[0, inf)"),
        ("stall_band", -1.0, "[0, inf)"),
        ("noise_gain", -1.0, "[0, inf)"),
        ("r1", 0.1, "(r2, inf)"),
        ("r2", 0.0, "(0, r1)"),
        ("k1", 0.0, "(0, inf)"),
        ("k2", 0.0, "(0, inf)"),
        ("peer_slope", -1.0, "[0, inf)"),
        ("kp", -1.0, "[0, inf)"),
        ("kd", -1.0, "[0, inf)"),
        ("ki", -1.0, "[0, inf)"),
    ];
    for &(field, bad, range) in cases {
        for (v, what) in [(bad, "out of range"), (f64::NAN, "not finite")] {
            let p = with(field, v);
            let (mut l, mut l32) = (new_loop(), new_loop32());
            let code = smc_loop_init(&mut l, &p);
            assert!(code <= -10, "{field} = {v}: code {code}");
            assert_eq!(smc_loop_init_f32(&mut l32, &p), code, "{field}");
            let m = msg(code);
            assert!(
                m.starts_with(&format!("SmcParams.{field} is {what}")) && m.contains(range),
                "{field} = {v}: {m}"
            );
            // a failed init leaves the loop uninitialized: invalid steps only
            let s = smc_loop_update(&mut l, 0.01);
            assert_eq!((s.valid, s.u_sm, s.branch), (0, 0.0, SMC_BRANCH_INVALID));
        }
    }
    let p = SmcParams {
        stall_window: 0,
        ..defaults()
    };
    let m = msg(smc_loop_init(&mut new_loop(), &p));
    assert!(
        m.starts_with("SmcParams.stall_window is out of range"),
        "{m}"
    );
    for (p, code) in [
        (
            SmcParams {
                kind: 7,
                ..defaults()
            },
            SMC_ERR_KIND,
        ),
        (
            SmcParams {
                surface: -1,
                ..defaults()
            },
            SMC_ERR_SURFACE,
        ),
        (
            SmcParams {
                detector: 4,
                ..defaults()
            },
            SMC_ERR_DETECTOR,
        ),
    ] {
        assert_eq!(smc_loop_init(&mut new_loop(), &p), code);
        assert!(msg(code).contains("allowed"));
    }
}

#[test]
fn f32_init_names_a_parameter_that_does_not_survive_the_rounding() {
    // β₁ = 1 − 1e-9 is valid in f64 and rounds to 1.0 in f32
    let p = with("beta1", 1.0 - 1e-9);
    assert_eq!(smc_loop_init(&mut new_loop(), &p), SMC_OK);
    let code = smc_loop_init_f32(&mut new_loop32(), &p);
    assert!(
        msg(code).starts_with("SmcParams.beta1 is out of range"),
        "{}",
        msg(code)
    );
}

#[test]
fn null_pointers_are_refused_without_a_crash() {
    let p = defaults();
    let mut l = new_loop();
    let mut l32 = new_loop32();
    assert_eq!(smc_loop_init(std::ptr::null_mut(), &p), SMC_ERR_NULL);
    assert_eq!(smc_loop_init(&mut l, std::ptr::null()), SMC_ERR_NULL);
    assert_eq!(smc_loop_init_f32(std::ptr::null_mut(), &p), SMC_ERR_NULL);
    assert_eq!(smc_loop_init_f32(&mut l32, std::ptr::null()), SMC_ERR_NULL);
    smc_params_default(std::ptr::null_mut());
    smc_loop_reset(std::ptr::null_mut());
    smc_loop_reset_f32(std::ptr::null_mut());
    let s = smc_loop_update(std::ptr::null_mut(), 0.01);
    assert_eq!((s.valid, s.u_sm, s.branch), (0, 0.0, SMC_BRANCH_INVALID));
    let s = smc_loop_update_f32(std::ptr::null_mut(), 0.01);
    assert_eq!((s.valid, s.u_sm, s.branch), (0, 0.0, SMC_BRANCH_INVALID));
    assert!(msg(SMC_ERR_NULL).contains("null"));
}

#[test]
fn an_uninitialized_loop_and_non_finite_errors_give_invalid_steps() {
    // never initialized: the magic word is not set
    let mut l = new_loop();
    let s = smc_loop_update(&mut l, 0.01);
    assert_eq!((s.valid, s.u_sm), (0, 0.0));
    let mut l32 = new_loop32();
    assert_eq!(smc_loop_update_f32(&mut l32, 0.01).valid, 0);
    // an f64 loop's storage is not an f32 loop
    assert_eq!(smc_loop_init(&mut l, &defaults()), SMC_OK);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let s = smc_loop_update(&mut l, bad);
        assert_eq!((s.valid, s.u_sm, s.branch), (0, 0.0, SMC_BRANCH_INVALID));
    }
    assert_eq!(smc_loop_update(&mut l, -0.015).valid, 1);
}

/// A seeded xorshift64* stream for the corruption tests.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// Overwrites 1 to 4 random bytes of `storage` (at least one with a different value).
fn corrupt(bytes: &mut [u8], rng: &mut Rng) {
    let n = 1 + rng.below(4);
    for k in 0..n {
        let i = rng.below(bytes.len() as u64) as usize;
        let v = rng.next() as u8;
        // the first write always changes its byte
        bytes[i] = if k == 0 && v == bytes[i] { !v } else { v };
    }
}

fn storage_bytes(l: &mut SmcLoop) -> &mut [u8] {
    // SAFETY: the storage is plain u64 words; any byte pattern is a valid u64
    unsafe {
        std::slice::from_raw_parts_mut(
            l.storage.as_mut_ptr().cast::<u8>(),
            std::mem::size_of_val(&l.storage),
        )
    }
}

fn storage_bytes32(l: &mut SmcLoopF32) -> &mut [u8] {
    // SAFETY: as storage_bytes
    unsafe {
        std::slice::from_raw_parts_mut(
            l.storage.as_mut_ptr().cast::<u8>(),
            std::mem::size_of_val(&l.storage),
        )
    }
}

fn is_invalid_step(s: &SmcStep) -> bool {
    s.valid == 0
        && s.u_sm == 0.0
        && s.sigma.is_nan()
        && s.w.is_nan()
        && s.branch == SMC_BRANCH_INVALID
        && s.sigma_m_updated == 0
}

fn is_invalid_step32(s: &SmcStepF32) -> bool {
    s.valid == 0
        && s.u_sm == 0.0
        && s.sigma.is_nan()
        && s.w.is_nan()
        && s.branch == SMC_BRANCH_INVALID
        && s.sigma_m_updated == 0
}

#[test]
fn the_issues_corrupted_kind_byte_gives_an_invalid_step_not_a_crash() {
    // issue 22: smc_loop_init(&l,&p); ((unsigned char*)l.storage)[0] = 7; smc_loop_update(&l, 1e-3);
    let p = defaults();
    let mut l = new_loop();
    assert_eq!(smc_loop_init(&mut l, &p), SMC_OK);
    storage_bytes(&mut l)[0] = 7;
    let s = smc_loop_update(&mut l, 1e-3);
    assert!(is_invalid_step(&s), "{s:?}");
    // the loop is uninitialized from then on: reset does not revive it, init does
    assert_eq!(l.magic, 0);
    smc_loop_reset(&mut l);
    assert!(is_invalid_step(&smc_loop_update(&mut l, 1e-3)));
    assert_eq!(smc_loop_init(&mut l, &p), SMC_OK);
    assert_eq!(smc_loop_update(&mut l, -0.015).valid, 1);

    let mut l32 = new_loop32();
    assert_eq!(smc_loop_init_f32(&mut l32, &p), SMC_OK);
    storage_bytes32(&mut l32)[0] = 7;
    let s = smc_loop_update_f32(&mut l32, 1e-3);
    assert!(is_invalid_step32(&s), "{s:?}");
    assert_eq!(l32.magic, 0);
}

/// Every kind, each with a few samples run so the state is not the initial one.
fn kinds() -> Vec<SmcParams> {
    (SMC_KIND_TSM..=SMC_KIND_PD)
        .map(|kind| SmcParams { kind, ..defaults() })
        .collect()
}

#[test]
fn ten_thousand_random_corruptions_of_the_storage_give_invalid_steps_never_a_crash() {
    // seeded: 10,000 loops (every kind, f64 and f32), each run 0..64 samples, then 1..4
    // storage bytes overwritten with the magic word intact; the next update or reset must
    // neither crash nor run on the corrupted bytes: every one gives the invalid step, and so
    // does every later update (the loop is uninitialized until smc_loop_init)
    let mut rng = Rng(0x22_5eed_c0de);
    let kinds = kinds();
    for trial in 0..10_000u32 {
        let p = &kinds[trial as usize % kinds.len()];
        let run = rng.below(64) as u32;
        let reset_first = rng.below(4) == 0;
        if trial % 2 == 0 {
            let mut l = new_loop();
            assert_eq!(smc_loop_init(&mut l, p), SMC_OK);
            for k in 0..run {
                assert_eq!(smc_loop_update(&mut l, signal(k)).valid, 1);
            }
            corrupt(storage_bytes(&mut l), &mut rng);
            if reset_first {
                smc_loop_reset(&mut l);
            }
            for k in 0..3 {
                let s = smc_loop_update(&mut l, signal(run + k));
                assert!(is_invalid_step(&s), "trial {trial}: {s:?}");
            }
            assert_eq!(l.magic, 0, "trial {trial}");
        } else {
            let mut l = new_loop32();
            assert_eq!(smc_loop_init_f32(&mut l, p), SMC_OK);
            for k in 0..run {
                assert_eq!(smc_loop_update_f32(&mut l, signal(k) as f32).valid, 1);
            }
            corrupt(storage_bytes32(&mut l), &mut rng);
            if reset_first {
                smc_loop_reset_f32(&mut l);
            }
            for k in 0..3 {
                let s = smc_loop_update_f32(&mut l, signal(run + k) as f32);
                assert!(is_invalid_step32(&s), "trial {trial}: {s:?}");
            }
            assert_eq!(l.magic, 0, "trial {trial}");
        }
    }
}

#[test]
fn every_single_bit_flip_of_the_storage_is_caught() {
    // exhaustive over the bits: each of the 2048 (f64) and 1152 (f32) single-bit flips of a
    // running ES-SOSMC loop gives the invalid step
    let p = defaults();
    let bits = std::mem::size_of::<[u64; SMC_LOOP_WORDS]>() * 8;
    for bit in 0..bits {
        let mut l = new_loop();
        assert_eq!(smc_loop_init(&mut l, &p), SMC_OK);
        for k in 0..20 {
            smc_loop_update(&mut l, signal(k));
        }
        storage_bytes(&mut l)[bit / 8] ^= 1 << (bit % 8);
        assert!(is_invalid_step(&smc_loop_update(&mut l, 1e-3)), "bit {bit}");
    }
    let bits = std::mem::size_of::<[u32; SMC_LOOP_F32_WORDS]>() * 8;
    for bit in 0..bits {
        let mut l = new_loop32();
        assert_eq!(smc_loop_init_f32(&mut l, &p), SMC_OK);
        for k in 0..20 {
            smc_loop_update_f32(&mut l, signal(k) as f32);
        }
        storage_bytes32(&mut l)[bit / 8] ^= 1 << (bit % 8);
        assert!(
            is_invalid_step32(&smc_loop_update_f32(&mut l, 1e-3)),
            "bit {bit}"
        );
    }
}

#[test]
fn an_intact_loop_moved_by_value_keeps_running() {
    // the checksum is of the storage's content, not its address: a loop copied to another
    // place (memcpy, as C may) is still intact; rewriting a byte with its own value too
    let p = defaults();
    let mut a = new_loop();
    assert_eq!(smc_loop_init(&mut a, &p), SMC_OK);
    for k in 0..50 {
        smc_loop_update(&mut a, signal(k));
    }
    let mut b = SmcLoop {
        magic: a.magic,
        storage: a.storage,
    };
    let v = storage_bytes(&mut b)[3];
    storage_bytes(&mut b)[3] = v;
    for k in 50..100 {
        let (sa, sb) = (
            smc_loop_update(&mut a, signal(k)),
            smc_loop_update(&mut b, signal(k)),
        );
        assert_eq!(sa.valid, 1);
        assert_eq!(sa, sb);
    }
}
