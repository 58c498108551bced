//! The single-precision core against the double-precision one.
//!
//! Both are the same generic code; the f32 instantiation is compared with the f64 one on the
//! same error sequence. Tolerances are derived from the f32 rounding of the inputs:
//! - the measured error e ≈ 15 mm is held in f32 with ulp(0.015) = 9.3e-10 m; the backward
//!   difference multiplies it by f_s = 10 kHz, so one difference can be off by ~1e-5 m/s; the
//!   critically damped low-pass (DC gain 1) averages these, so |w₃₂ − w₆₄| stays within a few
//!   1e-5 m/s (bound used: 1e-4 m/s);
//! - σ = e + δ·w|w| with δ ≈ 0.25 s²/m and |w| ≲ 0.5 m/s moves by ≤ 2δ|w|·Δw ≈ 2.5e-5 m, plus the
//!   ulp of e (bound used: 5e-5 m);
//! - the relay laws compare σ with β·σ_M: where σ is within the bound above of a threshold the
//!   two precisions may switch one sample apart, so u_sm may differ at a small fraction of
//!   samples only (bound used: 1 %), and where it differs both are in {−U, 0, U}.

use smcbench_core::controller::{AnyController as AnyG, ControlLoop as LoopG};
use smcbench_core::{f32 as s, AnyController, ControlLoop, DetectorKind, EstimatorParams};
use smcbench_core::{
    EsSosmc, EsSosmcParams, Pid, PidParams, Smc1, Smc1Params, Sosmc, SosmcParams, SuperTwisting,
    SuperTwistingParams, Surface, Tsm, TsmParams, Twisting, TwistingParams,
};

/// A decaying oscillation around the target plus a deterministic ±40 µm pseudo-noise (as in
/// the step benchmark), 1 s at 10 kHz.
fn signal(k: u32) -> f64 {
    let t = k as f64 * 1e-4;
    let noise = ((k.wrapping_mul(2_654_435_761) >> 16) as f64 / 65_536.0 - 0.5) * 8e-5;
    -0.015 * (-5.0 * t).exp() * (300.0 * t).cos() + noise
}

fn surface() -> Surface {
    Surface::terminal(1.2, 0.538, 3.28, 0.8).unwrap()
}

fn every_controller() -> Vec<(&'static str, AnyController)> {
    let det = [
        DetectorKind::Sample,
        DetectorKind::Hysteresis { epsilon: 2e-5 },
        DetectorKind::Stall {
            window: 100,
            band: 5e-4,
        },
        DetectorKind::Adaptive {
            gain: 3.0,
            window: 100,
            band: 5e-4,
        },
    ];
    let mut v = vec![
        (
            "tsm",
            AnyController::Tsm(Tsm::new(TsmParams::default(), surface()).unwrap()),
        ),
        (
            "twisting",
            AnyController::Twisting(Twisting::new(TwistingParams::rule(0.8)).unwrap()),
        ),
        (
            "super-twisting",
            AnyController::SuperTwisting(
                SuperTwisting::new(SuperTwistingParams::rule(0.8, 0.07, 0.538, 3.28, 1.0, 1e4))
                    .unwrap(),
            ),
        ),
        (
            "smc1",
            AnyController::Smc1(Smc1::new(Smc1Params::rule(0.8, 0.538, 3.28, 1.0, 0.015)).unwrap()),
        ),
        (
            "pd",
            AnyController::Pid(Pid::new(PidParams::rule(0.8, 0.538, 3.28, 0.0012, 1e4)).unwrap()),
        ),
    ];
    for d in det {
        v.push((
            "es-sosmc",
            AnyController::EsSosmc(
                EsSosmc::new(
                    EsSosmcParams {
                        detector: d,
                        ..EsSosmcParams::default()
                    },
                    surface(),
                )
                .unwrap(),
            ),
        ));
        v.push((
            "sosmc",
            AnyController::Sosmc(
                Sosmc::new(
                    SosmcParams {
                        detector: d,
                        init_phase: true,
                        ..SosmcParams::default()
                    },
                    surface(),
                )
                .unwrap(),
            ),
        ));
    }
    v
}

struct Diff {
    w: f64,
    sigma: f64,
    u_differs: usize,
    n: usize,
}

