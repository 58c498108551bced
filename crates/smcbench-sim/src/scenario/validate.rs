//! Validation: every value finite and in its range ([`Scenario::validate`]), the loop of a
//! controller built so that the core's checks run ([`Scenario::check_loop`]), and an error
//! located by where the values came from ([`Scenario::validate_and_locate`]).

use super::{
    compact, ControllerKind, Precision, Provenance, Scenario, ScenarioError, ValidScenario,
    MAX_SAMPLES,
};

impl Scenario {
    /// Validates (as [`Scenario::validate`]) and locates an error by where the values came
    /// from: the key the user set is blamed, by its `--set` (or `--param`, …) or its line in
    /// the file. The CLI, the Python binding and the tuner all validate through here. The
    /// result keeps `p`, so that a loop built later for another controller
    /// ([`crate::Engine::new`]) is blamed the same way.
    pub fn validate_and_locate(&self, p: &Provenance) -> Result<ValidScenario, ScenarioError> {
        match self.validate() {
            Ok(mut v) => {
                v.1 = std::sync::Arc::new(p.clone());
                Ok(v)
            }
            Err(e) => Err(e.locate(p, self)),
        }
    }

    /// Checks every value: finite first, then range. Core objects are built too, so their
    /// checks run here and the engine can never meet an invalid value.
    pub fn validate(&self) -> Result<ValidScenario, ScenarioError> {
        fn num(key: &str, v: f64, allowed: &str, ok: bool) -> Result<(), ScenarioError> {
            num_in(key, v, allowed.to_string(), ok)
        }
        fn num_in(key: &str, v: f64, allowed: String, ok: bool) -> Result<(), ScenarioError> {
            num_rel(key, v, allowed, &[], ok)
        }
        // a range that depends on the keys `peers`
        fn num_rel(
            key: &str,
            v: f64,
            allowed: String,
            peers: &[&str],
            ok: bool,
        ) -> Result<(), ScenarioError> {
            if !v.is_finite() {
                return Err(ScenarioError::invalid(key, compact(v), "a finite number"));
            }
            if !ok {
                return Err(ScenarioError::invalid_relative(
                    key,
                    compact(v),
                    allowed,
                    peers,
                ));
            }
            Ok(())
        }
        // an optional key (a peer's gain): its own range whatever controller runs; the rules
        // that relate it to other keys are checked when its controller is built
        fn opt(
            key: &str,
            v: Option<f64>,
            allowed: &str,
            ok: fn(f64) -> bool,
        ) -> Result<(), ScenarioError> {
            match v {
                Some(x) => num(key, x, allowed, ok(x)),
                None => Ok(()),
            }
        }
        let s = self;
        num("duration", s.duration, "(0, inf)", s.duration > 0.0)?;
        num("reference", s.reference, "any finite number", true)?;
        let p = &s.plant;
        num("plant.mass", p.mass, "(0, inf)", p.mass > 0.0)?;
        num("plant.gain", p.gain, "(0, inf)", p.gain > 0.0)?;
        num("plant.gravity", p.gravity, "any finite number", true)?;
        num("plant.lag", p.lag, "[0, inf)", p.lag >= 0.0)?;
        num(
            "plant.gravity_compensation",
            p.gravity_compensation,
            "any finite number",
            true,
        )?;
        num("plant.x0", p.x0, "any finite number", true)?;
        num("plant.v0", p.v0, "any finite number", true)?;
        crate::plants::check_sections(s)?;
        let rate = s.sensor.rate;
        num("sensor.rate", rate, "(0, inf)", rate > 0.0)?;
        let d = &s.disturbance;
        num(
            "disturbance.coulomb",
            d.coulomb,
            "[0, inf)",
            d.coulomb >= 0.0,
        )?;
        num(
            "disturbance.coulomb_velocity",
            d.coulomb_velocity,
            "(0, inf)",
            d.coulomb_velocity > 0.0,
        )?;
        num(
            "disturbance.viscous",
            d.viscous,
            "[0, inf)",
            d.viscous >= 0.0,
        )?;
        num(
            "disturbance.cogging",
            d.cogging,
            "[0, inf)",
            d.cogging >= 0.0,
        )?;
        num(
            "disturbance.cogging_period",
            d.cogging_period,
            "(0, inf)",
            d.cogging_period > 0.0,
        )?;
        num(
            "disturbance.gain_ripple",
            d.gain_ripple,
            "[0, 1)",
            (0.0..1.0).contains(&d.gain_ripple),
        )?;
        num(
            "disturbance.gain_ripple_period",
            d.gain_ripple_period,
            "(0, inf)",
            d.gain_ripple_period > 0.0,
        )?;
        num(
            "disturbance.constant",
            d.constant,
            "any finite number",
            true,
        )?;
        num("disturbance.random", d.random, "[0, inf)", d.random >= 0.0)?;
        let half_rate = format!("(0, sensor.rate/2) = (0, {})", compact(rate / 2.0));
        num_rel(
            "disturbance.random_bandwidth",
            d.random_bandwidth,
            half_rate.clone(),
            &["sensor.rate"],
            d.random_bandwidth > 0.0 && d.random_bandwidth < rate / 2.0,
        )?;
        num("disturbance.bound", d.bound, "(0, inf)", d.bound > 0.0)?;
        let se = &s.sensor;
        num(
            "sensor.noise_std",
            se.noise_std,
            "[0, inf)",
            se.noise_std >= 0.0,
        )?;
        num(
            "sensor.quantization",
            se.quantization,
            "[0, inf)",
            se.quantization >= 0.0,
        )?;
        if se.delay > 10_000 {
            return Err(ScenarioError::invalid(
                "sensor.delay",
                se.delay,
                "0 ..= 10000 samples",
            ));
        }
        num_rel(
            "estimator.cutoff",
            s.estimator.cutoff,
            half_rate,
            &["sensor.rate"],
            s.estimator.cutoff > 0.0 && s.estimator.cutoff < rate / 2.0,
        )?;
        num(
            "surface.alpha",
            s.surface.alpha,
            "(0, inf)",
            s.surface.alpha > 0.0,
        )?;
        num(
            "surface.slope",
            s.surface.slope,
            "[0, inf)",
            s.surface.slope >= 0.0,
        )?;
        let c = &s.controller;
        num(
            "controller.hysteresis",
            c.hysteresis,
            "[0, inf)",
            c.hysteresis >= 0.0,
        )?;
        num_rel(
            "controller.stall_time",
            c.stall_time,
            format!("[1/sensor.rate, 1e3] s = [{}, 1000] s", compact(1.0 / rate)),
            &["sensor.rate"],
            c.stall_time * rate >= 0.5 && c.stall_time <= 1e3,
        )?;
        num(
            "controller.stall_band",
            c.stall_band,
            "[0, inf)",
            c.stall_band >= 0.0,
        )?;
        num(
            "controller.noise_gain",
            c.noise_gain,
            "[0, inf)",
            c.noise_gain >= 0.0,
        )?;
        let m = &s.metrics;
        num("metrics.band", m.band, "(0, inf)", m.band > 0.0)?;
        num_rel(
            "metrics.steady_from",
            m.steady_from,
            format!("[0, duration) = [0, {})", compact(s.duration)),
            &["duration"],
            m.steady_from >= 0.0 && m.steady_from < s.duration,
        )?;
        num_rel(
            "metrics.chatter_min_freq",
            m.chatter_min_freq,
            format!("[0, sensor.rate/2) = [0, {})", compact(rate / 2.0)),
            &["sensor.rate"],
            m.chatter_min_freq >= 0.0 && m.chatter_min_freq < rate / 2.0,
        )?;
        if s.step_size() == 0.0 {
            return Err(ScenarioError::invalid_relative(
                "reference",
                compact(s.reference),
                "a value different from plant.x0 (the settling band is a fraction of the step)",
                &["plant.x0"],
            ));
        }
        if !(1..=1024).contains(&s.integrator.substeps) {
            return Err(ScenarioError::invalid(
                "integrator.substeps",
                s.integrator.substeps,
                "1 ..= 1024",
            ));
        }
        let n = s.duration * rate;
        if n.round() < 1.0 {
            return Err(ScenarioError::invalid_relative(
                "duration",
                compact(s.duration),
                format!(
                    "at least one sample period 1/rate = {} s",
                    compact(1.0 / rate)
                ),
                &["sensor.rate"],
            ));
        }
        if n > MAX_SAMPLES {
            return Err(ScenarioError::invalid_relative(
                "duration",
                compact(s.duration),
                format!(
                    "at most {MAX_SAMPLES:e} samples, i.e. duration <= {} s at rate {} Hz",
                    compact(MAX_SAMPLES / rate),
                    compact(rate)
                ),
                &["sensor.rate"],
            ));
        }
        // each controller's own keys in their own ranges whatever controller runs (the
        // rules that relate them to other keys are checked when their controller is built)
        num(
            "controller.beta",
            c.beta,
            "[0, 1)",
            (0.0..1.0).contains(&c.beta),
        )?;
        num("controller.gamma", c.gamma, "[1, inf)", c.gamma >= 1.0)?;
        num(
            "controller.beta1",
            c.beta1,
            "[0, 1)",
            (0.0..1.0).contains(&c.beta1),
        )?;
        num(
            "controller.beta2",
            c.beta2,
            "(-1, beta1]",
            c.beta2 > -1.0 && c.beta2 < 1.0,
        )?;
        let pos = |v: f64| v > 0.0;
        let nonneg = |v: f64| v >= 0.0;
        opt("controller.r1", c.r1, "(0, inf)", pos)?;
        opt("controller.r2", c.r2, "(0, inf)", pos)?;
        opt("controller.k1", c.k1, "(0, inf)", pos)?;
        opt("controller.k2", c.k2, "(0, inf)", pos)?;
        opt("controller.slope", c.slope, "[0, inf)", nonneg)?;
        opt("controller.kp", c.kp, "[0, inf)", nonneg)?;
        opt("controller.kd", c.kd, "[0, inf)", nonneg)?;
        opt("controller.ki", c.ki, "[0, inf)", nonneg)?;
        // Build the controller that runs, so that its checks run now (a loop for another
        // controller is checked, and its error located the same way, by `Engine::new`).
        s.check_loop(s.controller.kind)?;
        let mut valid = s.clone();
        crate::plants::fill_sections(&mut valid);
        Ok(ValidScenario(
            valid,
            std::sync::Arc::new(Provenance::new("scenario")),
        ))
    }

    /// Builds the loop of `kind` (in the scenario's precision) so that the core's checks run;
    /// an error is named by its key (not yet located).
    pub fn check_loop(&self, kind: ControllerKind) -> Result<(), ScenarioError> {
        let parts = self.parts();
        if let Err(e) = kind.control_loop(parts) {
            return Err(ScenarioError::from_source(parts.param_source(kind, &e), e));
        }
        // in single precision every parameter must also survive the rounding to f32
        if self.controller.precision == Precision::F32 {
            if let Err(e) = kind.control_loop_f32(parts) {
                return Err(ScenarioError::from_source(parts.param_source(kind, &e), e));
            }
        }
        Ok(())
    }
}
