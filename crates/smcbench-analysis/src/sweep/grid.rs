//! Sweeps: the full grid over scenario keys × seeds, as deterministic work items.
//!
//! A parameter is `key=start:stop:n` (n evenly spaced values, both ends included; integers
//! when both ends are integers and the step is whole) or `key=v1,v2,…` (a list of TOML
//! values; bare words are strings). Cells are the cartesian product, the first parameter
//! varying slowest. Item `id = cell·seeds + j` runs cell `cell` with seed `base + j`; its row
//! depends on nothing else, so rows are identical whatever the thread count, shard or order.

use serde::{Deserialize, Serialize};

use smcbench_sim::scenario::parse_override;
use smcbench_sim::{Scenario, ScenarioError, ValidScenario, METRICS};

use super::rows::{admissible_for, check_row, CellFacts};
use crate::arg::Arg;
use crate::contender::{Contender, CustomController, CustomPlant};
use crate::error::{Error, Result};

/// One swept key and its values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Param {
    /// The key path, e.g. `controller.beta1`.
    pub key: String,
    /// The spec as given.
    pub spec: String,
    /// The values, as TOML values.
    pub values: Vec<toml::Value>,
}

/// The largest number of values of one parameter.
pub const MAX_VALUES: usize = 1_000_000;

fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

impl Param {
    /// Parses `key=start:stop:n` or `key=v1,v2,…` (whether the key exists is for
    /// [`Scenario::has_key`] to say).
    pub fn parse(spec: &str) -> std::result::Result<Self, ScenarioError> {
        let err = |m: String| ScenarioError::Parse {
            origin: format!("--param {spec}"),
            line: None,
            message: m,
            key: None,
        };
        // parse_override speaks of `--set`: say `--param` and the spec instead
        let reword = |e: ScenarioError| match e {
            ScenarioError::Override { message, .. } => err(message),
            // a value refused as it is read (an underflow): from this spec, not a `--set`
            ScenarioError::Invalid {
                line,
                key,
                value,
                allowed,
                related,
                ..
            } => ScenarioError::Invalid {
                origin: format!("--param {spec}"),
                line,
                key,
                value,
                allowed,
                related,
            },
            other => other,
        };
        let (key, rhs) = spec
            .split_once('=')
            .ok_or_else(|| err("expected key=start:stop:n or key=v1,v2,…".into()))?;
        let key = key.trim().to_string();
        if key.is_empty() {
            return Err(err(
                "the key is empty: expected key=start:stop:n or key=v1,v2,…".into(),
            ));
        }
        let rhs = rhs.trim();
        if rhs.is_empty() {
            return Err(err(format!(
                "{key} has no value: expected key=start:stop:n or key=v1,v2,…"
            )));
        }
        let parts: Vec<&str> = rhs.split(':').collect();
        if parts.len() == 2 || parts.len() > 3 {
            return Err(err(format!(
                "{key} = {rhs} is not a range: expected start:stop:n (n values) or v1,v2,…"
            )));
        }
        let values = if parts.len() == 3 {
            let num = |s: &str, what: &str| {
                s.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| err(format!("{what} = {s} is not a finite number")))
            };
            let (a, b) = (num(parts[0], "start")?, num(parts[1], "stop")?);
            let n: usize = parts[2]
                .trim()
                .parse()
                .ok()
                .filter(|&n| (1..=MAX_VALUES).contains(&n))
                .ok_or_else(|| {
                    err(format!(
                        "n = {} is out of range: allowed 1 ..= {MAX_VALUES}",
                        parts[2]
                    ))
                })?;
            let ints = parts[0]
                .trim()
                .parse::<i64>()
                .ok()
                .zip(parts[1].trim().parse::<i64>().ok());
            match ints {
                Some((ia, ib)) if n == 1 || (ib - ia) % (n as i64 - 1) == 0 => {
                    let step = if n == 1 {
                        0
                    } else {
                        (ib - ia) / (n as i64 - 1)
                    };
                    (0..n as i64)
                        .map(|i| toml::Value::Integer(ia + i * step))
                        .collect()
                }
                _ => (0..n)
                    .map(|i| {
                        let v = if n == 1 {
                            a
                        } else if i == n - 1 {
                            b
                        } else {
                            a + (b - a) * i as f64 / (n - 1) as f64
                        };
                        toml::Value::Float(v)
                    })
                    .collect(),
            }
        } else {
            let mut out = Vec::new();
            for item in rhs.split(',') {
                let item = item.trim();
                if item.is_empty() {
                    return Err(err(format!("{key}: an empty value in the list `{rhs}`")));
                }
                let (_, v) = parse_override(&format!("{key}={item}")).map_err(reword)?;
                if let toml::Value::Float(f) = v {
                    if !f.is_finite() {
                        return Err(err(format!("{key} = {item} is not a finite number")));
                    }
                }
                out.push(v);
            }
            out
        };
        if values.is_empty() {
            return Err(err("no values".into()));
        }
        // the key's syntax (`key` or `section.key`); its existence: Scenario::has_key
        parse_override(&format!("{key}=0")).map_err(reword)?;
        Ok(Self {
            key,
            spec: spec.to_string(),
            values,
        })
    }

    /// The key as a path.
    pub fn path(&self) -> Vec<String> {
        self.key.split('.').map(String::from).collect()
    }

    /// The i-th value as text (for CSV cells and labels).
    pub fn text(&self, i: usize) -> String {
        value_text(&self.values[i])
    }

    /// The i-th value as a number, when it is one.
    pub fn number(&self, i: usize) -> Option<f64> {
        match self.values[i] {
            toml::Value::Float(v) => Some(v),
            toml::Value::Integer(v) => Some(v as f64),
            _ => None,
        }
    }
}