fn compare(c: AnyController) -> Diff {
    let mut a = ControlLoop::new(EstimatorParams::default(), c).unwrap();
    let mut b: s::ControlLoop<s::AnyController> = a.cast().unwrap();
    let mut d = Diff {
        w: 0.0,
        sigma: 0.0,
        u_differs: 0,
        n: 10_000,
    };
    let u = a.controller_amplitude();
    for k in 0..d.n as u32 {
        let e = signal(k);
        let x = a.update(e);
        let y = b.update(e as f32);
        assert_eq!(x.valid, y.valid);
        assert!(y.u_sm.is_finite() && (y.u_sm as f64).abs() <= u * (1.0 + 1e-7));
        d.w = d.w.max((x.w - y.w as f64).abs());
        d.sigma = d.sigma.max((x.sigma - y.sigma as f64).abs());
        if x.u_sm != y.u_sm as f64 {
            // continuous laws (super-twisting, PD) differ by rounding at every sample; count
            // only differences larger than f32 rounding of u
            if (x.u_sm - y.u_sm as f64).abs() > 1e-5 * u {
                d.u_differs += 1;
            }
        }
    }
    d
}

trait Amp {
    fn controller_amplitude(&self) -> f64;
}
impl Amp for ControlLoop<AnyController> {
    fn controller_amplitude(&self) -> f64 {
        use smcbench_core::Controller;
        self.controller().amplitude()
    }
}

#[test]
fn f32_loops_track_the_f64_loops_within_the_rounding_bounds() {
    for (name, c) in every_controller() {
        let d = compare(c);
        eprintln!(
            "{name}: max dw {:.2e} m/s, max dsigma {:.2e} m, u differs {}/{}",
            d.w, d.sigma, d.u_differs, d.n
        );
        assert!(d.w < 1e-4, "{name}: max |w32 - w64| = {} m/s", d.w);
        assert!(
            d.sigma < 5e-5,
            "{name}: max |sigma32 - sigma64| = {} m",
            d.sigma
        );
        assert!(
            d.u_differs * 100 <= d.n,
            "{name}: u_sm differs at {} of {} samples",
            d.u_differs,
            d.n
        );
    }
}

#[test]
fn f32_es_sosmc_output_is_ternary_and_invalid_samples_are_rejected() {
    let law = s::EsSosmc::new(
        s::EsSosmcParams::default(),
        s::Surface::terminal(1.2, 0.538, 3.28, 0.8).unwrap(),
    )
    .unwrap();
    let mut l = s::ControlLoop::new(
        s::EstimatorParams::default(),
        s::AnyController::EsSosmc(law),
    )
    .unwrap();
    for k in 0..5000 {
        let st = l.update(signal(k) as f32);
        assert!([-0.8f32, 0.0, 0.8].contains(&st.u_sm), "u_sm = {}", st.u_sm);
    }
    let sm = l.update(0.001).sigma_m;
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let st = l.update(bad);
        assert_eq!((st.u_sm, st.valid, st.sigma_m), (0.0, false, sm));
    }
    // an f32 difference that overflows is rejected too (f32::MAX − 0.001 times 1e4)
    assert!(!l.update(f32::MAX).valid);
}

#[test]
fn cast_to_f32_names_a_parameter_that_does_not_survive_the_rounding() {
    // β₁ = 1 − 1e-9 is in [0, 1) in f64 but rounds to 1.0 in f32
    let c = EsSosmc::new(
        EsSosmcParams {
            beta1: 1.0 - 1e-9,
            ..EsSosmcParams::default()
        },
        surface(),
    )
    .unwrap();
    let e = AnyController::EsSosmc(c).cast::<f32>().unwrap_err();
    assert_eq!((e.param.name(), e.allowed()), ("beta1", "[0, 1)"));
    // a δ that underflows f32 is rejected by name
    let t = Tsm::new(
        TsmParams::default(),
        Surface::terminal_delta(1e-50).unwrap(),
    )
    .unwrap();
    assert_eq!(
        AnyController::Tsm(t).cast::<f32>().unwrap_err().param,
        "delta"
    );
    // an amplitude that overflows f32
    let t = Tsm::new(TsmParams { amplitude: 1e300 }, Surface::Position).unwrap();
    assert_eq!(
        AnyController::Tsm(t).cast::<f32>().unwrap_err().allowed(),
        "a finite number"
    );
}

#[test]
fn cast_to_f64_rebuilds_a_bit_identical_loop() {
    // f64 → f64 cast rebuilds the same controller: bit-identical outputs
    for (name, c) in every_controller() {
        let mut a = ControlLoop::new(EstimatorParams::default(), c).unwrap();
        let mut b: LoopG<AnyG<f64>, f64> = a.cast().unwrap();
        for k in 0..3000 {
            let (x, y) = (a.update(signal(k)), b.update(signal(k)));
            assert_eq!(x.u_sm.to_bits(), y.u_sm.to_bits(), "{name} at {k}");
            assert_eq!(x.sigma.to_bits(), y.sigma.to_bits(), "{name} at {k}");
        }
    }
}
