//! # smcbench-wasm
//!
//! The engine of the interactive tuner (`smcbench tuner`): one call takes the scenario the
//! page was written with and the page's state (the URL hash, `--set` keys) and returns, as
//! one JSON object, everything the page shows: each controller's run summary (every metric
//! as the exact JSON text of `smcbench run --json`), decimated traces for the plots, the five
//! findings, the design numbers of the admissible (β₁, β₂) set, the predicted chattering,
//! and the scenario as TOML for "download scenario". Invalid state gives the CLI's messages,
//! each blamed on the key it names; nothing panics on any input.
//!
//! Compiled to `wasm32-unknown-unknown` (`crates/smcbench-wasm/build.sh`), the raw exports of
//! [`abi`] are what the page's JavaScript calls; on the host [`tune`] is a plain function.
//!
//! ```
//! let out: serde_json::Value =
//!     serde_json::from_str(&smcbench_wasm::tune(smcbench_sim::DEFAULT_SCENARIO, "seed=7"))?;
//! assert_eq!(out["ok"], true);
//! assert_eq!(out["runs"][1]["controller"], "es-sosmc");
//! # Ok::<(), serde_json::Error>(())
//! ```

pub mod abi;
mod hash;
mod trace;

pub use hash::SCENARIO_KEYS;

use serde::Serialize;
use serde_json::{json, Value};
use smcbench_analysis::evaluate::{design, DesignRequest};
use smcbench_analysis::{evaluate_findings, harmonic_balance_of};
use smcbench_sim::{ControllerKind, Engine, Metrics, Scenario, ValidScenario};

pub use hash::{parse_hash, HashState};
pub use trace::{Trace, TRACE_BUCKETS};

/// The controllers shown when the hash names none: the paper's comparison.
pub const DEFAULT_CONTROLLERS: [ControllerKind; 2] = [ControllerKind::Tsm, ControllerKind::EsSosmc];

/// The page key that lists the controllers shown (not a scenario key).
pub const CONTROLLERS_KEY: &str = "controllers";

/// One message of a rejected state: the key it blames (`None`: the state as a whole) and the
/// message the CLI prints for the same `--set`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KeyError {
    /// The key, as in the hash (`controller.beta2`), when the message names one.
    pub key: Option<String>,
    /// The CLI's message.
    pub message: String,
}

/// The whole answer for `base` (scenario TOML) and `hash` (the page state), as JSON text.
/// Never panics: an invalid state is `{"ok": false, "errors": [...]}`.
pub fn tune(base: &str, hash: &str) -> String {
    let value = match evaluate(base, hash) {
        Ok(v) => v,
        Err(errors) => json!({ "ok": false, "errors": errors }),
    };
    serde_json::to_string(&value).unwrap_or_else(|e| {
        format!(
            "{{\"ok\":false,\"errors\":[{{\"key\":null,\"message\":{:?}}}]}}",
            e.to_string()
        )
    })
}

/// The scenario of `base` with the hash's overrides, validated exactly as `smcbench run
/// --scenario <base> --set k=v …` does (same messages), and the controllers to show.
pub fn state(
    base: &str,
    hash: &str,
) -> Result<(ValidScenario, Vec<ControllerKind>), Vec<KeyError>> {
    let h = parse_hash(hash);
    // the key the error blames, typed (the key the page set, or the one its rule reads)
    let blame = |e: smcbench_sim::ScenarioError| KeyError {
        key: e.key().map(str::to_string),
        message: e.to_string(),
    };
    let mut errors: Vec<KeyError> = h
        .errors
        .iter()
        .map(|(k, m)| KeyError {
            key: Some(k.clone()),
            message: m.clone(),
        })
        .collect();
    let scenario = Scenario::from_toml(base, "scenario", &h.overrides).map_err(blame);
    let scenario = match scenario {
        Ok(s) => Some(s),
        Err(e) => {
            errors.push(e);
            None
        }
    };
    if let Some(s) = &scenario {
        // validation built the scenario's own controller; the page runs these too
        for kind in &h.controllers {
            if let Err(e) = s.check_loop_located(*kind) {
                errors.push(blame(e));
            }
        }
        if s.samples() as f64 > hash::MAX_PAGE_SAMPLES {
            errors.push(KeyError {
                key: Some("duration".into()),
                message: format!(
                    "duration * sensor.rate = {} samples: the tuner runs at most {:e} per controller (use smcbench run for longer runs)",
                    s.samples(),
                    hash::MAX_PAGE_SAMPLES
                ),
            });
        }
        // the design set of eq. (14)-(16) for the scenario's D/(K·U): an inadmissible pair
        // is refused with the message of `smcbench design`
        if let Err(e) = smcbench_core::admissible(s.controller.beta1, s.controller.beta2, s.ratio())
        {
            errors.push(KeyError {
                key: Some("controller.beta2".into()),
                message: format!(
                    "(beta1, beta2) = ({}, {}) is not admissible for D/(K*U) = {}: {e}",
                    smcbench_analysis::fmt::compact(s.controller.beta1),
                    smcbench_analysis::fmt::compact(s.controller.beta2),
                    smcbench_analysis::fmt::compact(s.ratio())
                ),
            });
        }
    }
    match scenario {
        Some(s) if errors.is_empty() => Ok((s, h.controllers)),
        _ => Err(errors),
    }
}

