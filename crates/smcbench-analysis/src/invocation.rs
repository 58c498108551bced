//! What an artifact says was run, restored: the one loader every rerun goes through.
//!
//! Every file the tool writes records the scenario and everything else that changes its
//! numbers: a run summary its controller (`scenario.controller.kind`) and seed; a compare
//! summary its controllers, its seeds (`seed`, `seed+1`, …) and whether the robustness
//! variants ran; a sweep manifest its grid, seeds and shard. [`Invocation::load`] restores
//! all of it, or refuses in one line naming what it cannot restore (a custom controller, a
//! seed list that is not consecutive, robustness variants this version does not have).
//!
//! Precedence on the command line: a flag given explicitly (`--controllers`, `--seeds`,
//! `--no-robustness`/`--robustness`, `--seed`, `--set`) overrides what the artifact records;
//! what the artifact does not record takes the command's default.
//!
//! ```
//! use smcbench_analysis::compare::{compare, CompareOptions};
//! use smcbench_analysis::invocation::{Invocation, Recorded};
//! use smcbench_sim::{ControllerKind, Scenario};
//!
//! let s = Scenario::from_toml("duration = 0.3\n[metrics]\nsteady_from = 0.2", "s.toml", &[])?;
//! let controllers = [ControllerKind::Tsm.into(), ControllerKind::EsSosmc.into()];
//! let opts = CompareOptions { seeds: 2, robustness: false, traces: false, ..Default::default() };
//! let c = compare(&s, &controllers, &opts)?;
//! let json = serde_json::to_string(&c.summary).unwrap();
//! let inv = Invocation::from_json(&json, "summary.json", &[])?;
//! assert_eq!(inv.recorded, Recorded::CompareSummary);
//! assert_eq!(inv.seeds, Some(2));
//! assert_eq!(inv.robustness, Some(false));
//! assert_eq!(inv.controllers, Some(vec![ControllerKind::Tsm, ControllerKind::EsSosmc]));
//! # Ok::<(), smcbench_analysis::Error>(())
//! ```

use std::path::Path;

use serde::Deserialize;
use smcbench_sim::{ControllerKind, Scenario, ValidScenario};

use crate::compare::variants;
use crate::error::{Error, Result};
use crate::sweep::{Manifest, SweepDef};

/// The kind of file an invocation was restored from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Recorded {
    /// A scenario: TOML (`identified.toml`, the tuner's download, `config` output, a
    /// hand-written file) or a JSON scenario object (Python's `Scenario.to_dict`).
    Scenario,
    /// `run --out DIR`'s `summary.json` / `run --json`.
    RunSummary,
    /// `compare --out DIR`'s `summary.json` / `compare --json`.
    CompareSummary,
    /// A sweep's `manifest.json`.
    SweepManifest,
}

/// Every artifact the tool writes that can be loaded back to rerun it; [`Artifact::ALL`]
/// lists them and the round-trip tests match over it, so a new kind needs a test case.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Artifact {
    /// `smcbench run --out DIR`: `DIR/summary.json`.
    RunSummary,
    /// `smcbench compare --out DIR`: `DIR/summary.json`.
    CompareSummary,
    /// `smcbench sweep --out DIR`: `DIR/manifest.json`.
    SweepManifest,
    /// `smcbench identify --out DIR`: `DIR/identified.toml`.
    IdentifiedToml,
    /// The tuner page's "download scenario" TOML.
    TunerToml,
    /// Python's `Scenario.to_dict()` (the scenario as a JSON object).
    ScenarioDict,
}

impl Artifact {
    /// Every artifact kind.
    pub const ALL: [Artifact; 6] = [
        Artifact::RunSummary,
        Artifact::CompareSummary,
        Artifact::SweepManifest,
        Artifact::IdentifiedToml,
        Artifact::TunerToml,
        Artifact::ScenarioDict,
    ];

    /// What [`Invocation::load`] recognizes it as.
    pub fn recorded(self) -> Recorded {
        match self {
            Artifact::RunSummary => Recorded::RunSummary,
            Artifact::CompareSummary => Recorded::CompareSummary,
            Artifact::SweepManifest => Recorded::SweepManifest,
            Artifact::IdentifiedToml | Artifact::TunerToml | Artifact::ScenarioDict => {
                Recorded::Scenario
            }
        }
    }
}

/// What an artifact says was run: the scenario (validated, `--set` applied) and, where the
/// artifact records them, the controllers, seed count, robustness setting and sweep grid.
/// `None`: not recorded (the command's default applies).
#[derive(Clone, Debug)]
pub struct Invocation {
    /// The kind of file it came from.
    pub recorded: Recorded,
    /// The tool version that wrote it (`None` for a scenario file).
    pub version: Option<String>,
    /// The scenario, with the recorded first seed and controller kind.
    pub scenario: ValidScenario,
    /// The controllers compared, in table order (compare summaries).
    pub controllers: Option<Vec<ControllerKind>>,
    /// The number of seeds from `scenario.seed` (compare summaries, sweep manifests).
    pub seeds: Option<u64>,
    /// Whether the robustness variants ran (compare summaries).
    pub robustness: Option<bool>,
    /// The sweep definition (grid, seeds, base scenario) and shard (sweep manifests).
    pub sweep: Option<(SweepDef, Option<crate::sweep::Shard>)>,
}

/// The fields of a compare summary that say what ran (the rest is results).
#[derive(Deserialize)]
struct CompareRecord {
    #[serde(default)]
    version: Option<String>,
    seed: u64,
    seeds: Vec<u64>,
    controllers: Vec<String>,
    robustness: Vec<VariantRecord>,
}

