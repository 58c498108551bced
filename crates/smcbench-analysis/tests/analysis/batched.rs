//! compare and sweep run through the batched engine: their results are bit for bit those of
//! single runs, at 1 and 2 threads.

use smcbench_analysis::sweep::{Param, SweepDef};
use smcbench_analysis::{compare, CompareOptions, Contender};
use smcbench_sim::{ControllerKind, Engine, Scenario};

#[test]
fn compare_seeds_equals_single_runs_at_one_and_two_threads() {
    let mut s = Scenario::paper_default();
    s.duration = 0.4;
    s.metrics.steady_from = 0.3;
    let v = s.validate().unwrap();
    let contenders: Vec<Contender> = ControllerKind::ALL
        .into_iter()
        .map(Contender::Builtin)
        .collect();
    let json = |threads| {
        let opts = CompareOptions {
            seeds: 21, // two full groups of 8 and one of 5
            robustness: false,
            traces: false,
            threads: Some(threads),
            progress: None,
        };
        serde_json::to_string(&compare(&v, &contenders, &opts).unwrap().summary).unwrap()
    };
    let (one, two) = (json(1), json(2));
    assert_eq!(one, two);
    // the per-seed statistics come from the same metrics as single runs: check the first
    // seed's summaries, which the comparison prints in full
    let summary: serde_json::Value = serde_json::from_str(&one).unwrap();
    for kind in ControllerKind::ALL {
        let e = Engine::new(&v, kind).unwrap();
        let single = serde_json::to_value(e.summarize(v.seed, &mut ())).unwrap();
        assert_eq!(summary["runs"][kind.name()], single, "{kind:?}");
    }
}

#[test]
fn sweep_rows_equal_single_runs() {
    let mut s = Scenario::paper_default();
    s.duration = 0.2;
    s.metrics.steady_from = 0.1;
    let def = SweepDef::new(
        &s.validate().unwrap(),
        vec![
            Param::parse("controller.kind=tsm,es-sosmc,twisting").unwrap(),
            Param::parse("controller.beta2=0.1,0.95").unwrap(),
        ],
        11,
    )
    .unwrap();
    let ids: Vec<u64> = (0..def.items()).collect();
    let batched = def.run_items(&ids, None);
    assert_eq!(batched.len(), ids.len());
    let mut refused = 0;
    for (&id, row) in ids.iter().zip(&batched) {
        let alone = def.run_item(id, None);
        assert_eq!(row.fields(), alone.fields(), "item {id}");
        refused += !row.error.is_empty() as u32;
    }
    // β₂ = 0.95 > β₁ = 0.85 is refused where it is used: the es-sosmc cell of 11 seeds (only
    // the controller that runs is built, so tsm and twisting run with any β₂)
    assert_eq!(refused, 11);
}