/// Every scalar of a run summary as `(dotted name, JSON text)`: the text `run --json` prints
/// for it (the same serializer), for every key but the echoed scenario and the version.
pub fn metric_texts(summary: &smcbench_sim::RunSummary) -> Vec<(String, String)> {
    fn walk(prefix: &str, v: &Value, out: &mut Vec<(String, String)>) {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&key, x, out);
                }
            }
            Value::String(_) | Value::Array(_) => {}
            other => out.push((prefix.to_string(), other.to_string())),
        }
    }
    let mut out = Vec::new();
    if let Ok(Value::Object(mut m)) = serde_json::to_value(summary) {
        m.remove("scenario");
        walk("", &Value::Object(m), &mut out);
    }
    out
}

fn evaluate(base: &str, hash: &str) -> Result<Value, Vec<KeyError>> {
    let (scenario, controllers) = state(base, hash)?;
    let seed = scenario.seed;
    let fail = |e: String| {
        vec![KeyError {
            key: None,
            message: e,
        }]
    };
    let mut runs = Vec::new();
    let mut tsm: Option<Metrics> = None;
    let mut es: Option<Metrics> = None;
    for &kind in &controllers {
        let mut s = scenario.clone();
        s.set_controller(kind);
        let engine = Engine::new(&s, kind).map_err(|e| fail(e.to_string()))?;
        let mut trace = Trace::new(&s);
        let m = engine.run(seed, &mut trace);
        let summary = engine.summary(seed, &m);
        runs.push(json!({
            "controller": kind.name(),
            "values": metric_texts(&summary),
            "trace": trace,
        }));
        match kind {
            ControllerKind::Tsm => tsm = Some(m),
            ControllerKind::EsSosmc => es = Some(m),
            _ => {}
        }
    }
    // the findings compare TSM with ES-SOSMC: run whichever is not shown
    let metrics_of = |kind: ControllerKind| -> Result<Metrics, Vec<KeyError>> {
        let mut s = scenario.clone();
        s.set_controller(kind);
        let engine = Engine::new(&s, kind).map_err(|e| fail(e.to_string()))?;
        Ok(engine.run(seed, &mut ()))
    };
    let tsm = match tsm {
        Some(m) => m,
        None => metrics_of(ControllerKind::Tsm)?,
    };
    let es = match es {
        Some(m) => m,
        None => metrics_of(ControllerKind::EsSosmc)?,
    };
    let findings = evaluate_findings(&scenario, &tsm, &es);
    let design = design(&DesignRequest {
        scenario: Some(scenario.clone()),
        ..Default::default()
    });
    let hb = harmonic_balance_of(&scenario);
    let keys: Vec<(String, String)> = hash::SCENARIO_KEYS
        .iter()
        .map(|k| (k.to_string(), scenario.value_text(k)))
        .collect();
    Ok(json!({
        "ok": true,
        "seed": seed,
        "name": scenario.name,
        "controllers": controllers.iter().map(|k| k.name()).collect::<Vec<_>>(),
        "runs": runs,
        "simulated_chatter": {
            "omega": es.chatter_freq,
            "amplitude": es.chatter_amp,
            "at_edge": es.chatter_at_edge,
            "on_fraction": es.on_fraction,
        },
        "metric_defs": smcbench_sim::METRICS
            .iter()
            .map(|m| json!({ "name": m.name, "unit": m.unit, "meaning": m.meaning, "table": m.table }))
            .collect::<Vec<_>>(),
        "findings": findings,
        "design": match &design {
            Ok(d) => serde_json::to_value(d).unwrap_or(Value::Null),
            Err(_) => Value::Null,
        },
        "design_error": design.err().map(|e| e.to_string()),
        "hb": hb.as_ref().ok(),
        "hb_error": hb.err().map(|e| e.to_string()),
        "keys": keys,
        "toml": scenario_toml(&scenario),
    }))
}