/// A sweep: parameters, seeds and the base scenario. Made by [`SweepDef::new`], which checks
/// the grid; deserialized from a manifest, it is checked again by [`SweepDef::check`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepDef {
    /// The parameters, slowest first.
    pub params: Vec<Param>,
    /// Seeds per cell.
    pub seeds: u64,
    /// The first seed (the scenario's).
    pub base_seed: u64,
    /// The base scenario.
    pub scenario: Scenario,
}

/// The largest number of seeds per cell.
pub const MAX_SEEDS: u64 = 1_000_000;

/// The largest number of runs of one sweep (2²⁸ = 268,435,456). A sweep keeps one bit per
/// run in memory to find the runs already done (resume) and to check that every run is in
/// `results.csv` exactly once (finalize, merge): 2²⁸ bits are 32 MiB, so a sweep of any
/// accepted size runs in bounded memory (tens of MB). Larger grids are refused up front; split
/// them into several sweeps (e.g. one per value of the slowest key).
pub const MAX_ITEMS: u64 = 1 << 28;

/// The metric columns of `results.csv`, after cell, seed, the parameters, controller,
/// admissible and error: every metric of the registry, in its order.
pub fn metric_columns() -> impl Iterator<Item = &'static str> {
    METRICS.iter().map(|m| m.name)
}

/// One row: an item's outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Cell index.
    pub cell: u64,
    /// Seed.
    pub seed: u64,
    /// Parameter values as text.
    pub values: Vec<String>,
    /// The cell's controller.
    pub controller: String,
    /// (β₁, β₂) against eq. (14)–(16) with D/(K·U) (always true for TSM).
    pub admissible: bool,
    /// Why the cell could not run (invalid value), empty otherwise.
    pub error: String,
    /// The metrics in [`METRICS`] order; `None` where undefined (no settling, or an error).
    pub metrics: Vec<Option<f64>>,
}

impl Row {
    /// The CSV header for `params`.
    pub fn header(params: &[Param]) -> Vec<String> {
        let mut h = vec!["cell".to_string(), "seed".into()];
        h.extend(params.iter().map(|p| p.key.clone()));
        h.extend(["controller", "admissible", "error"].map(String::from));
        h.extend(metric_columns().map(String::from));
        h
    }

    /// The CSV fields (numbers in their shortest round-trip form; empty for `None`).
    pub fn fields(&self) -> Vec<String> {
        let mut f = vec![self.cell.to_string(), self.seed.to_string()];
        f.extend(self.values.iter().cloned());
        f.push(self.controller.clone());
        f.push(self.admissible.to_string());
        f.push(self.error.clone());
        f.extend(
            self.metrics
                .iter()
                .map(|m| m.map(|v| format!("{v}")).unwrap_or_default()),
        );
        f
    }
}

