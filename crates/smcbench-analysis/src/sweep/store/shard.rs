//! A shard: the I-th of N disjoint parts of a sweep, for a grid split over machines.

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::arg::Arg;
use crate::error::{Error, Result};

/// What a shard's text must be, the reason of every refusal of one.
pub const SHARD_SPEC: &str = "expected I/N with 1 <= I <= N";

/// The I-th of N disjoint parts of a sweep (1 ≤ I ≤ N): the runs with id mod N = I − 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(into = "(u64, u64)", try_from = "(u64, u64)")]
pub struct Shard {
    pub(super) index: u64,
    pub(super) count: u64,
}

impl Shard {
    /// Shard `index` of `count`.
    pub fn new(index: u64, count: u64) -> Result<Self> {
        if index == 0 || count == 0 || index > count {
            return Err(Error::argument(crate::message![
                (Arg::Shard, format!("{index}/{count}")),
                format!(": {SHARD_SPEC}"),
            ]));
        }
        Ok(Self { index, count })
    }

    /// I (1-based).
    pub fn index(self) -> u64 {
        self.index
    }

    /// N.
    pub fn count(self) -> u64 {
        self.count
    }
}

impl From<Shard> for (u64, u64) {
    fn from(s: Shard) -> Self {
        (s.index, s.count)
    }
}

impl TryFrom<(u64, u64)> for Shard {
    type Error = String;
    fn try_from((i, n): (u64, u64)) -> std::result::Result<Self, String> {
        Shard::new(i, n).map_err(|e| e.to_string())
    }
}

impl FromStr for Shard {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let bad = || Error::argument(crate::message![(Arg::Shard, s), format!(": {SHARD_SPEC}")]);
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (i, n): (u64, u64) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        Shard::new(i, n).map_err(|_| bad())
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shard_reads_as_it_prints_and_serializes_as_a_pair() {
        for (i, n) in [(1, 1), (2, 3), (u64::MAX, u64::MAX)] {
            let s = Shard::new(i, n).unwrap();
            assert_eq!(s.to_string().parse::<Shard>().unwrap(), s);
            assert_eq!(serde_json::to_string(&s).unwrap(), format!("[{i},{n}]"));
            assert_eq!(
                serde_json::from_str::<Shard>(&format!("[{i},{n}]")).unwrap(),
                s
            );
        }
        assert_eq!(
            " 2 / 3 ".trim().parse::<Shard>().unwrap(),
            Shard::new(2, 3).unwrap()
        );
    }

    #[test]
    fn a_bad_shard_is_an_argument_error_naming_it() {
        for bad in ["0/1", "3/2", "1/0", "1", "a/b", "1/2/3", "-1/2", ""] {
            match bad.parse::<Shard>() {
                Err(Error::Argument(m)) => {
                    assert_eq!(m.args().collect::<Vec<_>>(), [Arg::Shard], "{bad}");
                    assert!(m.to_string().ends_with("expected I/N with 1 <= I <= N"));
                }
                other => panic!("{bad}: {other:?}"),
            }
        }
        // a manifest's pair is checked by the same rule
        assert!(serde_json::from_str::<Shard>("[3,2]").is_err());
    }
}
