//! The batched engine computes every run bit for bit as a single run does: every controller
//! kind, every σ_M detector, both precisions, a diverging scenario, many seeds, batches of
//! 16, 8, 4 and 1 lanes with uneven fill.

use smcbench_sim::batch::LANES;
use smcbench_sim::scenario::{DetectorName, Precision};
use smcbench_sim::{ControllerKind, Engine, Metrics, Scenario};

/// Every field, floats by their shortest round-trip text (equal text ⇔ equal bits here).
fn bits(m: &Metrics) -> String {
    format!("{m:?}")
}

fn check(s: &Scenario, kind: ControllerKind, seeds: &[u64]) {
    let v = s.validate().unwrap();
    let e = Engine::new(&v, kind).unwrap();
    let single: Vec<String> = seeds.iter().map(|&q| bits(&e.run(q, &mut ()))).collect();
    // the whole list (groups of 16, then the rest in 8 or 4 lanes or alone) and uneven slices
    for cut in [seeds.len(), 7, 3, 1] {
        let mut got = Vec::new();
        for chunk in seeds.chunks(cut) {
            got.extend(e.run_many(chunk).iter().map(bits));
        }
        for (i, (a, b)) in single.iter().zip(&got).enumerate() {
            assert_eq!(a, b, "{kind:?}, seed {}, groups of {cut}", seeds[i]);
        }
        // and the summaries (what every skin prints)
        let ms = e.run_many(&seeds[..cut.min(seeds.len())]);
        for (m, &q) in ms.iter().zip(seeds) {
            let a = serde_json::to_string(&e.summary(q, m)).unwrap();
            let b = serde_json::to_string(&e.summarize(q, &mut ())).unwrap();
            assert_eq!(a, b);
        }
    }
}

#[test]
fn every_controller_and_detector_batch_equals_single() {
    let seeds: Vec<u64> = (1..=13).chain([1000, u64::MAX]).collect();
    for detector in [
        DetectorName::Sample,
        DetectorName::Hysteresis,
        DetectorName::Stall,
        DetectorName::Adaptive,
    ] {
        let mut s = Scenario::paper_default();
        s.duration = 0.4;
        s.metrics.steady_from = 0.3;
        s.controller.detector = detector;
        s.controller.hysteresis = 2e-5;
        for kind in ControllerKind::ALL {
            check(&s, kind, &seeds);
        }
    }
}

#[test]
fn sixty_four_seeds_of_the_paper_scenario() {
    let s = Scenario::paper_default();
    let seeds: Vec<u64> = (0..64).map(|i| i * 7919 + 3).collect();
    for kind in [ControllerKind::EsSosmc, ControllerKind::Tsm] {
        check(&s, kind, &seeds);
    }
    assert_eq!(LANES, 16);
}

#[test]
fn f32_precision_and_a_rich_disturbance() {
    let mut s = Scenario::paper_default();
    s.duration = 0.3;
    s.metrics.steady_from = 0.2;
    s.controller.precision = Precision::F32;
    s.disturbance.random = 0.2;
    s.disturbance.gain_ripple = 0.05;
    s.disturbance.constant = 0.1;
    s.sensor.delay = 2;
    s.sensor.quantization = 1e-6;
    s.integrator.substeps = 3;
    let seeds: Vec<u64> = (1..=11).collect();
    for kind in ControllerKind::ALL {
        check(&s, kind, &seeds);
    }
    // no lag: the double-integrator form of the step
    let mut d = s.clone();
    d.controller.precision = Precision::F64;
    smcbench_sim::plant::Plant::double_integrator(&mut d, 3.0, 0.0);
    d.controller.kind = ControllerKind::Tsm;
    check(&d, ControllerKind::Tsm, &seeds);
}

#[test]
fn diverging_runs_stop_at_the_same_sample_in_a_batch() {
    let mut s = Scenario::paper_default();
    s.disturbance.viscous = 2e4; // explicit integration of a stiff load blows up
    let seeds: Vec<u64> = (1..=10).collect();
    for kind in [
        ControllerKind::EsSosmc,
        ControllerKind::Tsm,
        ControllerKind::Pd,
    ] {
        let e = Engine::new(&s.validate().unwrap(), kind).unwrap();
        let ms = e.run_many(&seeds);
        assert!(ms.iter().all(|m| m.diverged()), "{kind:?}");
        check(&s, kind, &seeds);
    }
}
