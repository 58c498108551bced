//! `manifest.json`: the sweep definition, base scenario, seeds, shard and tool version,
//! written before the first run; a resume and a merge check it.

use serde::{Deserialize, Serialize};

use crate::sweep::grid::{shard_items, Row, SweepDef};
use crate::sweep::Shard;

/// `manifest.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Tool version that made the sweep.
    pub version: String,
    /// The definition.
    pub sweep: SweepDef,
    /// (I, N) when sharded.
    pub shard: Option<Shard>,
    /// Cells of the whole grid.
    pub cells: u64,
    /// Items (cells × seeds) of the whole grid.
    pub items_total: u64,
    /// Items of this shard.
    pub items: u64,
    /// Every seed used: base_seed ..= base_seed + seeds − 1.
    pub seeds: Vec<u64>,
    /// The columns of results.csv.
    pub columns: Vec<String>,
    /// The custom controller that made the rows (absent: each cell's `controller.kind`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<String>,
    /// The user plant every run simulated (absent: each cell's `plant.kind`): its name and
    /// nominal model (as built on the base scenario; the admissibility of the rows uses its
    /// gain). Such a sweep cannot be rerun from the CLI.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub custom_plant: Option<PlantRecord>,
}

/// A user plant as a manifest records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantRecord {
    /// Its name.
    pub name: String,
    /// Its nominal model.
    pub nominal: smcbench_sim::plants::Nominal,
}

impl Manifest {
    /// The manifest of `def` (optionally one shard of it).
    pub fn new(def: &SweepDef, shard: Option<Shard>) -> Self {
        let total = def.items();
        let items = match shard {
            Some(s) => shard_items(total, s.index, s.count).count() as u64,
            None => total,
        };
        Self {
            version: env!("CARGO_PKG_VERSION").into(),
            sweep: def.clone(),
            shard,
            cells: def.cells(),
            items_total: total,
            items,
            seeds: (0..def.seeds)
                .map(|j| def.base_seed.wrapping_add(j))
                .collect(),
            columns: Row::header(&def.params),
            controller: None,
            custom_plant: None,
        }
    }

    /// The ids of this manifest's runs (its shard's, or all).
    pub(super) fn item_ids(&self) -> impl Iterator<Item = u64> + Send {
        let (i, n) = self.shard.map(|s| (s.index, s.count)).unwrap_or((1, 1));
        shard_items(self.items_total, i, n)
    }

    /// Whether run `id` belongs to this manifest's shard.
    pub(super) fn has_item(&self, id: u64) -> bool {
        id < self.items_total && self.shard.is_none_or(|s| id % s.count == s.index - 1)
    }
}

/// What differs between two manifests, for a message: the top-level keys whose values differ
/// (in either, so a key only one has is named), never an empty list.
pub(super) fn manifest_differences(old: &serde_json::Value, new: &serde_json::Value) -> String {
    let keys = |v: &serde_json::Value| -> Vec<String> {
        v.as_object()
            .map(|o| o.keys().cloned().collect())
            .unwrap_or_default()
    };
    let mut all = keys(old);
    all.extend(keys(new));
    all.sort();
    all.dedup();
    let differs: Vec<String> = all
        .into_iter()
        .filter(|k| old.get(k) != new.get(k))
        .collect();
    match differs.len() {
        0 => "its manifest is not a JSON object like this sweep's".into(),
        1 => format!("{} differs", differs[0]),
        _ => format!("{} differ", differs.join(", ")),
    }
}

#[cfg(test)]
mod manifest_tests {
    use super::manifest_differences;
    use serde_json::json;

    #[test]
    fn the_differences_are_never_an_empty_list() {
        let new = json!({"version": 1, "sweep": "a", "metrics": ["e"]});
        // a key outside the usual five, and a key only one manifest has
        assert_eq!(
            manifest_differences(&json!({"version": 1, "sweep": "a", "metrics": ["j"]}), &new),
            "metrics differs"
        );
        assert_eq!(
            manifest_differences(&json!({"version": 1, "sweep": "a"}), &new),
            "metrics differs"
        );
        assert_eq!(
            manifest_differences(&json!({"version": 2, "sweep": "b", "metrics": ["e"]}), &new),
            "sweep, version differ"
        );
        assert_eq!(
            manifest_differences(&json!([1]), &new),
            "metrics, sweep, version differ"
        );
        assert_eq!(
            manifest_differences(&json!([1]), &json!(2)),
            "its manifest is not a JSON object like this sweep's"
        );
    }
}
