//! A pack of L runs computes, lane by lane, bit for bit what L single runs compute: every
//! controller, every σ_M detector, with and without the initializing phase, in `f64` and
//! `f32`, on error sequences that mix a converging oscillation with noise, plateaus, and
//! non-finite or huge samples (the rejected-sample paths).

use proptest::prelude::*;
use smcbench_core::controller::{AnyController as AnyG, ControlLoop as LoopG, Step};
use smcbench_core::{
    AnyController, DetectorKind, EsSosmc, EsSosmcParams, EstimatorParams, Pack, Pid, PidParams,
    Real, Smc1, Smc1Params, Sosmc, SosmcParams, SuperTwisting, SuperTwistingParams, Surface, Tsm,
    TsmParams, Twisting, TwistingParams,
};

const L: usize = 8;

fn surface() -> Surface {
    Surface::terminal(1.2, 0.538, 3.28, 0.8).unwrap()
}

fn every_controller() -> Vec<AnyController> {
    let mut v = vec![
        AnyController::Tsm(Tsm::new(TsmParams::default(), surface()).unwrap()),
        AnyController::Tsm(Tsm::new(TsmParams::default(), Surface::linear(0.01).unwrap()).unwrap()),
        AnyController::Twisting(Twisting::new(TwistingParams::rule(0.8)).unwrap()),
        AnyController::SuperTwisting(
            SuperTwisting::new(SuperTwistingParams::rule(0.8, 0.07, 0.538, 3.28, 1.0, 1e4))
                .unwrap(),
        ),
        AnyController::Smc1(Smc1::new(Smc1Params::rule(0.8, 0.538, 3.28, 1.0, 0.015)).unwrap()),
        AnyController::Pid(Pid::new(PidParams::rule(0.8, 0.538, 3.28, 0.0012, 1e4)).unwrap()),
        // an integral that winds against the saturation
        AnyController::Pid(
            Pid::new(PidParams {
                amplitude: 0.8,
                kp: 60.0,
                kd: 2.0,
                ki: 4000.0,
                rate: 1e4,
            })
            .unwrap(),
        ),
    ];
    for detector in [
        DetectorKind::Sample,
        DetectorKind::Hysteresis { epsilon: 2e-5 },
        DetectorKind::Stall {
            window: 5,
            band: 5e-4,
        },
        DetectorKind::Adaptive {
            gain: 3.0,
            window: 7,
            band: 5e-4,
        },
    ] {
        for init_phase in [false, true] {
            v.push(AnyController::EsSosmc(
                EsSosmc::new(
                    EsSosmcParams {
                        detector,
                        init_phase,
                        ..EsSosmcParams::default()
                    },
                    surface(),
                )
                .unwrap(),
            ));
            v.push(AnyController::Sosmc(
                Sosmc::new(
                    SosmcParams {
                        detector,
                        init_phase,
                        gamma: 2.0,
                        ..SosmcParams::default()
                    },
                    surface(),
                )
                .unwrap(),
            ));
        }
    }
    v
}

/// One sample: a decaying oscillation with noise, a plateau (repeated value), or a sample that
/// must be rejected.
fn sample() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => (-0.02f64..0.02, -4e-5f64..4e-5).prop_map(|(a, n)| a + n),
        2 => Just(0.001),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e300),
    ]
}

/// The record's fields as comparable bits (the branch as its code; a NaN's payload is left out).
fn key<F: Real>(s: &Step<F>) -> [u64; 8] {
    let b = |x: F| {
        let x = x.to_f64();
        if x.is_nan() {
            u64::MAX
        } else {
            x.to_bits()
        }
    };
    [
        b(s.u_sm),
        b(s.e),
        b(s.w),
        b(s.sigma),
        b(s.sigma_m),
        s.branch.code() as u64,
        s.sigma_m_updated as u64,
        s.valid as u64,
    ]
}

#[allow(clippy::needless_range_loop)] // lane i of the pack against run i
fn check<F: Real>(c: AnyG<F>, seqs: &[Vec<f64>]) {
    let single = LoopG::new(EstimatorParams::default().cast(), c).unwrap();
    let mut pack = single.lanes::<L>();
    let mut alone: Vec<_> = (0..L).map(|_| single).collect();
    let n = seqs.iter().map(Vec::len).min().unwrap_or(0);
    for k in 0..n {
        let e: [F; L] = std::array::from_fn(|i| F::of(seqs[i][k]));
        let p = pack.update(Pack(e));
        for i in 0..L {
            let s = alone[i].update(e[i]);
            let lane = Step {
                u_sm: p.u_sm.lane(i),
                e: p.e.lane(i),
                w: p.w.lane(i),
                sigma: p.sigma.lane(i),
                sigma_m: p.sigma_m.lane(i),
                branch: smcbench_core::Branch::from_code(p.branch[i] as i32).unwrap(),
                sigma_m_updated: p.sigma_m_updated.0[i],
                valid: p.valid.0[i],
            };
            assert_eq!(key(&lane), key(&s), "{c:?}, lane {i}, sample {k}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn every_lane_of_a_pack_is_the_single_run(
        seqs in proptest::collection::vec(proptest::collection::vec(sample(), 120..240), L)
    ) {
        for c in every_controller() {
            check::<f64>(c, &seqs);
            check::<f32>(c.cast().unwrap(), &seqs);
        }
    }
}
