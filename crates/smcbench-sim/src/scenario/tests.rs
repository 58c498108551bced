use super::*;

fn with(overrides: &[&str]) -> Result<Scenario, ScenarioError> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml(DEFAULT_SCENARIO, "default.toml", &o).map(ValidScenario::into_inner)
}

#[test]
fn default_is_the_paper_experiment() {
    let s = Scenario::paper_default();
    assert_eq!(s.duration, 1.0);
    assert_eq!(s.reference, 0.015);
    assert_eq!(s.plant.mass, 0.538);
    assert_eq!(s.plant.gain, 3.28);
    assert_eq!(s.plant.gravity, 5.27);
    assert_eq!(s.plant.lag, 0.0012);
    assert_eq!(s.plant.gravity_compensation, 1.61);
    assert_eq!(s.sensor.rate, 10_000.0);
    assert_eq!(s.sensor.noise_std, 4.58e-5);
    assert_eq!(s.estimator.cutoff, 1000.0);
    assert_eq!(s.surface.alpha, 1.2);
    assert_eq!(s.controller.amplitude, 0.8);
    assert_eq!((s.controller.beta1, s.controller.beta2), (0.85, 0.1));
    assert_eq!(s.disturbance.bound, 1.0);
    assert_eq!(s.samples(), 10_000);
    assert!((s.ratio() - 1.0 / 2.624).abs() < 1e-15);
}

/// The core's `paper` constants (the C ABI's paper parameters, the chatter gain) are the
/// embedded default scenario's values, and the laws' defaults are its controller's.
#[test]
fn the_paper_constants_are_the_default_scenario() {
    use smcbench_core::paper;
    let s = Scenario::paper_default();
    assert_eq!(s.plant.mass, paper::MASS);
    assert_eq!(s.plant.gain, paper::GAIN);
    assert_eq!(s.plant.lag, paper::LAG);
    assert_eq!(s.plant.gravity, paper::GRAVITY);
    assert_eq!(s.plant.gravity_compensation, paper::GRAVITY_COMPENSATION);
    assert_eq!(s.disturbance.bound, paper::DISTURBANCE_BOUND);
    assert_eq!(s.reference - s.plant.x0, paper::STEP);
    assert_eq!(s.surface.alpha, paper::ALPHA);
    assert_eq!(s.surface.slope, paper::LINEAR_SLOPE);
    assert_eq!(s.sensor.rate, paper::RATE);
    assert_eq!(s.sensor.noise_std, paper::NOISE_STD);
    assert_eq!(paper::CHATTER_GAIN, s.plant.gain / s.plant.mass);
    let es = smcbench_core::EsSosmcParams::default();
    assert_eq!(
        (
            s.controller.amplitude,
            s.controller.beta1,
            s.controller.beta2
        ),
        (es.amplitude, es.beta1, es.beta2)
    );
}

#[test]
fn serialized_scenario_loads_back_identical() {
    let s = Scenario::paper_default();
    let back = Scenario::from_toml(&s.to_toml(), "roundtrip", &[]).unwrap();
    assert_eq!(s, back.into_inner());
}