impl SweepDef {
    /// A sweep of `params` × `seeds` on `scenario`, checked: every key is a scenario key
    /// (not the seed, which is `seeds`), no key twice, 1 ..= [`MAX_SEEDS`] seeds, and at most
    /// [`MAX_ITEMS`] runs.
    pub fn new(scenario: &ValidScenario, params: Vec<Param>, seeds: u64) -> Result<Self> {
        let def = Self {
            params,
            seeds,
            base_seed: scenario.seed,
            scenario: Scenario::clone(scenario),
        };
        def.check()?;
        Ok(def)
    }

    /// Checks the grid (see [`SweepDef::new`]).
    pub fn check(&self) -> Result<()> {
        if self.params.is_empty() {
            return Err(Error::argument(crate::message![
                Arg::Param,
                ": give at least one swept key"
            ]));
        }
        for (i, p) in self.params.iter().enumerate() {
            if p.key == "seed" {
                return Err(Error::argument(crate::message![
                    (Arg::Param, &p.spec),
                    ": the seed is not a grid key; use ",
                    (Arg::Seeds, "N"),
                    " (seeds seed, seed+1, ...) and ",
                    Arg::Seed
                ]));
            }
            if !self.scenario.has_key(&p.path()) {
                return Err(Error::argument(crate::message![
                    (Arg::Param, &p.spec),
                    format!(
                        ": `{}` is not a scenario key (the keys are those of the default scenario)",
                        p.key
                    ),
                ]));
            }
            if self.params[..i].iter().any(|q| q.key == p.key) {
                return Err(Error::argument(crate::message![
                    (Arg::Param, &p.spec),
                    format!(": `{}` is swept twice; give its values in one ", p.key),
                    Arg::Param,
                ]));
            }
            if p.values.is_empty() || p.values.len() > MAX_VALUES {
                return Err(Error::argument(crate::message![
                    (Arg::Param, &p.spec),
                    format!(": {} values, allowed 1 ..= {MAX_VALUES}", p.values.len()),
                ]));
            }
        }
        if self.seeds == 0 || self.seeds > MAX_SEEDS {
            return Err(Error::Analysis(crate::AnalysisError::new(
                "seeds",
                self.seeds as f64,
                format!("1 ..= {MAX_SEEDS}"),
            )));
        }
        match self.checked_items() {
            Some(n) if n <= MAX_ITEMS => {}
            n => {
                return Err(Error::input(format!(
                    "the grid has {} runs (cells x seeds): allowed at most 2^28 = {MAX_ITEMS} \
                     (one bit per run is kept in memory); split it into several sweeps",
                    n.map(|n| n.to_string())
                        .unwrap_or_else(|| "more than 2^64".into())
                )))
            }
        }
        for p in &self.params {
            self.check_values(p)?;
        }
        Ok(())
    }

    /// Checks each value of `p` alone against the base scenario: a type error, an unknown
    /// key or enum variant, or a non-finite number is refused; a value out of range (which
    /// may depend on the other swept keys, e.g. β₂ < β₁) is left to the cell, whose rows then
    /// say why. A range `start:stop:n` has values of one type between its ends, so its ends
    /// stand for it; every value of a list is checked.
    fn check_values(&self, p: &Param) -> Result<()> {
        let n = p.values.len();
        let is_range = p
            .spec
            .split_once('=')
            .is_some_and(|(_, r)| r.split(':').count() == 3);
        let picks: Vec<usize> = if is_range {
            let mut v = vec![0, n - 1];
            v.dedup();
            v
        } else {
            (0..n).collect()
        };
        let path = p.path();
        for i in picks {
            let v = &p.values[i];
            if let toml::Value::Float(f) = v {
                if !f.is_finite() {
                    return Err(Error::argument(crate::message![
                        (Arg::Param, &p.spec),
                        format!(": {} = {} is not a finite number", p.key, p.text(i)),
                    ]));
                }
            }
            match self
                .scenario
                .with_values(&[(path.clone(), v.clone())], "--param")
            {
                Ok(_) | Err(ScenarioError::Invalid { .. }) => {}
                Err(ScenarioError::Parse { message, .. })
                | Err(ScenarioError::Override { message, .. }) => {
                    return Err(Error::argument(crate::message![
                        (Arg::Param, &p.spec),
                        format!(": {} = {} is refused: {message}", p.key, p.text(i)),
                    ]))
                }
                Err(e) => {
                    return Err(Error::argument(crate::message![
                        (Arg::Param, &p.spec),
                        format!(": {} = {} is refused: {e}", p.key, p.text(i)),
                    ]))
                }
            }
        }
        Ok(())
    }