/// The scenario as the TOML "download scenario" gives: `smcbench compare --scenario` on it
/// reproduces the page's runs (every key, the seed included).
pub fn scenario_toml(s: &ValidScenario) -> String {
    format!(
        "# written by the smcbench tuner: smcbench compare --scenario <this file> reproduces its numbers\n{}",
        s.to_toml()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(hash: &str) -> Value {
        serde_json::from_str(&tune(smcbench_sim::DEFAULT_SCENARIO, hash)).unwrap()
    }

    #[test]
    fn metric_texts_equal_the_run_json() {
        let out = run("seed=7&controller.beta2=0.3&sensor.noise_std=0");
        assert_eq!(out["ok"], true, "{out}");
        let mut s = Scenario::from_toml(
            smcbench_sim::DEFAULT_SCENARIO,
            "default scenario",
            &["controller.beta2=0.3".into(), "sensor.noise_std=0".into()],
        )
        .unwrap();
        s.set_seed(7);
        s.set_controller(ControllerKind::EsSosmc);
        let summary = Engine::new(&s, ControllerKind::EsSosmc)
            .unwrap()
            .summarize(7, &mut ());
        let cli: Value =
            serde_json::from_str(&serde_json::to_string_pretty(&summary).unwrap()).unwrap();
        let page = out["runs"][1]["values"].as_array().unwrap();
        assert!(page.len() > 25);
        for pair in page {
            let (k, text) = (pair[0].as_str().unwrap(), pair[1].as_str().unwrap());
            let mut v = &cli;
            for part in k.split('.') {
                v = &v[part];
            }
            assert_eq!(&v.to_string(), text, "{k}");
        }
    }

    #[test]
    fn invalid_input_names_the_key_with_the_cli_message() {
        let out = run("controller.beta2=0.9");
        assert_eq!(out["ok"], false);
        assert_eq!(out["errors"][0]["key"], "controller.beta2");
        assert_eq!(
            out["errors"][0]["message"],
            "--set: controller.beta2 = 0.9 is out of range: allowed (-1, beta1]"
        );
        let out = run("plant.mass=-1");
        assert_eq!(out["errors"][0]["key"], "plant.mass");
        let out = run("controller.beta1=0.5&controller.beta2=0.1");
        assert_eq!(out["ok"], false);
        assert!(out["errors"][0]["message"]
            .as_str()
            .unwrap()
            .contains("eq. (14)"));
        let out = run("controllers=tsm,nope");
        assert_eq!(out["errors"][0]["key"], "controllers");
    }

    #[test]
    fn the_key_blamed_is_typed_not_found_in_the_text() {
        // the message names duration, the page set sensor.rate: the key is the rate
        let out = run("sensor.rate=1e300");
        assert_eq!(out["errors"][0]["key"], "sensor.rate", "{out}");
        let out = run("controller.beta1=0");
        assert_eq!(out["errors"][0]["key"], "controller.beta1", "{out}");
        // a controller the page shows is checked, and its key set blamed
        let out = run("controllers=twisting&controller.r2=1");
        assert_eq!(out["errors"][0]["key"], "controller.r2", "{out}");
        // numbers in messages are compact: D/U = 3.049e10, not 30487804878.04878
        let out = run("controller.amplitude=1e-11");
        let text = out["errors"].to_string();
        assert!(text.contains("D/U = 3.049e10"), "{text}");
        assert!(!text.contains("30487804878"), "{text}");
    }

    #[test]
    fn nothing_panics_on_odd_states() {
        for h in [
            "",
            "&&&",
            "=",
            "=1",
            "a",
            "%",
            "%zz",
            "seed=-1",
            "seed=1e400",
            "duration=1e300",
            "controller.kind=pd",
            "controllers=",
            "controllers=pd,smc1,twisting",
            "x.y.z=1",
            "plant.lag=0",
            "sensor.rate=nan",
            "name=%22a%22",
            "controller.beta1=",
        ] {
            let out = run(h);
            assert!(out["ok"].is_boolean(), "{h}");
        }
    }
}