#[test]
fn precision_is_serialized_only_when_it_is_not_f64() {
    // default runs keep their summary.json byte for byte: no precision key
    let s = Scenario::paper_default();
    assert_eq!(s.controller.precision, Precision::F64);
    let json = serde_json::to_string(&s).unwrap();
    assert!(!json.contains("precision"), "{json}");
    assert!(!s.to_toml().contains("precision"));
    // f32 is written and loads back from TOML and from a summary's JSON
    let f = Scenario::from_toml("", "t", &["controller.precision=\"f32\"".into()]).unwrap();
    assert_eq!(f.controller.precision, Precision::F32);
    let json = serde_json::to_string(&*f).unwrap();
    assert!(json.contains(r#""precision":"f32""#), "{json}");
    let back = Scenario::from_json(&json, "j", &[]).unwrap();
    assert_eq!(back, f);
    let back = Scenario::from_toml(&f.to_toml(), "t", &[]).unwrap();
    assert_eq!(back, f);
    assert!(s.has_key(&["controller".into(), "precision".into()]));
}

#[test]
fn precision_accepts_only_f64_and_f32() {
    for bad in ["f16", "double", "F32", "32"] {
        let e =
            Scenario::from_toml("", "t", &[format!("controller.precision=\"{bad}\"")]).unwrap_err();
        assert!(e.to_string().contains("controller.precision"), "{e}");
    }
    for kind in ControllerKind::ALL {
        assert!(kind.keys().contains(&"precision"), "{kind:?}");
    }
}

#[test]
fn precision_f32_rejects_a_parameter_that_rounds_out_of_range() {
    // beta1 = 1 - 1e-9 is valid in f64 but rounds to 1.0 in f32
    let ok = Scenario::from_toml("", "t", &["controller.beta1=0.999999999".into()]);
    assert!(ok.is_ok());
    let e = Scenario::from_toml(
        "",
        "t",
        &[
            "controller.beta1=0.999999999".into(),
            "controller.precision=\"f32\"".into(),
        ],
    )
    .unwrap_err();
    assert!(e.to_string().contains("controller.beta1"), "{e}");
}

#[test]
fn overrides_apply_to_any_key() {
    let s = with(&[
        "controller.beta1=0.9",
        "seed=7",
        "controller.detector=hysteresis",
        "controller.kind=\"tsm\"",
    ])
    .unwrap();
    assert_eq!(s.controller.beta1, 0.9);
    assert_eq!(s.seed, 7);
    assert_eq!(s.controller.detector, DetectorName::Hysteresis);
    assert_eq!(s.controller.kind, ControllerKind::Tsm);
}

#[test]
fn out_of_range_value_names_key_value_range_and_line() {
    let text = DEFAULT_SCENARIO.replace("beta1 = 0.85 ", "beta1 = 1.5 ");
    let e = Scenario::from_toml(&text, "f.toml", &[]).unwrap_err();
    let line = DEFAULT_SCENARIO
        .lines()
        .position(|l| l.starts_with("beta1"))
        .unwrap()
        + 1;
    assert_eq!(
        e,
        ScenarioError::Invalid {
            origin: "f.toml".into(),
            line: Some(line),
            key: "controller.beta1".into(),
            value: "1.5".into(),
            allowed: "[0, 1)".into(),
            related: None,
        }
    );
    assert_eq!(
        e.to_string(),
        format!("f.toml line {line}: controller.beta1 = 1.5 is out of range: allowed [0, 1)")
    );
}

#[test]
fn unknown_key_is_an_error_with_its_line() {
    let text = DEFAULT_SCENARIO.replace("[sensor]\n", "[sensor]\nnoise_sdt = 1.0\n");
    let e = Scenario::from_toml(&text, "f.toml", &[]).unwrap_err();
    let line = text
        .lines()
        .position(|l| l.starts_with("noise_sdt"))
        .unwrap()
        + 1;
    match e {
        ScenarioError::Parse {
            line: l, message, ..
        } => {
            assert_eq!(l, Some(line));
            assert!(message.contains("noise_sdt"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    let e = with(&["sensor.noise_sdt=1"]).unwrap_err();
    assert!(e.to_string().contains("noise_sdt"), "{e}");
}

#[test]
fn malformed_toml_reports_its_line() {
    let e = Scenario::from_toml("name = \"x\"\nduration = = 1\n", "bad.toml", &[]).unwrap_err();
    match e {
        ScenarioError::Parse { line, .. } => assert_eq!(line, Some(2)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn each_bad_value_is_caught() {
    let cases: &[(&str, &str)] = &[
        ("controller.beta1=1.5", "controller.beta1"),
        ("controller.beta2=0.9", "controller.beta2"),
        ("plant.mass=-0.5", "plant.mass"),
        ("sensor.rate=0", "sensor.rate"),
        ("sensor.rate=-10", "sensor.rate"),
        ("estimator.cutoff=5000", "estimator.cutoff"),
        ("duration=0", "duration"),
        ("duration=-1", "duration"),
        ("duration=1e12", "duration"),
        ("duration=nan", "duration"),
        ("plant.lag=-1", "plant.lag"),
        ("surface.alpha=0", "surface.alpha"),
        ("controller.amplitude=inf", "controller.amplitude"),
        ("controller.gamma=0.5", "controller.gamma"),
        ("controller.hysteresis=-1", "controller.hysteresis"),
        ("metrics.steady_from=2", "metrics.steady_from"),
        ("metrics.band=0", "metrics.band"),
        ("disturbance.gain_ripple=1", "disturbance.gain_ripple"),
        (
            "disturbance.coulomb_velocity=0",
            "disturbance.coulomb_velocity",
        ),
        ("sensor.noise_std=-1", "sensor.noise_std"),
        ("integrator.substeps=0", "integrator.substeps"),
        ("reference=0", "reference"),
        ("surface.slope=-1", "surface.slope"),
        ("metrics.chatter_min_freq=-1", "metrics.chatter_min_freq"),
        ("controller.stall_time=0", "controller.stall_time"),
        ("controller.stall_band=-1", "controller.stall_band"),
        ("controller.noise_gain=nan", "controller.noise_gain"),
        ("controller.r1=-1", "controller.r1"),
        ("controller.r2=0", "controller.r2"),
        ("controller.k1=nan", "controller.k1"),
        ("controller.k2=-2", "controller.k2"),
        ("controller.slope=-0.1", "controller.slope"),
        ("controller.kp=inf", "controller.kp"),
        ("controller.kd=-1", "controller.kd"),
        ("controller.ki=-1", "controller.ki"),
    ];
    for (arg, key) in cases {
        match with(&[arg]) {
            Err(ScenarioError::Invalid { key: k, origin, .. }) => {
                assert_eq!(&k, key, "{arg}");
                assert_eq!(origin, "--set");
            }
            other => panic!("{arg}: {other:?}"),
        }
    }
}

#[test]
fn nan_in_a_file_is_rejected() {
    let text = DEFAULT_SCENARIO.replace("mass = 0.538", "mass = nan");
    let e = Scenario::from_toml(&text, "f.toml", &[]).unwrap_err();
    assert!(
        matches!(e, ScenarioError::Invalid { ref key, ref allowed, .. } if key == "plant.mass" && allowed == "a finite number"),
        "{e:?}"
    );
}

#[test]
fn bad_override_syntax() {
    assert!(matches!(
        with(&["nokey"]),
        Err(ScenarioError::Override { .. })
    ));
    assert!(matches!(
        with(&["a.b.c=1"]),
        Err(ScenarioError::Override { .. })
    ));
    assert!(matches!(
        with(&["name.x=1"]),
        Err(ScenarioError::Override { .. })
    ));
    assert!(matches!(
        with(&["sensor.delay=-1"]),
        Err(ScenarioError::Parse { .. })
    ));
}

#[test]
fn with_values_sets_and_validates() {
    let s = Scenario::paper_default();
    let v = |k: &str, x: toml::Value| (k.split('.').map(String::from).collect::<Vec<_>>(), x);
    let t = s
        .with_values(
            &[
                v("controller.beta1", toml::Value::Float(0.9)),
                v("seed", toml::Value::Integer(4)),
            ],
            "--param",
        )
        .unwrap();
    assert_eq!((t.controller.beta1, t.seed), (0.9, 4));
    let e = s
        .with_values(&[v("controller.beta1", toml::Value::Float(1.5))], "--param")
        .unwrap_err();
    assert!(
        matches!(e, ScenarioError::Invalid { ref key, ref origin, .. } if key == "controller.beta1" && origin == "--param"),
        "{e:?}"
    );
    assert!(s
        .with_values(&[v("controller.nope", toml::Value::Float(1.0))], "--param")
        .is_err());
    assert!(s
        .with_values(&[v("nosection.x", toml::Value::Float(1.0))], "--param")
        .is_err());
}

#[test]
fn set_checks_keys_and_types_now_and_ranges_at_validation() {
    let mut s = Scenario::paper_default();
    assert_eq!(s.set("controller.beta1=0.9").unwrap(), "controller.beta1");
    assert_eq!(s.controller.beta1, 0.9);
    // out of range is accepted by set (it may depend on keys set next) and refused later
    s.set("duration=0.5").unwrap();
    assert!(s.validate().is_err());
    s.set("metrics.steady_from=0.25").unwrap();
    s.validate().unwrap();
    let before = s.clone();
    for bad in ["controller.nope=1", "duration=abc", "controller=1", "x"] {
        let e = s.set(bad).unwrap_err().to_string();
        assert!(e.starts_with("--set"), "{bad}: {e}");
        assert_eq!(s, before, "{bad} left the scenario unchanged");
    }
}

#[test]
fn seed_above_i64_max_round_trips_through_toml_and_json() {
    for seed in [0, 1, i64::MAX as u64, i64::MAX as u64 + 1, u64::MAX] {
        let mut s = Scenario::paper_default();
        s.seed = seed;
        let toml = s.to_toml();
        assert_eq!(
            Scenario::from_toml(&toml, "t", &[]).unwrap().into_inner(),
            s
        );
        let annotated = s.to_annotated_toml();
        assert_eq!(
            Scenario::from_toml(&annotated, "a", &[])
                .unwrap()
                .into_inner(),
            s
        );
        let json = serde_json::to_string(&s).unwrap();
        assert_eq!(
            Scenario::from_json(&json, "j", &[]).unwrap().into_inner(),
            s
        );
        // an integer while TOML can hold one (the golden files keep `"seed": 1`)
        assert_eq!(
            json.contains(&format!("\"seed\":{seed},")),
            seed <= i64::MAX as u64,
            "{json}"
        );
    }
    let s = with(&["seed=\"18446744073709551615\""]).unwrap();
    assert_eq!(s.seed, u64::MAX);
    for bad in [
        "seed=-1",
        "seed=1.0",
        "seed=\"-1\"",
        "seed=\"18446744073709551616\"",
    ] {
        let e = with(&[bad]).unwrap_err().to_string();
        assert!(e.contains("seed"), "{bad}: {e}");
    }
}

#[test]
fn derived_gain_error_names_the_rule_and_blames_the_key_set() {
    let e = with(&["controller.kind=super-twisting", "controller.slope=0"]).unwrap_err();
    let ScenarioError::Derived(d) = &e else {
        panic!("{e:?}");
    };
    assert_eq!(d.key, "controller.k1");
    assert_eq!(d.origin, "--set");
    assert_eq!(d.blame, Some(("controller.slope".into(), "0".into())));
    assert!(d.from.iter().any(|k| k == "plant.mass"), "{d:?}");
    // unlocated, it still lists every input of the rule
    let mut s = Scenario::paper_default();
    s.plant.mass = 5e-324;
    let e = s.validate().unwrap_err().to_string();
    assert!(e.contains("delta") && e.contains("plant.mass"), "{e}");
    // a gain that is set is itself to blame
    let e = with(&[
        "controller.kind=super-twisting",
        "controller.slope=0",
        "controller.k1=1",
    ])
    .unwrap_err();
    assert!(
        matches!(&e, ScenarioError::Derived(d) if d.key == "controller.k2"),
        "{e:?}"
    );
    let e = with(&["controller.r2=0"]).unwrap_err();
    assert!(
        matches!(&e, ScenarioError::Invalid { key, origin, .. } if key == "controller.r2" && origin == "--set"),
        "{e:?}"
    );
}

#[test]
fn numbers_in_errors_are_compact() {
    let e = with(&["plant.mass=-1e300"]).unwrap_err().to_string();
    assert!(e.contains("plant.mass = -1e300 is out"), "{e}");
    let e = with(&["duration=1e300"]).unwrap_err().to_string();
    assert!(e.contains("duration = 1e300 ") && e.len() < 160, "{e}");
    assert_eq!(compact(1.0 / 3.0), "0.3333");
    assert_eq!(compact(0.85), "0.85");
    assert_eq!(compact(124.0 * 1e-4), "0.0124");
    assert_eq!(compact(std::f64::consts::PI * 1e15), "3.142e15");
    assert_eq!(compact(-1.0 / 3.0 * 1e-200), "-3.333e-201");
}

#[test]
fn a_range_relative_to_a_set_key_blames_the_set() {
    let e = with(&["duration=0.1"]).unwrap_err();
    assert!(
        matches!(&e, ScenarioError::Invalid { key, origin, line: None, .. } if key == "metrics.steady_from" && origin == "--set"),
        "{e:?}"
    );
    assert!(e.to_string().contains("[0, duration) = [0, 0.1)"), "{e}");
}

/// The default scenario (origin `default scenario`, as the CLI loads it) with `--set`s.
fn cli(overrides: &[&str]) -> Result<ValidScenario, ScenarioError> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml(DEFAULT_SCENARIO, "default scenario", &o)
}

#[test]
fn a_twisting_key_set_is_blamed_and_does_not_block_another_controller() {
    // `--controller twisting --set controller.r2=1`: r2 is blamed, not the file's amplitude
    let mut v = cli(&["controller.r2=1"]).expect("es-sosmc does not read r2");
    assert!(crate::Engine::new(&v, ControllerKind::EsSosmc).is_ok());
    v.set_controller(ControllerKind::Twisting);
    let Err(e) = crate::Engine::new(&v, ControllerKind::Twisting) else {
        panic!("r2 = 1 > r1 = 2U/3 is refused");
    };
    assert_eq!(e.key(), Some("controller.r2"), "{e}");
    let m = e.to_string();
    assert!(
        m.starts_with("--set: controller.r2 = 1 makes the derived controller.r1 = 0.5333"),
        "{m}"
    );
    assert!(!m.contains("line"), "{m}");
    // the scenario's own kind is built at validation, with the same blame
    let e = cli(&["controller.kind=twisting", "controller.r2=1"]).unwrap_err();
    assert_eq!(e.key(), Some("controller.r2"), "{e}");
    // and a loop for every kind (what `config` prints) is refused the same way
    let e = cli(&["controller.r2=1"])
        .unwrap()
        .check_every_loop()
        .unwrap_err();
    assert_eq!(e.key(), Some("controller.r2"), "{e}");
}

#[test]
fn a_rate_set_is_blamed_for_the_sample_count_it_makes() {
    let e = cli(&["sensor.rate=1e300"]).unwrap_err();
    assert_eq!(e.key(), Some("sensor.rate"), "{e}");
    let m = e.to_string();
    assert!(
        m.starts_with("--set: sensor.rate = 1e300 makes duration = 1 out of range"),
        "{m}"
    );
    assert!(!m.contains("line 6"), "{m}");
}

#[test]
fn beta1_set_is_blamed_with_its_value_for_beta2() {
    let e = cli(&["controller.beta1=0"]).unwrap_err();
    assert_eq!(e.key(), Some("controller.beta1"), "{e}");
    assert_eq!(
        e.to_string(),
        "--set: controller.beta1 = 0 makes controller.beta2 = 0.1 out of range: allowed (-1, beta1]; change controller.beta1 or controller.beta2"
    );
    // both set: the one set last is blamed
    let e = cli(&["controller.beta2=0.5", "controller.beta1=0.3"]).unwrap_err();
    assert_eq!(e.key(), Some("controller.beta1"), "{e}");
    let e = cli(&["controller.beta1=0.3", "controller.beta2=0.5"]).unwrap_err();
    assert_eq!(e.key(), Some("controller.beta2"), "{e}");
    assert_eq!(
        e.to_string(),
        "--set: controller.beta2 = 0.5 is out of range: allowed (-1, beta1]"
    );
}

#[test]
fn a_duration_set_is_blamed_for_steady_from() {
    let e = cli(&["duration=0.0001"]).unwrap_err();
    assert_eq!(e.key(), Some("duration"), "{e}");
    assert!(
        e.to_string().starts_with(
            "--set: duration = 0.0001 makes metrics.steady_from = 0.6 out of range: allowed [0, duration) = [0, 0.0001)"
        ),
        "{e}"
    );
}

#[test]
fn a_value_that_underflows_is_refused_not_read_as_zero() {
    let e = cli(&["plant.mass=1e-400"]).unwrap_err();
    assert_eq!(e.key(), Some("plant.mass"));
    let m = e.to_string();
    assert!(
        m.contains("plant.mass = 1e-400") && m.contains("underflows"),
        "{m}"
    );
    // zero written as zero, and the smallest subnormal, are numbers
    assert!(cli(&["plant.v0=0e-400"]).is_ok());
    assert!(cli(&["plant.v0=5e-324"]).is_ok());
}

#[test]
fn parser_errors_name_the_key() {
    // a seed above i64::MAX written as a bare TOML integer
    let e = Scenario::from_toml("name = \"x\"\nseed = 18446744073709551615\n", "s.toml", &[])
        .unwrap_err();
    assert_eq!(e.key(), Some("seed"), "{e}");
    assert!(e.to_string().starts_with("s.toml line 2: seed: "), "{e}");
    // a JSON number that overflows f64, in a scenario and in a summary
    let e = Scenario::from_json("{\"plant\": {\"mass\": 1e999}}", "s.json", &[]).unwrap_err();
    assert_eq!(e.key(), Some("plant.mass"), "{e}");
    assert!(
        e.to_string().contains("plant.mass: number out of range"),
        "{e}"
    );
    let e = Scenario::from_json(
        "{\"version\": 1,\n \"scenario\": {\"name\": \"a,b\", \"duration\": -1e999}}",
        "s.json",
        &[],
    )
    .unwrap_err();
    assert_eq!(e.key(), Some("duration"), "{e}");
}

/// Every key of a scenario, the peers' optional gains included, as `section.key`.
fn every_key() -> Vec<String> {
    let s = Scenario::paper_default().with_every_key();
    let mut keys = Vec::new();
    for (k, v) in s.table().unwrap() {
        match v {
            toml::Value::Table(t) => keys.extend(t.keys().map(|k2| format!("{k}.{k2}"))),
            _ => keys.push(k),
        }
    }
    keys
}

#[test]
fn every_key_set_to_an_invalid_value_is_the_key_the_error_names() {
    let keys = every_key();
    assert!(keys.len() > 50, "{keys:?}");
    for key in &keys {
        // a value no key accepts: NaN for a number, an array for any other type
        let is_float = matches!(
            Scenario::paper_default().table().unwrap().get(key.split('.').next().unwrap()),
            Some(toml::Value::Table(t)) if matches!(t.get(key.split('.').nth(1).unwrap_or("")), Some(toml::Value::Float(_)))
        ) || ["duration", "reference"].contains(&key.as_str())
            || key.starts_with("controller.")
                && ["r1", "r2", "k1", "k2", "slope", "kp", "kd", "ki"]
                    .contains(&key.split('.').nth(1).unwrap());
        for bad in [if is_float { "nan" } else { "[1]" }, "-1e300", "1e300"] {
            let arg = format!("{key}={bad}");
            let Err(e) = cli(&[&arg]) else {
                assert_ne!(bad, "nan", "{arg} accepted");
                assert_ne!(bad, "[1]", "{arg} accepted");
                continue;
            };
            assert_eq!(e.key(), Some(key.as_str()), "{arg}: {e}");
            assert!(e.to_string().contains(key.as_str()), "{arg}: {e}");
        }
    }
}

#[test]
fn controller_kind_names_roundtrip() {
    for k in ControllerKind::ALL {
        assert_eq!(ControllerKind::parse(k.name()), Some(k));
    }
    assert_eq!(ControllerKind::parse("pid"), None);
}