    fn checked_items(&self) -> Option<u64> {
        self.params
            .iter()
            .try_fold(self.seeds, |acc, p| acc.checked_mul(p.values.len() as u64))
    }

    /// Number of cells.
    pub fn cells(&self) -> u64 {
        self.params.iter().map(|p| p.values.len() as u64).product()
    }

    /// Number of items (cells × seeds).
    pub fn items(&self) -> u64 {
        self.cells() * self.seeds
    }

    /// The value index of each parameter for `cell`.
    pub fn indices(&self, cell: u64) -> Vec<usize> {
        let mut rem = cell;
        let mut idx = vec![0; self.params.len()];
        for (i, p) in self.params.iter().enumerate().rev() {
            let n = p.values.len() as u64;
            idx[i] = (rem % n) as usize;
            rem /= n;
        }
        idx
    }

    /// The scenario of `cell` (validated).
    pub fn cell_scenario(&self, cell: u64) -> std::result::Result<ValidScenario, ScenarioError> {
        let idx = self.indices(cell);
        let values: Vec<(Vec<String>, toml::Value)> = self
            .params
            .iter()
            .zip(&idx)
            .map(|(p, &i)| (p.path(), p.values[i].clone()))
            .collect();
        self.scenario.with_values(&values, "--param")
    }

    /// Runs item `id` with the cell's built-in controller (`controller.kind`), or with
    /// `custom` when given, and returns its row.
    pub fn run_item(&self, id: u64, custom: Option<&CustomController>) -> Row {
        let mut rows = self.run_items(&[id], custom);
        rows.swap_remove(0)
    }

    /// Runs items `ids` and returns their rows in the same order. Consecutive items of one
    /// cell run together in the batched engine (SIMD lanes; each row bit for bit what
    /// [`SweepDef::run_item`] gives alone). An empty `ids` gives no rows.
    pub fn run_items(&self, ids: &[u64], custom: Option<&CustomController>) -> Vec<Row> {
        self.run_items_on(ids, custom, None)
    }

    /// [`SweepDef::run_items`] on a user plant: `plant` and the nominal gain the rows'
    /// admissibility uses (the plant's on the base scenario, as the manifest records it).
    pub fn run_items_on(
        &self,
        ids: &[u64],
        custom: Option<&CustomController>,
        plant: Option<(&CustomPlant, f64)>,
    ) -> Vec<Row> {
        let gain = plant.map(|p| p.1);
        let mut out = Vec::with_capacity(ids.len());
        for group in ids.chunk_by(|a, b| a / self.seeds == b / self.seeds) {
            let cell = group[0] / self.seeds;
            let seeds: Vec<u64> = group
                .iter()
                .map(|id| self.base_seed.wrapping_add(id % self.seeds))
                .collect();
            let idx = self.indices(cell);
            let values: Vec<String> = self
                .params
                .iter()
                .zip(&idx)
                .map(|(p, &i)| p.text(i))
                .collect();
            let row = |seed: u64, controller: &str, admissible: bool, error: &str, m: Vec<_>| Row {
                cell,
                seed,
                values: values.clone(),
                controller: controller.into(),
                admissible,
                error: error.into(),
                metrics: m,
            };
            let none = || vec![None; METRICS.len()];
            let s = match self.cell_scenario(cell) {
                Ok(s) => s,
                Err(e) => {
                    let e = e.to_string();
                    out.extend(seeds.iter().map(|&q| row(q, "", false, &e, none())));
                    continue;
                }
            };
            let contender = match custom {
                Some(c) => Contender::Custom(c.clone()),
                None => Contender::Builtin(s.controller.kind),
            };
            let admissible = admissible_for(contender.kind(), &s, gain);
            let engine = match contender.engine_on(&s, plant.map(|p| p.0)) {
                Ok(e) => e,
                Err(e) => {
                    let e = e.to_string();
                    let name = contender.name();
                    out.extend(seeds.iter().map(|&q| row(q, name, admissible, &e, none())));
                    continue;
                }
            };
            // what the reader will check these rows against (a custom controller may fail)
            let facts = CellFacts::valid(
                &s,
                contender.name(),
                contender.kind(),
                custom.is_some() || plant.is_some(),
                gain,
            );
            for (m, &seed) in engine.run_many(&seeds).iter().zip(&seeds) {
                let r = engine.summary(seed, m);
                // undefined is empty, never a non-finite number
                let metrics = METRICS
                    .iter()
                    .map(|m| (m.get)(&r).filter(|v| v.is_finite()))
                    .collect();
                let mut done = row(seed, contender.name(), admissible, "", metrics);
                // a row the reader would refuse (only a custom controller whose output is
                // not finite can make one) is written as a failed run saying why
                if let Err(b) = check_row(&facts, &done) {
                    done.error = format!("the run cannot be evaluated: {}", b.what);
                    done.metrics = none();
                }
                out.push(done);
            }
        }
        out
    }
}

