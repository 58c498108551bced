"""Type stubs of ``smcbench.dask``."""

from typing import Any, Iterable, List, Mapping, Optional, Union

import numpy as np

from . import Rows, Scenario

def run_shard(
    scenario: Scenario,
    specs: Union[Mapping[str, Any], Iterable[str]],
    seeds: int,
    index: int,
    count: int,
    threads: Optional[int] = None,
    version: Optional[str] = None,
) -> dict:
    """One shard (1-based ``index`` of ``count``) of a sweep on a worker."""

def combine(parts: Iterable[Mapping[str, np.ndarray]]) -> Rows:
    """Shards' rows concatenated and sorted by (cell, seed)."""

def shard_count(shards: Optional[int], runs: int, workers: int) -> int:
    """``shards`` checked (ValueError for <= 0) and capped at ``runs``; None: two per worker."""

def sweep(
    client: Any,
    scenario: Scenario,
    params: Union[Mapping[str, Any], Iterable[str]],
    seeds: int = 1,
    shards: Optional[int] = None,
    threads: Optional[int] = None,
) -> Rows:
    """A sweep as ``shards`` tasks on a dask.distributed Client; rows identical to the
    local ``smcbench.sweep``."""