#[derive(Deserialize)]
struct VariantRecord {
    id: String,
}

#[derive(Deserialize)]
struct RunRecord {
    #[serde(default)]
    version: Option<String>,
}

fn refuse(origin: &str, what: String) -> Error {
    Error::input(format!("{origin}: {what}"))
}

impl Invocation {
    /// Loads `path` (any artifact, or a scenario file) with `--set` `overrides`.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self> {
        let origin = path.display().to_string();
        let is_json = path
            .extension()
            .is_some_and(|x| x.eq_ignore_ascii_case("json"));
        // read once (size limit, UTF-8; a FIFO or /dev/stdin works, and a file rewritten
        // meanwhile cannot give the scenario of one text and the record of another); the
        // scenario parser refuses a custom controller's artifact, the record is read from the
        // same text
        let text = Scenario::read_text(path)?;
        let scenario = Scenario::parse(&text, path, overrides)?;
        if is_json || text.trim_start().starts_with('{') {
            Self::record(&text, &origin, scenario)
        } else {
            Ok(Self::of_scenario(scenario))
        }
    }

    /// An invocation of a scenario file: only the scenario is recorded.
    pub fn of_scenario(scenario: ValidScenario) -> Self {
        Self {
            recorded: Recorded::Scenario,
            version: None,
            scenario,
            controllers: None,
            seeds: None,
            robustness: None,
            sweep: None,
        }
    }

    /// Parses a JSON artifact (`origin` names it in errors) with `--set` `overrides`.
    pub fn from_json(text: &str, origin: &str, overrides: &[String]) -> Result<Self> {
        let scenario = Scenario::from_json(text, origin, overrides)?;
        Self::record(text, origin, scenario)
    }

    /// Parses TOML scenario text.
    pub fn from_toml(text: &str, origin: &str, overrides: &[String]) -> Result<Self> {
        Ok(Self::of_scenario(Scenario::from_toml(
            text, origin, overrides,
        )?))
    }

    fn record(text: &str, origin: &str, scenario: ValidScenario) -> Result<Self> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| refuse(origin, e.to_string()))?;
        let bad = |e: serde_json::Error| refuse(origin, format!("not a complete artifact: {e}"));
        let mut inv = Self::of_scenario(scenario);
        if v.get("sweep").is_some_and(|s| s.get("scenario").is_some())
            && v.get("scenario").is_none()
        {
            let m: Manifest = serde_json::from_value(v).map_err(bad)?;
            inv.recorded = Recorded::SweepManifest;
            inv.version = Some(m.version.clone());
            inv.seeds = Some(m.sweep.seeds);
            // the grid's keys are checked against the restored base scenario again
            let params = m.sweep.params.clone();
            let def = SweepDef::new(&inv.scenario, params, m.sweep.seeds)?;
            inv.sweep = Some((def, m.shard));
        } else if v.get("controllers").is_some() && v.get("scenario").is_some() {
            let c: CompareRecord = serde_json::from_value(v).map_err(bad)?;
            inv.recorded = Recorded::CompareSummary;
            inv.version = c.version;
            let n = c.seeds.len() as u64;
            let consecutive = c.seeds.first() == Some(&c.seed)
                && c.seeds
                    .iter()
                    .enumerate()
                    .all(|(i, s)| *s == c.seed.wrapping_add(i as u64));
            if !consecutive {
                return Err(refuse(
                    origin,
                    "seeds are not seed, seed+1, ..., seed+N-1; compare cannot rerun that list"
                        .into(),
                ));
            }
            if c.seed != inv.scenario.seed {
                return Err(refuse(
                    origin,
                    format!(
                        "seed = {} differs from scenario.seed = {}; the file is not one compare wrote",
                        c.seed, inv.scenario.seed
                    ),
                ));
            }
            inv.seeds = Some(n);
            let kinds = c
                .controllers
                .iter()
                .map(|n| {
                    ControllerKind::parse(n).ok_or_else(|| {
                        refuse(
                            origin,
                            format!(
                                "controller '{n}' is not built in; it cannot be rerun from the CLI"
                            ),
                        )
                    })
                })
                .collect::<Result<Vec<_>>>()?;
            inv.controllers = Some(kinds);
            let ids: Vec<&str> = c.robustness.iter().map(|r| r.id.as_str()).collect();
            let ours: Vec<&str> = variants().iter().map(|v| v.0).collect();
            inv.robustness = Some(if ids.is_empty() {
                false
            } else if ids == ours {
                true
            } else {
                return Err(refuse(
                    origin,
                    format!(
                        "robustness variants [{}] are not this version's [{}]; they cannot be rerun",
                        ids.join(", "),
                        ours.join(", ")
                    ),
                ));
            });
        } else if v
            .get("controller")
            .is_some_and(serde_json::Value::is_string)
            && v.get("scenario").is_some()
        {
            let r: RunRecord = serde_json::from_value(v).map_err(bad)?;
            inv.recorded = Recorded::RunSummary;
            inv.version = r.version;
        }
        Ok(inv)
    }

    /// A line for stderr when the artifact was written by another version of the tool (its
    /// numbers may then differ); `None` when the versions agree or none is recorded.
    pub fn version_warning(&self, origin: &str) -> Option<String> {
        let v = self.version.as_deref()?;
        (v != env!("CARGO_PKG_VERSION")).then(|| {
            format!(
                "{origin} was written by smcbench {v}, this is {}; its numbers may differ",
                env!("CARGO_PKG_VERSION")
            )
        })
    }
}
