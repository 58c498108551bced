//! The page state in the URL hash: `key=value` pairs joined by `&`, the keys those of
//! `--set` (and `seed`), plus `controllers=tsm,es-sosmc` for the controllers shown.

use smcbench_sim::ControllerKind;

use crate::{CONTROLLERS_KEY, DEFAULT_CONTROLLERS};

/// The scenario keys the page has a field for (their current values come back with every
/// answer, so that the fields show what the scenario holds).
pub const SCENARIO_KEYS: &[&str] = &[
    "seed",
    "duration",
    "reference",
    "plant.kind",
    "plant.mass",
    "plant.gain",
    "plant.gravity",
    "plant.gravity_compensation",
    "plant.lag",
    "dc_motor.inertia",
    "dc_motor.torque_constant",
    "dc_motor.back_emf",
    "dc_motor.resistance",
    "dc_motor.inductance",
    "dc_motor.feedforward",
    "pendulum.inertia",
    "pendulum.mass",
    "pendulum.length",
    "pendulum.gravity",
    "pendulum.gain",
    "pendulum.lag",
    "pendulum.feedforward",
    "disturbance.coulomb",
    "disturbance.viscous",
    "disturbance.cogging",
    "disturbance.gain_ripple",
    "disturbance.constant",
    "disturbance.random",
    "disturbance.bound",
    "sensor.rate",
    "sensor.noise_std",
    "sensor.quantization",
    "sensor.delay",
    "estimator.cutoff",
    "surface.kind",
    "surface.alpha",
    "controller.precision",
    "controller.amplitude",
    "controller.beta",
    "controller.beta1",
    "controller.beta2",
    "controller.gamma",
    "controller.detector",
    "controller.hysteresis",
    "controller.init_phase",
];

/// The most samples (duration × rate) the page runs per controller: a run stays well under
/// a second; longer runs are for the CLI.
pub const MAX_PAGE_SAMPLES: f64 = 2e6;

/// A parsed hash.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HashState {
    /// The `--set` arguments (`section.key=value`), in order.
    pub overrides: Vec<String>,
    /// The controllers shown.
    pub controllers: Vec<ControllerKind>,
    /// Keys that could not be read, with why.
    pub errors: Vec<(String, String)>,
}

/// Decodes `%XX` escapes (invalid ones are kept as they are).
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%' && i + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Parses a hash (with or without the leading `#`).
pub fn parse_hash(hash: &str) -> HashState {
    let mut st = HashState {
        controllers: DEFAULT_CONTROLLERS.to_vec(),
        ..Default::default()
    };
    let hash = hash.strip_prefix('#').unwrap_or(hash);
    for part in hash.split('&').filter(|p| !p.trim().is_empty()) {
        let part = percent_decode(part);
        let Some((key, value)) = part.split_once('=') else {
            st.errors.push((
                part.clone(),
                format!("--set {part}: expected section.key=value"),
            ));
            continue;
        };
        if key.trim() == CONTROLLERS_KEY {
            let mut list = Vec::new();
            for name in value.split(',').map(str::trim).filter(|n| !n.is_empty()) {
                match ControllerKind::parse(name) {
                    Some(k) if !list.contains(&k) => list.push(k),
                    Some(_) => {}
                    None => st.errors.push((
                        CONTROLLERS_KEY.into(),
                        format!(
                            "controllers: unknown controller `{name}`: allowed {}",
                            ControllerKind::ALL
                                .iter()
                                .map(|k| k.name())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )),
                }
            }
            if list.is_empty() {
                st.errors.push((
                    CONTROLLERS_KEY.into(),
                    "controllers: choose at least one controller".into(),
                ));
            }
            st.controllers = list;
        } else {
            st.overrides.push(part.clone());
        }
    }
    st
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_splits_into_overrides_and_controllers() {
        let h = parse_hash("#controllers=es-sosmc,pd&controller.beta2=0.3&seed=7&name=%22a%20b%22");
        assert_eq!(
            h.controllers,
            vec![ControllerKind::EsSosmc, ControllerKind::Pd]
        );
        assert_eq!(
            h.overrides,
            vec!["controller.beta2=0.3", "seed=7", "name=\"a b\""]
        );
        assert!(h.errors.is_empty());
        assert_eq!(percent_decode("%zz%4"), "%zz%4");
        assert_eq!(percent_decode("1e%2B5"), "1e+5");
    }
}