/// The items of shard `index` (1-based) of `count`: ids with id mod count = index − 1.
pub fn shard_items(total: u64, index: u64, count: u64) -> impl Iterator<Item = u64> {
    (index.saturating_sub(1)..total).step_by(count.max(1) as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn def(params: &[&str], seeds: u64) -> SweepDef {
        SweepDef::new(
            &ValidScenario::paper_default(),
            params.iter().map(|p| Param::parse(p).unwrap()).collect(),
            seeds,
        )
        .unwrap()
    }

    #[test]
    fn a_value_refused_as_it_is_read_is_located_at_its_param_spec() {
        let spec = "controller.beta1=1e-400,0.5";
        match Param::parse(spec) {
            Err(ScenarioError::Invalid { origin, key, .. }) => {
                assert_eq!(origin, format!("--param {spec}"));
                assert_eq!(key, "controller.beta1");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn ranges_and_lists() {
        let p = Param::parse("controller.beta1=0.5:0.9:5").unwrap();
        assert_eq!(p.values.len(), 5);
        assert_eq!(p.number(0), Some(0.5));
        assert_eq!(p.number(4), Some(0.9));
        assert!((p.number(2).unwrap() - 0.7).abs() < 1e-15);
        let q = Param::parse("sensor.delay=0:4:3").unwrap();
        assert_eq!(
            q.values,
            vec![
                toml::Value::Integer(0),
                toml::Value::Integer(2),
                toml::Value::Integer(4)
            ]
        );
        let r = Param::parse("controller.detector=sample,hysteresis").unwrap();
        assert_eq!(r.text(1), "hysteresis");
        let one = Param::parse("duration=0.5:0.5:1").unwrap();
        assert_eq!(one.values, vec![toml::Value::Float(0.5)]);
        assert!(Param::parse("controller.beta1").is_err());
        assert!(Param::parse("controller.beta1=0:1:0").is_err());
        assert!(Param::parse("controller.beta1=a:1:3").is_err());
        assert!(Param::parse("a.b.c=1").is_err());
    }

    #[test]
    fn cells_enumerate_the_grid_slowest_first() {
        let d = def(
            &["controller.beta1=0.6:0.9:4", "controller.beta2=0:0.3:3"],
            2,
        );
        assert_eq!((d.cells(), d.items()), (12, 24));
        assert_eq!(d.indices(0), vec![0, 0]);
        assert_eq!(d.indices(1), vec![0, 1]);
        assert_eq!(d.indices(3), vec![1, 0]);
        assert_eq!(d.indices(11), vec![3, 2]);
        let s = d.cell_scenario(5).unwrap();
        assert!(
            (s.controller.beta1 - 0.7).abs() < 1e-15 && (s.controller.beta2 - 0.3).abs() < 1e-15
        );
    }

    #[test]
    fn rows_are_deterministic_and_invalid_cells_say_why() {
        let mut d = def(&["controller.beta2=0.1,0.95"], 2);
        d.scenario.duration = 0.1;
        d.scenario.metrics.steady_from = 0.05;
        let a = d.run_item(1, None);
        let b = d.run_item(1, None);
        assert_eq!(a, b);
        assert_eq!(a.seed, 2);
        assert!(a.error.is_empty() && a.admissible && a.metrics[0].is_some());
        // β₂ = 0.95 > β₁ = 0.85: rejected by validation, the row says why
        let bad = d.run_item(2, None);
        assert!(bad.error.contains("controller.beta2"), "{}", bad.error);
        assert!(bad.metrics.iter().all(Option::is_none));
        assert_eq!(Row::header(&d.params).len(), bad.fields().len());
    }

    #[test]
    fn shards_partition_the_items() {
        let mut all: Vec<u64> = (1..=3).flat_map(|i| shard_items(10, i, 3)).collect();
        all.sort();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
        assert_eq!(shard_items(10, 2, 3).collect::<Vec<_>>(), vec![1, 4, 7]);
    }
}
